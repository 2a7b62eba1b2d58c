"""Helpers of the reliability tests: run ``python -m nsmb`` of this checkout in a subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def nsmb(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    """``python -m nsmb ARGS`` from the repository root (its ``nsmb`` wins on the path)."""
    return subprocess.run([sys.executable, "-m", "nsmb", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def in_process(capsys, *args: str) -> subprocess.CompletedProcess:
    """``nsmb ARGS`` through :func:`nsmb.cli.main` in this process, its output taken from
    pytest's ``capsys``: the ``returncode``, ``stdout`` and ``stderr`` of :func:`nsmb`'s result,
    without a process start-up (numba, matplotlib). For tests of a command's messages, exit
    status and files; signals, the status a shell sees on interpreter exit and process-level
    imports need :func:`nsmb`."""
    from nsmb.cli import main

    capsys.readouterr()
    status = main(list(args))
    out, err = capsys.readouterr()
    return subprocess.CompletedProcess(["nsmb", *args], status, out, err)


def popen(*args: str, env: dict[str, str] | None = None) -> subprocess.Popen:
    """``python -m nsmb ARGS`` started in the background (stdout/stderr piped)."""
    return subprocess.Popen([sys.executable, "-m", "nsmb", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def strict_load(path: Path):
    """``json.loads`` that refuses ``NaN`` / ``Infinity`` (not JSON)."""
    def bad(c: str):
        raise ValueError(f"{path}: non-JSON constant {c}")
    return json.loads(Path(path).read_text(), parse_constant=bad)


def assert_one_line_error(r: subprocess.CompletedProcess, *words: str) -> None:
    """Exit 2, no traceback, one ``nsmb...: error:`` line naming ``words``."""
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])


def crash_on_second(task):
    """Sweep task function whose worker process dies (no Python exception) on grid point 1."""
    import os

    from nsmb.sweep.tasks import run_task

    if task.index == 1:
        os._exit(1)
    return run_task(task)
