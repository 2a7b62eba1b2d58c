"""Adapters to the peer simulators the benchmarks compare against.

Each peer is optional. A benchmark asks :func:`have` (a module in this interpreter: MuJoCo,
pymunk, Pinocchio) or :func:`siconos_python` (an interpreter that imports Siconos: Debian's
``python3-siconos`` is built for ``/usr/bin/python3`` only, so its scripts run as subprocesses)
and prints :func:`skipped` when the peer is absent. The peer scripts beside this module
(``siconos_bouncing_ball.py``, ``mujoco_bouncing_ball.py``, ``siconos_disk_pile.py``,
``pymunk_disk_pile.py``) set up the same scenes as nsmb's ``bouncing-ball`` and ``disk-pile``
and print their own figures, which the benchmarks parse.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
from functools import cache
from pathlib import Path

PEERS = Path(__file__).resolve().parent
"""Folder of the peer scripts."""

SICONOS_PYTHON = os.environ.get("NSMB_SICONOS_PYTHON", "/usr/bin/python3")
"""Interpreter tried for Siconos (override with the ``NSMB_SICONOS_PYTHON`` variable)."""


def have(module: str) -> bool:
    """Whether ``module`` is importable in this interpreter."""
    return importlib.util.find_spec(module) is not None


@cache
def siconos_python() -> str | None:
    """Path of an interpreter that imports ``siconos``, or ``None``."""
    if not Path(SICONOS_PYTHON).exists():
        return None
    try:
        r = subprocess.run([SICONOS_PYTHON, "-c", "import siconos.kernel"],
                           capture_output=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return SICONOS_PYTHON if r.returncode == 0 else None


def skipped(peer: str, how: str) -> str:
    """The line a benchmark prints for an absent peer."""
    return f"# {peer} peer skipped: not installed ({how})"
