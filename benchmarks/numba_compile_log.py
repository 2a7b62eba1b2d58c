"""pytest plugin: log every numba compilation and every test of a run, per xdist worker.

Usage (a fresh clone, so numba's cache is empty)::

    NSMB_COMPILE_LOG=/tmp/compiles.jsonl python -m pytest -q -p benchmarks.numba_compile_log
    python benchmarks/numba_compile_log.py /tmp/compiles.jsonl

Each line of the log is one event of one worker (``gw0``, ``gw1``, or ``main``) with its
start ``t0`` and end ``t1`` (seconds since the epoch): a compilation (``kind`` ``compile``:
the function, its argument types and the seconds it took; nested, so a caller's time includes
the callees it compiled, and the test that triggered it) or a test (``kind`` ``test``: its
node id and seconds, set-up and teardown included). The report gives each worker's span, busy
time and top-level compile time (the critical path of a cold run is the slower worker's span),
the most expensive top-level compilations with the test that triggered them, and the
functions compiled with the same argument types by more than one worker — compile work the
suite did twice (``tests/conftest.py`` warms the kernel families once per run to avoid it).
"""

from __future__ import annotations

import collections
import json
import os
import sys
import time

_current: dict = {"test": "(session start)"}


def _write(path: str, row: dict) -> None:
    with open(path, "a") as f:
        f.write(json.dumps(row) + "\n")


def pytest_configure(config) -> None:
    path = os.environ.get("NSMB_COMPILE_LOG")
    if not path:
        return
    from numba.core import event

    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    # under xdist the controller sees every worker's tests again: only the workers log them
    _current["controller"] = (not hasattr(config, "workerinput")
                              and getattr(config.option, "numprocesses", 0) not in (0, None))

    class _Log(event.Listener):
        def __init__(self) -> None:
            self.started: dict[int, list[float]] = collections.defaultdict(list)

        def on_start(self, ev) -> None:
            self.started[id(ev.data["dispatcher"])].append(time.time())

        def on_end(self, ev) -> None:
            d = ev.data["dispatcher"]
            t0 = self.started[id(d)].pop()
            t1 = time.time()
            fn = getattr(d, "py_func", d)
            # a factory's specialisations share a name: their closure constants tell them apart
            cells = getattr(fn, "__closure__", None) or ()
            consts = [c.cell_contents for c in cells
                      if isinstance(c.cell_contents, bool | int | float | str)]
            _write(path, {"kind": "compile", "worker": worker,
                          "function": f"{fn.__module__}.{fn.__qualname__}"
                          + (f"{tuple(consts)}" if consts else ""),
                          "args": str(ev.data.get("args")), "seconds": round(t1 - t0, 3),
                          "t0": round(t0, 3), "t1": round(t1, 3),
                          "test": _current["test"]})

    event.register("numba:compile", _Log())


def pytest_runtest_logstart(nodeid, location) -> None:
    if os.environ.get("NSMB_COMPILE_LOG"):
        _current["test"] = nodeid
        _current["t0"] = time.time()


def pytest_runtest_logfinish(nodeid, location) -> None:
    path = os.environ.get("NSMB_COMPILE_LOG")
    if not path or _current.get("controller"):
        return
    t1 = time.time()
    _write(path, {"kind": "test", "worker": os.environ.get("PYTEST_XDIST_WORKER", "main"),
                  "test": nodeid, "t0": round(_current.get("t0", t1), 3), "t1": round(t1, 3)})


def _top_level(rows: list[dict]) -> list[dict]:
    """The compilations not nested inside another compilation of the same worker."""
    out: list[dict] = []
    for w in {r["worker"] for r in rows}:
        mine = sorted((r for r in rows if r["worker"] == w), key=lambda r: (r["t0"], -r["t1"]))
        end = -1.0
        for r in mine:
            if r["t0"] >= end:
                out.append(r)
                end = r["t1"]
    return out


def report(path: str, top: int = 25) -> None:
    """Print per-worker spans, the costliest compilations and the duplicated ones."""
    rows = [json.loads(line) for line in open(path)]
    comp = [r for r in rows if r.get("kind", "compile") == "compile"]
    tests = [r for r in rows if r.get("kind") == "test"]
    if tests and all("t0" in r for r in comp):
        start = min(r["t0"] for r in rows)
        print("worker  span (s)  tests (s)  top-level compile (s)  files")
        tl = _top_level(comp)
        for w in sorted({r["worker"] for r in rows}):
            ts = [r for r in tests if r["worker"] == w]
            cs = [r for r in tl if r["worker"] == w]
            span = max(r["t1"] for r in ts + cs) - start if ts + cs else 0.0
            busy = sum(r["t1"] - r["t0"] for r in ts)
            files = len({r["test"].split("::")[0] for r in ts})
            print(f"{w:6s}  {span:8.1f}  {busy:9.1f}  {sum(r['seconds'] for r in cs):21.1f}"
                  f"  {files:5d}")
        print(f"\ncostliest top-level compilations (of {len(tl)}):")
        for r in sorted(tl, key=lambda r: -r["seconds"])[:top]:
            print(f"  {r['seconds']:7.1f} s  {r['worker']:4s}  {r['function']}  <- {r['test']}")
        byfile = collections.defaultdict(float)
        for r in tests:
            byfile[(r["worker"], r["test"].split("::")[0])] += r["t1"] - r["t0"]
        print("\nslowest test files (wall, compiles included):")
        for (w, f), s in sorted(byfile.items(), key=lambda kv: -kv[1])[:top]:
            print(f"  {s:7.1f} s  {w:4s}  {f}")
    by = collections.defaultdict(list)
    for r in comp:
        by[(r["function"], r["args"])].append(r)
    dup = {k: v for k, v in by.items() if len({r["worker"] for r in v}) > 1}
    print(f"\n{len(comp)} compilations, {len(by)} distinct (function, argument types), "
          f"{len(dup)} compiled by more than one worker")
    for (fn, _), v in sorted(dup.items(), key=lambda kv: -max(r["seconds"] for r in kv[1])):
        if not fn.startswith("numba."):
            print(f"  {max(r['seconds'] for r in v):8.1f} s  x{len(v)}  {fn}")


if __name__ == "__main__":
    report(sys.argv[1])
