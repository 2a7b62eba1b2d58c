"""pytest plugin: log every numba compilation of a test run, per xdist worker.

Usage (a fresh clone, so numba's cache is empty)::

    NSMB_COMPILE_LOG=/tmp/compiles.jsonl python -m pytest -q -p benchmarks.numba_compile_log
    python benchmarks/numba_compile_log.py /tmp/compiles.jsonl

Each line of the log is one compilation: the worker (``gw0``, ``gw1``, or ``main``), the
function, its argument types and the seconds it took (nested: a caller's time includes the
callees it compiled). The report lists the functions compiled with the same argument types
by more than one worker — compile work the suite did twice (``tests/conftest.py`` warms the
kernel families once per run to avoid it).
"""

from __future__ import annotations

import collections
import json
import os
import sys
import time


def pytest_configure(config) -> None:
    path = os.environ.get("NSMB_COMPILE_LOG")
    if not path:
        return
    from numba.core import event

    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")

    class _Log(event.Listener):
        def __init__(self) -> None:
            self.started: dict[int, list[float]] = collections.defaultdict(list)

        def on_start(self, ev) -> None:
            self.started[id(ev.data["dispatcher"])].append(time.perf_counter())

        def on_end(self, ev) -> None:
            d = ev.data["dispatcher"]
            seconds = time.perf_counter() - self.started[id(d)].pop()
            fn = getattr(d, "py_func", d)
            row = {"worker": worker, "function": f"{fn.__module__}.{fn.__qualname__}",
                   "args": str(ev.data.get("args")), "seconds": round(seconds, 3)}
            with open(path, "a") as f:
                f.write(json.dumps(row) + "\n")

    event.register("numba:compile", _Log())


def report(path: str) -> None:
    """Print the compilations done by more than one worker (the duplicated work)."""
    rows = [json.loads(line) for line in open(path)]
    by = collections.defaultdict(list)
    for r in rows:
        by[(r["function"], r["args"])].append(r)
    dup = {k: v for k, v in by.items() if len({r["worker"] for r in v}) > 1}
    print(f"{len(rows)} compilations, {len(by)} distinct (function, argument types), "
          f"{len(dup)} compiled by more than one worker")
    for (fn, _), v in sorted(dup.items(), key=lambda kv: -max(r["seconds"] for r in kv[1])):
        if not fn.startswith("numba."):
            print(f"  {max(r['seconds'] for r in v):8.1f} s  x{len(v)}  {fn}")


if __name__ == "__main__":
    report(sys.argv[1])
