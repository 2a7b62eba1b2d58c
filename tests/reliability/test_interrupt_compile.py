"""Ctrl-C / SIGTERM while numba compiles a first run's kernels (empty cache): one line, exit
130 / 143, no traceback and no "Exception ignored", nothing written, the cache left whole.

The signal is sent by the child itself (:mod:`tests.reliability.llvm_signal`) once its main
thread has spent 0.1 s inside an LLVM call that emits machine code, where a signal acted on
at once breaks numba. Each case costs the child's start-up plus the first such call, 4-15 s
on two shared cores; the compile itself is cut short. A signal while numba writes a cache
entry is checked on a one-line kernel (a second or two).
"""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from nsmb import interrupt
from tests.reliability.helpers import ROOT
from tests.reliability.llvm_signal import EMITTING


def _interrupt_compile(tmp_path: Path, sig: str, out: Path) -> subprocess.CompletedProcess:
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    marker = tmp_path / "marker"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    r = subprocess.run([sys.executable, "-m", "tests.reliability.llvm_signal", sig,
                        str(marker), "run", "bouncing-ball", "--out", str(out)],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert marker.read_text() in EMITTING, "the signal was not sent inside LLVM"
    return r


def _assert_cache_whole(cache: Path) -> None:
    """No temporary file of numba's, and every index entry has its data file."""
    assert not [p.name for p in cache.rglob("*.tmp.*")]
    entries = 0
    for index in cache.rglob("*.nbi"):
        with open(index, "rb") as f:
            pickle.load(f)  # numba's cache format version
            _stamp, overloads = pickle.loads(f.read())
        for data_name in overloads.values():
            assert (index.parent / data_name).is_file(), (index, data_name)
            entries += 1
    assert entries > 0  # the kernels compiled before the signal were cached


def _assert_one_line(r: subprocess.CompletedProcess, sig: str, out: Path, kept: str) -> None:
    """Exit 128 + signum, no output, and the one line saying nothing was saved."""
    assert "Exception ignored" not in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert r.returncode == 128 + getattr(signal, sig), r.stderr
    assert r.stderr.splitlines() == [
        f"nsmb: interrupted by {sig} before the first step; nothing to save, nothing "
        f"written to {out}{kept}"], r.stderr
    assert r.stdout == ""


def test_sigint_while_compiling_is_one_line_130_and_writes_nothing(tmp_path):
    out = tmp_path / "new" / "run"
    r = _interrupt_compile(tmp_path, "SIGINT", out)
    _assert_one_line(r, "SIGINT", out, "")
    assert r.returncode == 130
    assert not (tmp_path / "new").exists()  # the directories --out created are removed
    _assert_cache_whole(tmp_path / "numba-cache")


def test_sigterm_while_compiling_is_143_and_keeps_the_earlier_run(tmp_path, short_ball):
    before = {p.name: p.read_bytes() for p in short_ball.iterdir()}
    r = _interrupt_compile(tmp_path, "SIGTERM", short_ball)
    _assert_one_line(r, "SIGTERM", short_ball, " (it keeps its earlier run)")
    assert r.returncode == 143
    assert {p.name: p.read_bytes() for p in short_ball.iterdir()} == before
    _assert_cache_whole(tmp_path / "numba-cache")


def _call() -> int:
    return 1


def test_a_signal_inside_llvm_waits_for_the_first_python_call_outside():
    """In process: the handler only records a signal while llvmlite's lock is held (what a
    call into LLVM holds); the first Python call after the lock is released raises it."""
    from llvmlite.binding import ffi

    prof = sys.getprofile()
    with interrupt.installed():
        with pytest.raises(interrupt.Interrupted) as exc, ffi.lib._lock:
            assert interrupt.in_llvm()
            interrupt._handler(signal.SIGINT, sys._getframe())  # what a real signal runs
            assert _call() == 1  # still inside: not raised
            assert interrupt.requested() == signal.SIGINT
        assert exc.value.exit_status == 130
        assert not interrupt.in_llvm()
        assert sys.getprofile() is prof  # the safe-point hook is gone with the request
        assert _call() == 1
    assert interrupt.requested() is None


def test_inside_an_armed_loop_the_first_deferred_signal_is_left_to_the_loop():
    from llvmlite.binding import ffi

    prof = sys.getprofile()
    with interrupt.installed(), interrupt.armed():
        with ffi.lib._lock:
            interrupt._handler(signal.SIGTERM, sys._getframe())
        assert _call() == 1  # past the safe point: recorded, not raised
        assert interrupt.requested() == signal.SIGTERM and sys.getprofile() is prof
        with pytest.raises(interrupt.Interrupted), ffi.lib._lock:  # a second one raises
            interrupt._handler(signal.SIGTERM, sys._getframe())


_KERNEL = """from numba import njit


@njit(cache=True)
def f(x):
    return 2.0 * x + 1.0
"""

# the handler runs while numba's cache writer is on the stack, as a signal arriving during
# the write of the data file would; the request is raised once the write is done
_WRITE = """import signal, sys
from numba.core import caching
from nsmb import interrupt
import kernel

real = caching.IndexDataCacheFile._save_data


def save_data(self, name, data):
    interrupt._handler(signal.SIGINT, sys._getframe())
    real(self, name, data)


caching.IndexDataCacheFile._save_data = save_data
with interrupt.installed():
    try:
        kernel.f(2.0)
    except interrupt.Interrupted as exc:
        print("interrupted", exc.exit_status)
"""

_LOAD = """import kernel

print(kernel.f(2.0), sum(kernel.f.stats.cache_hits.values()))
"""


def test_a_signal_while_numba_writes_its_cache_leaves_a_whole_entry(tmp_path):
    (tmp_path / "kernel.py").write_text(_KERNEL)
    cache = tmp_path / "numba-cache"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache),
           "PYTHONPATH": os.pathsep.join([str(tmp_path), str(ROOT)])}

    def child(code: str) -> str:
        r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
        return r.stdout.strip()

    assert child(_WRITE) == "interrupted 130"
    _assert_cache_whole(cache)
    assert child(_LOAD) == "5.0 1"  # the next process loads the entry: one cache hit
