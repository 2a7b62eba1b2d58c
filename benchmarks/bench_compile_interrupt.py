"""How long Ctrl-C can wait during a first run's compilation: the main thread's calls into LLVM.

A signal that arrives while numba is inside LLVM is acted on when that call returns
(:mod:`nsmb.interrupt`), so the longest single call bounds the wait. Usage, with an empty
cache so everything compiles::

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/bench_compile_interrupt.py [PROBLEM]

prints the wall time of a 10-step run of ``PROBLEM`` (default ``bouncing-ball``), the number
of calls into LLVM, their total and the longest.
"""

from __future__ import annotations

import sys
import threading
import time

from numba.core import event


class _LLVMCalls(event.Listener):
    """Durations of the main thread's outermost holds of llvmlite's lock."""

    def __init__(self) -> None:
        self.depth = 0
        self.t0 = 0.0
        self.durations: list[float] = []

    def on_start(self, ev: event.Event) -> None:
        if threading.current_thread() is threading.main_thread():
            if self.depth == 0:
                self.t0 = time.perf_counter()
            self.depth += 1

    def on_end(self, ev: event.Event) -> None:
        if threading.current_thread() is threading.main_thread():
            self.depth -= 1
            if self.depth == 0:
                self.durations.append(time.perf_counter() - self.t0)


def main(problem: str = "bouncing-ball") -> None:
    calls = _LLVMCalls()
    event.register("numba:llvm_lock", calls)
    t0 = time.perf_counter()
    from nsmb.studies import get_scene, run_scene

    scene = get_scene(problem)
    run_scene(scene, {}, h=scene.h, t_final=10 * scene.h)
    wall = time.perf_counter() - t0
    d = calls.durations
    print(f"{problem}: {wall:.1f} s wall; {len(d)} calls into LLVM, {sum(d):.1f} s in total, "
          f"longest {max(d, default=0.0):.2f} s")


if __name__ == "__main__":
    main(*sys.argv[1:])
