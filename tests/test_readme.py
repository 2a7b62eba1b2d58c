"""Every command in README.md runs as written (on a short horizon) and the Python example works.

The fenced ``bash`` blocks are read in order; each ``nsmb ...`` command (also inside an
``a && b`` chain; ``pip`` and ``pytest`` are left to CI) runs through ``python -m nsmb`` in one
temporary directory, so later commands see the outputs of earlier ones (``nsmb replay results/``
replays the quick-start run). ``nsmb run`` gets ``--t-final 0.02`` (or 0.5 s for the cheap
bouncing ball), ``nsmb sweep`` a one-point grid of the first value of each ``--grid``; every other
argument is the README's. A replay whose optional dependency is missing is skipped with the
install hint. The fenced ``python`` blocks are executed and must print a converged solution.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
T_SHORT = {"bouncing-ball": "0.5"}  # s; every other problem 0.02 s
T_DEFAULT = "0.02"
TIMEOUT = 300  # s per command: a cold numba cache compiles the scene's kernels first


def fenced(lang: str) -> list[str]:
    """The bodies of README.md's fenced blocks of language ``lang``, in order."""
    text = README.read_text(encoding="utf-8")
    return re.findall(rf"^```{lang}\n(.*?)^```", text, flags=re.M | re.S)


def nsmb_commands() -> list[list[str]]:
    """Every ``nsmb ...`` command of the bash blocks, split into words (comments dropped)."""
    out = []
    for block in fenced("bash"):
        for line in block.replace("\\\n", " ").splitlines():
            for part in line.split("&&"):
                words = shlex.split(part, comments=True)
                if words and words[0] == "nsmb":
                    out.append(words[1:])
    return out


def shortened(args: list[str]) -> list[str]:
    """``args`` with a short ``--t-final`` and, for sweeps, one point per ``--grid``."""
    args = list(args)
    if args[0] in ("run", "sweep"):
        if "--t-final" in args:
            i = args.index("--t-final")
            del args[i:i + 2]
        args += ["--t-final", T_SHORT.get(args[1], T_DEFAULT)]
    if args[0] == "sweep":
        for i, a in enumerate(args[:-1]):
            if a == "--grid":
                key, spec = args[i + 1].split("=", 1)
                args[i + 1] = f"{key}={re.split('[:,]', spec)[0]}"
    return args


def missing_dependency(args: list[str]) -> str | None:
    """The install hint of a replay whose optional dependency is absent, else ``None``."""
    if args[0] != "replay":
        return None
    need = {"--html": ["meshcat"], "--gif": ["PIL"]}
    mods = [m for flag, ms in need.items() if flag in args for m in ms]
    if any(a.endswith(".mp4") for a in args):
        mods.append("imageio_ffmpeg")
    absent = [m for m in mods if importlib.util.find_spec(m) is None]
    return f"needs {', '.join(absent)} (pip install \".[viz,video]\")" if absent else None


COMMANDS = nsmb_commands()


def test_readme_has_the_quick_start_and_links_the_docs():
    text = README.read_text(encoding="utf-8")
    assert "pip install . && nsmb run nonfixed-grasp --out results/" in text
    assert 'pip install ".[dev]" && python -m pytest -q' in text
    assert "(docs/index.md)" in text
    assert [c[:2] for c in COMMANDS[:1]] == [["run", "nonfixed-grasp"]]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("readme")


@pytest.mark.parametrize("args", COMMANDS, ids=[" ".join(c[:2]) for c in COMMANDS])
def test_readme_command_runs(args, workdir):
    why = missing_dependency(args)
    if why:
        pytest.skip(f"nsmb {' '.join(args)}: {why}")
    cmd = [sys.executable, "-m", "nsmb", *shortened(args)]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    r = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True,
                       timeout=TIMEOUT)
    assert r.returncode == 0, f"{shlex.join(cmd[2:])} -> {r.returncode}\n{r.stderr[-2000:]}"
    out_flags = {"run": "--out", "sweep": "--out", "replay": None}
    flag = out_flags.get(args[0])
    if flag:
        out = workdir / args[args.index(flag) + 1]
        assert out.is_dir() and any(out.iterdir()), f"{out} holds no output"
    if args[0] == "run":
        assert (workdir / args[args.index("--out") + 1] / "trajectory.npz").is_file()
    if args[0] == "replay":
        target = args[args.index("--html" if "--html" in args else "--gif") + 1]
        assert (workdir / target).stat().st_size > 0


def test_readme_python_example_solves_its_problem():
    blocks = fenced("python")
    assert blocks, "README.md has no python example"
    for block in blocks:
        r = subprocess.run([sys.executable, "-c", block], cwd=ROOT, capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 0, r.stderr[-2000:]
        success, residual = r.stdout.split()[:2]
        assert success == "True", r.stdout
        assert float(residual) <= 1e-9, r.stdout  # contact's natural-map residual, O(1) data
