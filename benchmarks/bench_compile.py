"""Where the first run's compile time goes: ``nsmb run`` with a per-function compile profile.

Runs ``nsmb run ARGS...`` in this process with a listener on numba's ``numba:compile`` events
and prints, per compiled function, the compile time *exclusive* of the functions it compiled
in turn (typing, lowering and LLVM optimisation of its own module, which links in its callees),
the inclusive time of its longest compile, and how many signatures it compiled (more than one:
a second specialisation, e.g. a read-only array or a literal argument). For a cold measurement
give the process an empty cache, which it then fills::

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/bench_compile.py \\
        run nonfixed-grasp --out /tmp/nf --t-final 0.01

With a filled cache (a second run) nothing compiles and the figure is the cache load.
``--top N`` limits the table (default 40); ``--json FILE`` also writes every compile as
``[function, signature, inclusive_s, exclusive_s, caller]``. Both go before ``run``.
"""

from __future__ import annotations

import json
import sys
import time
from collections import defaultdict

import numba.core.event as ev


class CompileProfile(ev.Listener):
    """Records ``(name, signature, inclusive_s, exclusive_s, caller)`` per compile."""

    def __init__(self) -> None:
        self.rows: list[tuple[str, str, float, float, str]] = []
        self._stack: list[list] = []

    @staticmethod
    def _name(data: dict) -> str:
        f = data["dispatcher"].py_func
        return f"{f.__module__}.{f.__qualname__}"

    def on_start(self, event: ev.Event) -> None:
        caller = self._name(self._stack[-1][2]) if self._stack else ""
        self._stack.append([time.perf_counter(), 0.0, event.data, caller])

    def on_end(self, event: ev.Event) -> None:
        t0, children, data, caller = self._stack.pop()
        dt = time.perf_counter() - t0
        if self._stack:
            self._stack[-1][1] += dt
        self.rows.append((self._name(data), str(data["args"]), dt, dt - children, caller))

    def table(self, top: int) -> str:
        """Per function: exclusive s, longest inclusive s, signatures; sorted by exclusive."""
        agg: dict[str, list] = defaultdict(lambda: [0.0, 0.0, 0])
        for name, _sig, inc, exc, _caller in self.rows:
            a = agg[name]
            a[0] += exc
            a[1] = max(a[1], inc)
            a[2] += 1
        lines = [f"{'excl s':>8} {'incl s':>8} {'sigs':>4}  function"]
        for name, (exc, inc, n) in sorted(agg.items(), key=lambda kv: -kv[1][0])[:top]:
            lines.append(f"{exc:8.2f} {inc:8.2f} {n:4d}  {name}")
        return "\n".join(lines)


def main(argv: list[str]) -> int:
    """Profile ``nsmb`` with ``argv`` (optionally led by ``--top N``); returns its exit code."""
    top, dump = 40, None
    while argv[:1] in (["--top"], ["--json"]):
        if argv[0] == "--top":
            top = int(argv[1])
        else:
            dump = argv[1]
        argv = argv[2:]
    prof = CompileProfile()
    ev.register("numba:compile", prof)
    from nsmb.cli import main as nsmb_main

    t0 = time.perf_counter()
    rc = nsmb_main(argv)
    wall = time.perf_counter() - t0
    total = sum(r[3] for r in prof.rows)
    print(f"nsmb exit {rc}; wall {wall:.1f} s; compiling {total:.1f} s in {len(prof.rows)} "
          f"compiles", file=sys.stderr)
    print(prof.table(top), file=sys.stderr)
    if dump is not None:
        with open(dump, "w") as f:
            json.dump(prof.rows, f, indent=0)
    return rc


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
