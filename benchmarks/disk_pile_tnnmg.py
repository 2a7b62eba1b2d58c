"""Truncated nonsmooth Newton (TNNMG-type, :mod:`benchmarks.solvers.tnnmg`) vs plain NSGS
on saved hard disk-pile steps.

For each saved step (``DiskPile.step_data()`` dumps; default: the two regression fixtures in
``tests/sweep/fixtures``; ``benchmarks/disk_pile_admm.py --make-dumps DIR`` writes N = 1000
steps) prints, from the step's warm start to the scene's natural-map residual ``tol``:

* plain NSGS (``nsmb.engine.sparse.pgs``, the scene's solver): sweeps, residual,
  wall ms;
* TNNMG: outer (Tresca) problems, iterations (= sweeps), truncated corrections, sparse
  solves (SuperLU factorisations of the body-space KKT matrix), residual, wall ms (of which
  in the sparse solves);
* the unit costs in the same run: one NSGS sweep (its run's wall over its sweeps) and one
  sparse solve (build + SuperLU + solve, from Python), and their ratio.

The TNNMG loop runs from Python (sweeps compiled): compare iteration and solve counts, and
wall times only within one run.

Usage: python benchmarks/disk_pile_tnnmg.py [STEP.npz ...] [--tol TOL] [--max-outer K]
       [--nsgs-cap K]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.solvers import tnnmg as T  # noqa: E402
from nsmb.engine import sparse as K  # noqa: E402
from nsmb.studies.disk_pile.scene import DEFAULTS, body_data  # noqa: E402

FIXTURES = ROOT / "tests" / "sweep" / "fixtures"


def nsgs(d: dict, tol: float, sweeps: int) -> tuple[int, float, float]:
    """Plain NSGS from the warm start: ``(sweeps, residual, wall_s)``."""
    nc = int(d["nc"])
    ln, lt = d["ln"].copy(), d["lt"].copy()
    u = (d["fx"].copy(), d["fy"].copy(), d["fw"].copy())
    t0 = time.perf_counter()
    its, _, res = K.pgs(nc, d["ca"], d["cb"], d["nx"], d["ny"], d["gpre"], ln, lt, d["fx"],
                        d["fy"], d["fw"], *u, body_data(d), float(d["mu"]), float(d["e"]),
                        tol, sweeps, 1.0, np.zeros((nc, 2)))
    return int(its), float(res), time.perf_counter() - t0


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path)
    ap.add_argument("--tol", type=float, default=DEFAULTS["tol"])
    ap.add_argument("--max-outer", type=int, default=150)
    ap.add_argument("--nsgs-cap", type=int, default=200_000)
    a = ap.parse_args(argv)
    files = list(a.files) or sorted(FIXTURES.glob("disk_pile_hard_n*.npz"))
    d0 = dict(np.load(files[0]))          # compile outside the timings
    nsgs(d0, a.tol, 1)
    T.solve_step(d0, tol=a.tol, max_outer=1, max_inner=1)
    print(f"# load average {os.getloadavg()[0]:.1f}; tol {a.tol:g}")
    print("step | contacts | NSGS sweeps (res, ms) | TNNMG outer / iterations / corrections / "
          "solves (res; ms, in solves) | unit: sweep us, solve ms (= sweeps)")
    tot = np.zeros(9)
    for f in files:
        d = dict(np.load(f))
        if int(d["nc"]) == 0:
            continue
        sw, res_n, t_n = nsgs(d, a.tol, a.nsgs_cap)
        r = T.solve_step(d, tol=a.tol, max_outer=a.max_outer)
        t_sweep = t_n / max(sw, 1)
        t_solve = r["solve_s"] / max(r["solves"], 1)
        print(f"{f.name} | {int(d['nc'])} | {sw} ({res_n:.1e}, {1e3 * t_n:.1f}) | "
              f"{r['outer']} / {r['iterations']} / {r['corrections']} / {r['solves']} "
              f"({r['residual']:.1e}; {1e3 * r['wall_s']:.0f}, {1e3 * r['solve_s']:.0f}) | "
              f"{1e6 * t_sweep:.2f}, {1e3 * t_solve:.2f} (= {t_solve / t_sweep:.0f})", flush=True)
        tot += [1, sw, 1e3 * t_n, res_n > a.tol, r["outer"], r["corrections"], r["solves"],
                1e3 * r["wall_s"], r["status"] != 0]
    n, sw, ms_n, fail_n, outer, corr, solves, ms_t, fail_t = tot
    print(f"# {n:.0f} steps: NSGS {sw:.0f} sweeps, {ms_n:.0f} ms, {fail_n:.0f} not converged | "
          f"TNNMG {outer:.0f} outer, {corr:.0f} corrections, {solves:.0f} solves, {ms_t:.0f} ms, "
          f"{fail_t:.0f} not converged")


if __name__ == "__main__":
    main()
