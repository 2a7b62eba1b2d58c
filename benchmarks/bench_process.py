"""Whole-process wall times of the ``nsmb`` commands a user types, beside the peers' scripts.

Every command runs as a fresh process (``python -m nsmb ...`` of this checkout), once untimed to
warm numba's cache and the ``nsmb problems`` listing, then ``--repeat`` times; the table gives
the best and the median wall time from process start to exit, with the target of each. The
peers' whole scripts (Siconos and MuJoCo bouncing balls, :mod:`benchmarks.peers`) run the same
way where installed and are skipped with a line otherwise, and two references give the floor
of any such process: ``import numpy``, and one call of a cached ``@njit`` function (numba's own
import and target set-up, which every nsmb run pays). The load average is printed before and
after: on a shared machine every figure grows with it.

``--against PATH`` times another checkout (e.g. ``git worktree add /tmp/base main``) beside
this one: the two alternate run by run (this, other, this, ...), so a change of load hits both
alike, and the table adds the other's best and median and the ratio of the bests. ``--only``
keeps the commands whose label contains one of the given words.

    python benchmarks/bench_process.py [--repeat 5] [--no-peers] [--against PATH]
        [--only WORD ...]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.peers import PEERS, have, siconos_python, skipped  # noqa: E402

#: a cached numba function: what any numba program pays before its first compiled call
_FLOOR = """from numba import njit


@njit(cache=True)
def f(x):
    return x + 1.0
"""

#: (label, nsmb arguments, target seconds on an idle machine with a warm cache)
COMMANDS = [
    ("nsmb --help", ["--help"], 0.5),
    ("nsmb problems", ["problems"], 0.5),
    ("nsmb run bouncing-ball", ["run", "bouncing-ball", "--quiet"], 1.2),
    ("nsmb run nonfixed-grasp (its 4 figures)", ["run", "nonfixed-grasp", "--quiet"], 2.0),
    ("nsmb run nonfixed-grasp --plots (+4 generic figures)",
     ["run", "nonfixed-grasp", "--quiet", "--plots"], None),
]


def _load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:  # pragma: no cover (non-POSIX)
        return "n/a"


def _time(cmd: list[str], out: Path | None, env: dict[str, str]) -> float:
    """Wall time (s) of one run of ``cmd``; ``out`` is removed first (a fresh run directory)."""
    if out is not None:
        shutil.rmtree(out, ignore_errors=True)
    cwd = env.get("PYTHONPATH", ROOT)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()[-400:]}")
    return dt


def measure(cmd: list[str], repeat: int, out: Path | None, env: dict[str, str]
            ) -> tuple[float, float]:
    """``(best, median)`` of ``repeat`` timed runs after one untimed warm-up run."""
    _time(cmd, out, env)
    times = [_time(cmd, out, env) for _ in range(repeat)]
    return min(times), statistics.median(times)


def measure_pair(cmd: list[str], repeat: int, out: Path | None, envs: list[dict[str, str]]
                 ) -> list[tuple[float, float]]:
    """``(best, median)`` per environment (checkout) of ``repeat`` timed runs each, the
    checkouts alternating run by run, after one untimed warm-up run of each."""
    for env in envs:
        _time(cmd, out, env)
    times: list[list[float]] = [[] for _ in envs]
    for _ in range(repeat):
        for k, env in enumerate(envs):
            times[k].append(_time(cmd, out, env))
    return [(min(t), statistics.median(t)) for t in times]


def _checkout(path: str) -> Path:
    root = Path(path).resolve()
    if not (root / "nsmb" / "__init__.py").is_file():
        raise argparse.ArgumentTypeError(f"{path}: not an nsmb checkout (no nsmb/__init__.py)")
    return root


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5, help="timed runs per command (best of)")
    ap.add_argument("--no-peers", action="store_true", help="skip the peers' scripts")
    ap.add_argument("--against", type=_checkout, default=None, metavar="PATH",
                    help="another nsmb checkout to time beside this one, run by run")
    ap.add_argument("--only", nargs="+", default=None, metavar="WORD",
                    help="only the commands whose label contains one of these words")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error(f"--repeat must be >= 1, got {args.repeat}")
    commands = [c for c in COMMANDS
                if args.only is None or any(w in c[0] for w in args.only)]
    if not commands:
        ap.error(f"--only {' '.join(args.only)}: no command label contains these words")
    roots = [ROOT] + ([args.against] if args.against else [])
    envs = [{**os.environ, "PYTHONPATH": str(r)} for r in roots]
    rows = []
    print(f"# load average before: {_load()}; best / median of {args.repeat} warm runs"
          + (f"; other checkout: {args.against}" if args.against else ""))
    with tempfile.TemporaryDirectory(prefix="nsmb-bench-process-") as tmp:
        for label, nsmb_args, target in commands:
            out = Path(tmp) / "run" if nsmb_args[0] == "run" else None
            cmd = [sys.executable, "-m", "nsmb", *nsmb_args, *(["--out", str(out)] if out else [])]
            res = measure_pair(cmd, args.repeat, out, envs)
            rows.append((label, res, target))
            print(f"# {label}: load {_load()}", flush=True)
        if args.only is None:
            rows += _references(Path(tmp), args, envs[0])
    head = "| command | best (s) | median (s) |"
    if args.against:
        head += " other best (s) | other median (s) | best ratio |"
    print(head + " target (s) |")
    print("|---" * (head.count("|") - 1 + 1) + "|")
    for label, res, target in rows:
        cells = f"| `{label}` | {res[0][0]:.2f} | {res[0][1]:.2f} |"
        if args.against:
            other = res[1] if len(res) > 1 else None
            cells += (f" {other[0]:.2f} | {other[1]:.2f} | {res[0][0] / other[0]:.2f} |"
                      if other else " | | |")
        print(cells + f" {'' if target is None else target} |")
    print(f"# load average after: {_load()}")
    return 0


def _references(tmp: Path, args: argparse.Namespace, env: dict[str, str]) -> list[tuple]:
    """The floor references and the peers' scripts (this checkout's environment only)."""
    rows: list[tuple] = []
    floor = tmp / "floor"
    floor.mkdir()
    (floor / "floor_kernel.py").write_text(_FLOOR)
    for label, code in (("python -c 'import numpy' (reference)", "import numpy"),
                        ("one cached @njit call: numba's own start-up (reference)",
                         "import floor_kernel; floor_kernel.f(1.0)")):
        cmd = [sys.executable, "-c", code]
        rows.append((label, [measure(cmd, args.repeat, None,
                                     {**env, "PYTHONPATH": str(floor)})], None))
    if not args.no_peers:
        sico = siconos_python()
        if sico is None:
            print(skipped("Siconos", "apt install python3-siconos"))
        else:
            cmd = [sico, str(PEERS / "siconos_bouncing_ball.py"), "1e-4"]
            rows.append(("Siconos bouncing-ball script (h = 1e-4, 10 s)",
                         [measure(cmd, args.repeat, None, env)], None))
        if not have("mujoco"):
            print(skipped("MuJoCo", "pip install mujoco"))
        else:
            cmd = [sys.executable, str(PEERS / "mujoco_bouncing_ball.py")]
            rows.append(("MuJoCo bouncing-ball script (calibration + run)",
                         [measure(cmd, args.repeat, None, env)], None))
    return rows


if __name__ == "__main__":
    raise SystemExit(main())
