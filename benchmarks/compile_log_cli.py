"""Per-kernel numba compile cost of one ``nsmb`` command, and the difference between logs.

Usage (an empty cache, so every kernel compiles)::

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/compile_log_cli.py run LOG.json -- \\
        run bouncing-ball --t-final 0.01 --out DIR --quiet
    python benchmarks/compile_log_cli.py report LOG_A.json [LOG_B.json ...]

``run`` executes the ``nsmb`` command line after ``--`` in this process with a listener on
numba's ``numba:compile`` events (as :mod:`benchmarks.numba_compile_log` does for pytest)
and writes every compilation to ``LOG.json``: the function (a factory's specialisation is
named with its scalar closure constants), its argument types, its wall interval and the
process CPU seconds it took. Compilations nest (a caller compiles its callees), so
``report`` gives each function's *self* CPU time, its own time minus that of the
compilations nested directly inside it, side by side for several logs (e.g. two commits),
sorted by the largest. Functions inlined at numba's IR level (``inline="always"``) have no
event of their own: their cost is in their caller's self time. CPU seconds are the
process's (user + system), which a shared machine's load disturbs less than wall time.
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
import time


def record(log: str, argv: list[str]) -> int:
    """Run ``nsmb`` with ``argv``, logging every numba compilation into ``log``."""
    from numba.core import event

    rows: list[dict] = []
    started: dict[int, list[tuple[float, float]]] = collections.defaultdict(list)

    class _Listener(event.Listener):
        def on_start(self, ev) -> None:
            started[id(ev.data["dispatcher"])].append((time.time(), time.process_time()))

        def on_end(self, ev) -> None:
            d = ev.data["dispatcher"]
            t0, c0 = started[id(d)].pop()
            fn = getattr(d, "py_func", d)
            cells = getattr(fn, "__closure__", None) or ()
            consts = [c.cell_contents for c in cells
                      if isinstance(c.cell_contents, bool | int | float | str)]
            rows.append({"function": f"{fn.__module__}.{fn.__qualname__}"
                         + (f"{tuple(consts)}" if consts else ""),
                         "args": str(ev.data.get("args")), "t0": t0, "t1": time.time(),
                         "cpu": time.process_time() - c0})

    event.register("numba:compile", _Listener())
    from nsmb.cli import main

    w0, c0 = time.time(), time.process_time()
    rc = main(argv)
    with open(log, "w") as f:
        json.dump({"argv": argv, "wall": time.time() - w0, "cpu": time.process_time() - c0,
                   "rows": rows}, f)
    return int(rc or 0)


def self_times(rows: list[dict]) -> dict[str, float]:
    """CPU seconds per function, the compilations nested directly inside each one's taken
    out (the innermost enclosing interval is a compilation's parent)."""
    rows = sorted(rows, key=lambda r: (r["t0"], -r["t1"]))
    child = [0.0] * len(rows)
    stack: list[int] = []
    for i, r in enumerate(rows):
        while stack and not (r["t0"] >= rows[stack[-1]]["t0"]
                             and r["t1"] <= rows[stack[-1]]["t1"]):
            stack.pop()
        if stack:
            child[stack[-1]] += r["cpu"]
        stack.append(i)
    out: dict[str, float] = collections.defaultdict(float)
    for r, c in zip(rows, child, strict=True):
        out[r["function"]] += r["cpu"] - c
    return dict(out)


def report(logs: list[str], top: int = 40) -> None:
    """Print the self CPU seconds of the costliest functions, one column per log."""
    data = [json.load(open(p)) for p in logs]
    selfs = [self_times(d["rows"]) for d in data]
    print("process CPU s:  " + "  ".join(f"{d['cpu']:7.1f}" for d in data))
    print("compile CPU s:  " + "  ".join(f"{sum(s.values()):7.1f}" for s in selfs))
    names = sorted(set().union(*selfs), key=lambda k: -max(s.get(k, 0.0) for s in selfs))
    for k in names[:top]:
        print("                " + "  ".join(f"{s.get(k, 0.0):7.2f}" for s in selfs) + f"  {k}")


def _main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run an nsmb command line, logging its compilations")
    r.add_argument("log")
    r.add_argument("nsmb_args", nargs=argparse.REMAINDER)
    p = sub.add_parser("report", help="self CPU seconds per function of one or more logs")
    p.add_argument("logs", nargs="+")
    p.add_argument("--top", type=int, default=40)
    a = ap.parse_args(argv)
    if a.cmd == "run":
        args = a.nsmb_args[1:] if a.nsmb_args[:1] == ["--"] else a.nsmb_args
        if not args:
            raise ValueError(f"nsmb_args must name an nsmb command line after '--'; got {args}")
        return record(a.log, args)
    if a.top < 1:
        raise ValueError(f"top must be at least 1; got {a.top}")
    report(a.logs, a.top)
    return 0


if __name__ == "__main__":
    sys.exit(_main())
