"""A dependency-free text progress bar for long runs (written to stderr)."""

from __future__ import annotations

import sys
import time
from typing import TextIO

#: The compile line: honest about the one-off cost (measured: 47-64 s for nonfixed-grasp,
#: 59-139 s for fixed-grasp on 2 shared cores, empty cache; docs/engine.md "Compilation").
COMPILE_MESSAGE = "compiling kernels (one-off, about a minute; cached afterwards)"


class ProgressBar:
    """``with ProgressBar(total) as bar: bar.update(n_done)``; silent if ``enabled`` is False.

    On exit the bar shows the last count given to :meth:`update`, so a run that stopped early
    does not show 100 %.
    """

    def __init__(self, total: int, *, label: str = "steps", enabled: bool = True,
                 stream: TextIO | None = None, width: int = 30) -> None:
        self.total = max(int(total), 1)
        self.label = label
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.width = width
        self._t0 = time.perf_counter()
        self._last = -1.0
        self._done = -1

    def update(self, done: int, *, force: bool = False) -> None:
        """Show ``done`` of ``total`` (at most every 0.2 s unless finished or ``force``)."""
        if not self.enabled or (done == self._done and not force):
            return
        self._done = done
        now = time.perf_counter()
        if done < self.total and now - self._last < 0.2 and not force:
            return
        self._last = now
        frac = min(done / self.total, 1.0)
        fill = int(round(frac * self.width))
        el = now - self._t0
        eta = el / frac - el if frac > 0 else float("nan")
        self.stream.write(f"\r[{'#' * fill}{'.' * (self.width - fill)}] {100 * frac:5.1f}% "
                          f"{done}/{self.total} {self.label}  {el:6.1f}s  eta {eta:6.1f}s")
        self.stream.flush()

    def __enter__(self) -> ProgressBar:
        if self.enabled:
            Ticker.end_all()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.enabled:  # the count reached, not the total: a stopped run shows where
            self.update(max(self._done, 0), force=True)
            self.stream.write("\n")
            self.stream.flush()



class Ticker:
    """``with Ticker(message, enabled=...) as tk:`` shows ``message … 12 s`` on stderr, updated
    every second once the block has lasted ``delay`` seconds, for work that reports no
    progress of its own (compiling the kernels, a scene without a progress bar).

    numba's compiler runs Python code, so the background thread gets its turn. Entering a
    ticker or a :class:`ProgressBar` ends the line of the ticker shown before it (one line at a
    time on the terminal). :attr:`seconds` is the time the block took.
    """

    _active: list[Ticker] = []

    def __init__(self, message: str, *, enabled: bool = True, stream: TextIO | None = None,
                 delay: float = 1.0) -> None:
        self.message = message
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.delay = delay
        self.seconds = 0.0
        self._stop = None
        self._thread = None
        self._shown = False
        self._t0 = 0.0

    @classmethod
    def end_all(cls) -> None:
        """End the line of every running ticker (a new line of output takes over)."""
        for t in list(cls._active):
            t._halt()

    def _tick(self) -> None:
        if self._stop.wait(self.delay):
            return
        while True:
            el = time.perf_counter() - self._t0
            self.stream.write(f"\r{self.message} … {el:4.0f} s")
            self.stream.flush()
            self._shown = True
            if self._stop.wait(1.0):
                return

    def _halt(self) -> None:
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join()
        self._thread = None
        if self in Ticker._active:
            Ticker._active.remove(self)
        if self._shown:
            el = time.perf_counter() - self._t0
            self.stream.write(f"\r{self.message} … {el:4.0f} s\n")
            self.stream.flush()

    def __enter__(self) -> Ticker:
        self._t0 = time.perf_counter()
        if self.enabled:
            import threading

            Ticker.end_all()
            self._stop = threading.Event()
            self._thread = threading.Thread(target=self._tick, daemon=True)
            Ticker._active.append(self)
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.seconds = time.perf_counter() - self._t0
        self._halt()
