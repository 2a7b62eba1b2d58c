"""A dependency-free text progress bar for long runs (written to stderr)."""

from __future__ import annotations

import sys
import time
from typing import TextIO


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
        return self

    def __exit__(self, *exc: object) -> None:
        if self.enabled:  # the count reached, not the total: a stopped run shows where
            self.update(max(self._done, 0), force=True)
            self.stream.write("\n")
            self.stream.flush()
