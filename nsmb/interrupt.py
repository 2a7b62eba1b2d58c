"""Ctrl-C / SIGTERM for the command line: stop a run between step batches, keep its steps.

:func:`install` (called by ``nsmb``'s ``main``) replaces the handlers of ``SIGINT`` and
``SIGTERM``. While a stepping loop is inside :func:`armed`, a signal only records a stop
request, which the loop reads with :func:`requested` between two compiled batches (sized by
:class:`Batches` to about 0.1 s of wall time) and then returns the steps done so far. Outside
such a loop (imports, compilation, writing files) a signal raises :class:`Interrupted` at
once. A second signal during an armed loop also raises, for a loop that does not return.
Library callers that never call :func:`install` keep Python's default behaviour.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Iterator
from types import FrameType

_NAMES = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM"}
_state: dict = {"signal": None, "armed": 0, "installed": False}


class Interrupted(BaseException):  # noqa: N818 (a signal, not an error)
    """Raised by the installed handler outside an armed loop; ``exit_status`` is 128 + signum."""

    def __init__(self, signum: int) -> None:
        super().__init__(_NAMES.get(signum, f"signal {signum}"))
        self.signum = signum
        self.name = _NAMES.get(signum, f"signal {signum}")
        self.exit_status = 128 + int(signum)


def _handler(signum: int, frame: FrameType | None) -> None:
    first = _state["signal"] is None
    if first:
        _state["signal"] = signum
    if _state["armed"] and first:
        return
    raise Interrupted(signum)


def install() -> None:
    """Install the handlers (main thread only; a no-op elsewhere) and clear any request."""
    _state["signal"] = None
    if threading.current_thread() is not threading.main_thread():
        return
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
