"""Disk-pile scaling: µs/step, µs per contact per step, unconverged steps, penetration vs N.

nsmb's ``disk-pile`` (sparse grid broad phase + warm-started NSGS, optionally
Anderson-accelerated with ``--aa-mem``, and an exact natural-map-residual stop,
:mod:`nsmb.engine.sparse`) beside the pymunk peer
(``benchmarks/peers/pymunk_disk_pile.py``, same box and start grid) when pymunk is installed,
and the Siconos peer (``benchmarks/peers/siconos_disk_pile.py``, Debian's
``/usr/bin/python3``) for the sizes given to ``--siconos``. Compile time is measured apart
(first call) and not in the loop figures; the load average is printed (shared machine).

``--budget K`` runs nsmb's fixed-budget mode (at most K sweeps per step, every step's residual
measured; steps above ``--tol`` counted as ``unconv``) and pymunk with K iterations.
``--trace DT`` samples both every DT seconds outside the timed steps: mechanical energy,
kinetic energy, the largest penetration of the stored positions (the same function for both,
``peers/pymunk_disk_pile.penetration``) and the contact count. ``us/c/step`` divides the loop
time by the contacts summed over all steps; ``us/c_end`` by steps x contacts at the end, the
pymunk script's own definition.

Usage: python benchmarks/bench_disk_pile.py [N ...] [--T T] [--h H] [--tol TOL]
       [--max-iter K] [--aa-mem M] [--budget K] [--trace DT] [--no-peer] [--siconos N ...]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.peers import PEERS, have, siconos_python, skipped  # noqa: E402
from benchmarks.peers.pymunk_disk_pile import energy, penetration, print_trace  # noqa: E402
from nsmb.studies.disk_pile.scene import DEFAULTS, DiskPile  # noqa: E402


def _sample(pile: DiskPile, nc: int) -> tuple[float, float, float, float, int]:
    """``(t, E, kinetic, max penetration, contacts)`` of the pile's current state."""
    q, u = pile.q, pile.u
    e_tot, kin = energy(q[0::3], q[1::3], u[0::3], u[1::3], u[2::3])
    return pile.t, e_tot, kin, penetration(q[0::3], q[1::3], pile.r, 0.5 * pile.width), nc


def bench(n: int, T: float, h: float, tol: float, max_iter: int, aa_mem: int,
          budget: int = 0, trace: float = 0.0) -> dict:
    p = dict(DEFAULTS, n=n, tol=tol, max_iter=max_iter, aa_mem=aa_mem, budget=budget)
    t0 = time.perf_counter()
    DiskPile(p, h).step(1)
    compile_s = time.perf_counter() - t0
    pile = DiskPile(p, h)
    steps = int(round(T / h))
    out = {"res": np.zeros(steps), "its": np.zeros(steps, np.int64),
           "st": np.zeros(steps, np.int64), "nc": np.zeros(steps, np.int64),
           "pen": np.zeros(steps), "lemke": np.zeros(steps, np.int64)}
    every = int(round(trace / h)) if trace > 0 else steps
    rows = [_sample(pile, 0)] if trace > 0 else []
    wall = 0.0
    done = 0
    while done < steps:  # the samples are taken outside the timed steps
        k = min(every, steps - done)
        t0 = time.perf_counter()
        got = pile.step(k, out, done)
        wall += time.perf_counter() - t0
        done += got
        if trace > 0:
            rows.append(_sample(pile, int(out["nc"][done - 1])))
        if got < k:
            break
    nc_sum = int(out["nc"][:done].sum())
    return {"N": n, "steps": done, "nc_end": int(out["nc"][done - 1]),
            "nc_mean": nc_sum / done, "wall_s": wall, "us_step": 1e6 * wall / done,
            "us_c_step": 1e6 * wall / max(nc_sum, 1),
            "us_c_end": 1e6 * wall / done / max(int(out["nc"][done - 1]), 1), "trace": rows,
            "unconverged": int(np.count_nonzero(out["st"][:done])),
            "lemke": int(out["lemke"][:done].sum()),
            "sweeps_mean": float(out["its"][:done].mean()),
            "sweeps_max": int(out["its"][:done].max()),
            "max_res": float(out["res"][:done].max()),
            "pen_max": float(out["pen"][:done].max()), "pen_end": float(out["pen"][done - 1]),
            "inside": pile.inside(), "compile_s": compile_s}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("N", type=int, nargs="*", default=[10, 100, 1000])
    ap.add_argument("--T", type=float, default=2.0)
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("--tol", type=float, default=DEFAULTS["tol"])
    ap.add_argument("--max-iter", type=int, default=DEFAULTS["max_iter"])
    ap.add_argument("--aa-mem", type=int, default=DEFAULTS["aa_mem"],
                    help="Anderson memory (0 = plain NSGS)")
    ap.add_argument("--budget", type=int, default=0,
                    help="fixed-budget mode: at most K sweeps per step (pymunk: K iterations)")
    ap.add_argument("--trace", type=float, default=0.0,
                    help="sample energy and penetration every TRACE seconds")
    ap.add_argument("--no-peer", action="store_true")
    ap.add_argument("--siconos", type=int, nargs="*", default=[],
                    help="also run the Siconos peer for these N")
    a = ap.parse_args()
    mode = f"budget={a.budget}" if a.budget else f"max_iter={a.max_iter}"
    print(f"# nsmb disk-pile: h={a.h} T={a.T} tol={a.tol} {mode} "
          f"aa_mem={a.aa_mem} aa_start={DEFAULTS['aa_start']} mu={DEFAULTS['mu']} "
          f"e={DEFAULTS['e']} (compile/cache-load time apart); load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"{'N':>6} {'steps':>6} {'nc_end':>6} {'nc_mean':>8} {'wall_s':>8} {'us/step':>9} "
          f"{'us/c/step':>9} {'us/c_end':>8} {'unconv':>6} {'lemke':>5} {'sweeps':>7} "
          f"{'max_sw':>6} {'max_res':>8} {'pen_max_m':>9} {'pen_end_m':>9} inside")
    traces = []
    for n in a.N:
        r = bench(n, a.T, a.h, a.tol, a.max_iter, a.aa_mem, a.budget, a.trace)
        traces.append((n, r["trace"]))
        print(f"{r['N']:>6} {r['steps']:>6} {r['nc_end']:>6} {r['nc_mean']:>8.1f} "
              f"{r['wall_s']:>8.2f} {r['us_step']:>9.1f} {r['us_c_step']:>9.2f} "
              f"{r['us_c_end']:>8.2f} "
              f"{r['unconverged']:>6} {r['lemke']:>5} {r['sweeps_mean']:>7.1f} "
              f"{r['sweeps_max']:>6} {r['max_res']:>8.1e} {r['pen_max']:>9.2e} "
              f"{r['pen_end']:>9.2e} {r['inside']}", flush=True)
    for n, rows in traces:
        if rows:
            print_trace(f"nsmb N={n} {mode}", rows)
    if a.siconos:
        python = siconos_python()
        if python is not None:
            cmd = [python, str(PEERS / "siconos_disk_pile.py"), *map(str, a.siconos),
                   "--h", str(a.h), "--T", str(a.T)]
            print("# peer:", " ".join(cmd[1:]), flush=True)
            subprocess.run(cmd, check=False)
        else:
            print(skipped("Siconos", "Debian's python3-siconos for /usr/bin/python3"))
    if a.no_peer:
        return
    if not have("pymunk"):
        print(skipped("pymunk", "pip install pymunk"))
        return
    cmd = [sys.executable, str(PEERS / "pymunk_disk_pile.py"), *map(str, a.N), "--h", str(a.h),
           "--T", str(a.T)]
    if a.budget:
        cmd += ["--iterations", str(a.budget)]
    if a.trace > 0:
        cmd += ["--trace", str(a.trace)]
    print("# peer:", " ".join(cmd[1:]), flush=True)
    subprocess.run(cmd, check=False)


if __name__ == "__main__":
    main()
