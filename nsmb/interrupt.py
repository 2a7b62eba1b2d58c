"""Ctrl-C / SIGTERM for the command line: stop a run between step batches, keep its steps.

:func:`install` (called by ``nsmb``'s ``main``) replaces the handlers of ``SIGINT`` and
``SIGTERM``. While a stepping loop is inside :func:`armed`, a signal only records a stop
request, which the loop reads with :func:`requested` between two compiled batches (sized by
:class:`Batches` to about 0.1 s of wall time) and then returns the steps done so far. Outside
such a loop (imports, writing files) a signal raises :class:`Interrupted` at once. A second
signal during an armed loop also raises, for a loop that does not return.

While numba compiles, a signal that arrives during a call into LLVM (optimising or
emitting machine code) or while numba reads or writes its on-disk cache is only recorded.
Raised inside LLVM, the exception would land in one of the ctypes callbacks LLVM makes into
Python, where Python prints "Exception ignored on calling ctypes callback function" and
drops it, and numba then fails with a traceback of its own ("no compiled object yet").
The same holds while a compiled extension module initialises (numpy's or matplotlib's,
which import Python modules from C): raised there, the exception becomes an
``ImportError`` of the extension's own, or a fatal error at exit. The request is raised
as :class:`Interrupted` at the first Python function call or return outside all of these
(found by a profile function that is set only while a request waits), or, inside an armed
loop, left for the loop to read. A cache entry is therefore written whole (index and data
file) or not at all, and no temporary file of numba's is left in the cache directory.

Library callers that never call :func:`install` keep Python's default behaviour.
"""

from __future__ import annotations

import contextlib
import importlib.machinery
import signal
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

_NAMES = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM"}
_state: dict = {"signal": None, "armed": 0, "installed": False, "deferred": False}


class Interrupted(BaseException):  # noqa: N818 (a signal, not an error)
    """Raised by the installed handler outside an armed loop; ``exit_status`` is 128 + signum."""

    def __init__(self, signum: int) -> None:
        super().__init__(_NAMES.get(signum, f"signal {signum}"))
        self.signum = signum
        self.name = _NAMES.get(signum, f"signal {signum}")
        self.exit_status = 128 + int(signum)


def in_llvm() -> bool:
    """True while the calling thread is inside a call into LLVM (it holds llvmlite's lock:
    optimising, emitting or loading machine code, and the ctypes callbacks LLVM makes into
    Python meanwhile); False when llvmlite is not imported.

    Should llvmlite's lock not be found where this looks for it, the answer is whether the
    thread holds numba's compiler lock, which every compile and cache load holds."""
    ffi = sys.modules.get("llvmlite.binding.ffi")
    if ffi is None:
        return False
    # a module still being imported may not have ``lib`` yet (a signal during that import)
    lock = getattr(getattr(getattr(ffi, "lib", None), "_lock", None), "_lock", None)
    owned = getattr(lock, "_is_owned", None)
    if owned is None:
        lock = getattr(sys.modules.get("numba.core.compiler_lock"), "global_compiler_lock", None)
        return lock is not None and bool(lock.is_locked())
    return bool(owned())


_CACHE_MODULE = str(Path("numba", "core", "caching.py"))


_EXTENSION_INIT = ("create_module", "exec_module")


def _in_extension_init(frame: FrameType) -> bool:
    """Whether ``frame`` is the import system running a compiled extension's initialisation
    (``ExtensionFileLoader.create_module`` / ``exec_module``)."""
    code = frame.f_code
    if code.co_name not in _EXTENSION_INIT or not code.co_filename.startswith("<frozen"):
        return False
    return isinstance(frame.f_locals.get("self"), importlib.machinery.ExtensionFileLoader)


def _unsafe(frame: FrameType | None) -> bool:
    """Whether an exception raised at ``frame`` would break numba or be lost: inside LLVM,
    inside numba's cache I/O, inside a finaliser (``__del__``, whose exceptions Python
    prints and drops), or inside a compiled extension's initialisation (which turns any
    exception into an ``ImportError`` of its own, e.g. numpy's "PyCapsule_Import could not
    import module", or matplotlib's "initialization failed" followed by a fatal error at
    exit)."""
    if in_llvm():
        return True
    while frame is not None:
        code = frame.f_code
        if (code.co_name == "__del__" or code.co_filename.endswith(_CACHE_MODULE)
                or _in_extension_init(frame)):
            return True
        frame = frame.f_back
    return False


def _safe_point(frame: FrameType, event: str, arg: object) -> None:
    """The main thread's profile function while a request is deferred: at the first Python
    call or return outside :func:`_unsafe` code it restores the previous profile function
    and raises the request as :class:`Interrupted` (inside an armed loop only a second
    signal raises; the loop reads the first with :func:`requested`)."""
    if event not in ("call", "return") or _unsafe(frame):
        return
    _resume_profile()
    deferred, _state["deferred"] = _state["deferred"], False
    s = _state["signal"]
    if s is not None and deferred and (not _state["armed"] or deferred == "again"):
        raise Interrupted(s)


def _resume_profile() -> None:
    """Put back the profile function :func:`_handler` replaced by :func:`_safe_point`."""
    if "profile" in _state:
        sys.setprofile(_state.pop("profile"))


def _handler(signum: int, frame: FrameType | None) -> None:
    first = _state["signal"] is None
    if first:
        _state["signal"] = signum
    if _unsafe(frame):  # record only: the next safe point acts on it
        if _state["deferred"] != "again":
            _state["deferred"] = "first" if first else "again"
        if "profile" not in _state:
            _state["profile"] = sys.getprofile()
            sys.setprofile(_safe_point)
        return
    if _state["armed"] and first:
        return
    raise Interrupted(signum)


def install() -> None:
    """Install the handlers (main thread only; a no-op elsewhere) and clear any request."""
    _state["signal"] = None
    if threading.current_thread() is not threading.main_thread():
        return
    _state["deferred"] = False
    _resume_profile()
    for s in _NAMES:
        signal.signal(s, _handler)
    _state["installed"] = True


@contextlib.contextmanager
def installed() -> Iterator[None]:
    """:func:`install` for the duration of the block; on exit the previous handlers are
    restored and any stop request is cleared."""
    if threading.current_thread() is not threading.main_thread():
        _state["signal"] = None
        try:
            yield
        finally:
            _state["signal"] = None
        return
    prev = {s: signal.getsignal(s) for s in _NAMES}
    install()
    try:
        yield
    finally:
        for s, h in prev.items():
            signal.signal(s, h)
        _state["installed"] = False
        # a request belongs to the command that received it: a later run in the same
        # process (a notebook, a test session) starts clean
        _state["signal"] = None
        _state["deferred"] = False
        _resume_profile()


def requested() -> int | None:
    """The signal number of a pending stop request, or ``None``."""
    return _state["signal"]


def reason() -> str | None:
    """``"interrupted by SIGINT"`` (or SIGTERM) when a stop was requested, else ``None``."""
    s = _state["signal"]
    return None if s is None else f"interrupted by {_NAMES.get(s, f'signal {s}')}"


def exit_status() -> int | None:
    """128 + the signal number of a pending request (130 SIGINT, 143 SIGTERM), or ``None``."""
    s = _state["signal"]
    return None if s is None else 128 + int(s)


@contextlib.contextmanager
def armed() -> Iterator[None]:
    """Inside the block a signal only sets the request (the loop polls :func:`requested`)."""
    _state["armed"] += 1
    try:
        yield
    finally:
        _state["armed"] -= 1


class Batches:
    """Batch sizes for a compiled loop so that each call takes about ``target_s`` seconds.

    The first batch is ``first`` steps; each next one is scaled by the measured wall time
    per step (growth at most ×8 a batch), so a stop request is seen within about
    ``target_s`` even for slow steps. ``max_size`` caps a batch (a loop that steps into a
    fixed window of rows, e.g. a run storing every N-th state).
    """

    def __init__(self, total: int, *, target_s: float = 0.1, first: int = 16,
                 max_size: int | None = None) -> None:
        self.total = int(total)
        self.target_s = float(target_s)
        self.max_size = None if max_size is None else max(1, int(max_size))
        self.size = max(1, min(int(first), self.total, self.max_size or int(first)))
        self._t = 0.0

    def next(self, done: int) -> int:
        """The end index of the batch that starts at ``done``."""
        self._t = time.perf_counter()
        return min(self.total, done + self.size)

    def measured(self, steps: int) -> None:
        """Report that the last batch of ``steps`` steps finished; adapts the next size."""
        dt = time.perf_counter() - self._t
        if steps <= 0:
            return
        per = dt / steps
        want = int(self.target_s / per) if per > 0 else 8 * self.size
        self.size = max(1, min(want, 8 * self.size, self.max_size or 8 * self.size))
