"""ADMM with a body-space factorisation vs plain NSGS on saved hard disk-pile steps.

For each saved step (``DiskPile.step_data()`` dumps; default: the two regression fixtures in
``tests/sweep/fixtures``) prints

* plain NSGS (``nsmb.engine.sparse.pgs``, the scene's solver) from the step's warm
  start: sweeps to the natural-map residual ``tol`` and wall time;
* the ADMM of :mod:`benchmarks.solvers.admm` from the same warm start: iterations,
  factorisations (one SuperLU of ``a M + W W^T`` per ``rho``), the scene's residual at the
  end, wall time split into factorisations and compiled iterations;
* for each ``--hybrid K``: NSGS for ``K`` sweeps, then ADMM from that iterate;
* the unit costs on this machine: one NSGS sweep, one ADMM iteration, one factorisation
  (best of a few repeats), so the iteration counts can be turned into time.

``--make-dumps DIR`` first writes hard N = 1000 steps: a run with plain NSGS capped at
``--dump-cap`` sweeps, ``step_data()`` every 50 steps from step 200 to ``--dump-t``
(``n1000_k{step}.npz``; the steps of a capped run, so their warm starts are worse than in an
uncapped run).

Usage: python benchmarks/disk_pile_admm.py [STEP.npz ...] [--tol TOL] [--max-iter K]
       [--nsgs-cap K] [--hybrid K ...] [--make-dumps DIR [--dump-n N] [--dump-t T]
       [--dump-cap K]]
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

from benchmarks.solvers import admm as D  # noqa: E402
from nsmb.engine import sparse as K  # noqa: E402
from nsmb.studies.disk_pile.scene import DEFAULTS, DiskPile, body_data  # noqa: E402

FIXTURES = ROOT / "tests" / "sweep" / "fixtures"


def nsgs(d: dict, lam0: np.ndarray | None, tol: float, sweeps: int):
    """Plain NSGS from ``lam0`` (default the warm start): ``(lam, sweeps, residual, wall_s)``."""
    nc = int(d["nc"])
    ln = (d["ln"] if lam0 is None else lam0[:nc]).copy()
    lt = (d["lt"] if lam0 is None else lam0[nc:]).copy()
    u = (d["fx"].copy(), d["fy"].copy(), d["fw"].copy())
    t0 = time.perf_counter()
    its, _, res = K.pgs(nc, d["ca"], d["cb"], d["nx"], d["ny"], d["gpre"], ln, lt, d["fx"],
                        d["fy"], d["fw"], *u, body_data(d), float(d["mu"]), float(d["e"]),
                        tol, sweeps, 1.0, np.zeros((nc, 2)))
    return np.concatenate([ln, lt]), int(its), float(res), time.perf_counter() - t0


def unit_costs(d: dict, repeats: int = 3) -> tuple[float, float, float, int]:
    """Best-of-``repeats`` seconds of one NSGS sweep, one ADMM iteration, one factorisation."""
    nc = int(d["nc"])
    best_sweep = min(nsgs(d, None, 0.0, 200)[3] / 200 for _ in range(repeats))
    Wt, mdiag, cv = D.step_matrices(d)
    fac = D.BodySpaceFactor(Wt, mdiag)
    t_f = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        arrs = fac.factor(0.3)
        t_f.append(time.perf_counter() - t0)
    m, n3 = 2 * nc, mdiag.shape[0]
    x = np.concatenate([d["ln"], d["lt"]])
    y, z = x.copy(), np.zeros(m)
    work = [np.zeros(n3) for _ in range(3)] + [np.zeros(m) for _ in range(3)]
    p, j, v = Wt.indptr.astype(np.int64), Wt.indices.astype(np.int64), Wt.data

    def run(k):  # fixed rho (ratio = inf), no stop (tol = 0)
        return D.admm_iterate(p, j, v, 1.0 / mdiag, *arrs, cv, nc, float(d["mu"]), x, y, z,
                              0.6, 0.5, 1e-6, 2.0, np.inf, 0.0, k, *work)

    run(2)
    t_i = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(200)
        t_i.append((time.perf_counter() - t0) / 200)
    return best_sweep, min(t_i), min(t_f), fac.nnz


def make_dumps(out: Path, n: int, t_end: float, cap: int) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    pile = DiskPile(dict(DEFAULTS, n=n, max_iter=cap, lemke_max=0), 1e-3)
    files = []
    t0 = time.perf_counter()
    for k in range(int(round(t_end / 1e-3))):
        if k >= 200 and k % 50 == 0:
            f = out / f"n{n}_k{k}.npz"
            np.savez_compressed(f, n=n, step=k, **pile.step_data())
            files.append(f)
        pile.step(1)
    print(f"# dumped {len(files)} steps of N = {n} (NSGS capped at {cap} sweeps) to {out} "
          f"in {time.perf_counter() - t0:.0f} s")
    return files


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path)
    ap.add_argument("--tol", type=float, default=DEFAULTS["tol"])
    ap.add_argument("--max-iter", type=int, default=5000, help="ADMM iterations")
    ap.add_argument("--nsgs-cap", type=int, default=200_000, help="NSGS sweeps")
    ap.add_argument("--hybrid", type=int, nargs="*", default=[1000],
                    help="NSGS sweeps before switching to ADMM")
    ap.add_argument("--make-dumps", type=Path, default=None)
    ap.add_argument("--dump-n", type=int, default=1000)
    ap.add_argument("--dump-t", type=float, default=1.5)
    ap.add_argument("--dump-cap", type=int, default=2000)
    a = ap.parse_args(argv)
    files = list(a.files)
    if a.make_dumps is not None:
        files += make_dumps(a.make_dumps, a.dump_n, a.dump_t, a.dump_cap)
    if not files:
        files = sorted(FIXTURES.glob("disk_pile_hard_n*.npz"))
    d0 = dict(np.load(files[0]))  # load the compiled kernels outside the timings
    nsgs(d0, None, a.tol, 1)
    D.solve_step(d0, tol=a.tol, max_iter=1)
    print(f"# load average {os.getloadavg()[0]:.1f}; tol {a.tol:g}; ADMM cap {a.max_iter}; "
          f"NSGS cap {a.nsgs_cap}")
    print("step | contacts | NSGS sweeps (res, ms) | ADMM its / factorisations (res; ms "
          "factor + iterate) | " + " | ".join(f"NSGS {k} -> ADMM its/fact" for k in a.hybrid)
          + " | unit: sweep us, ADMM it us (= sweeps), factor us (= sweeps), LU nnz")
    tot = {"nsgs": 0, "nsgs_ms": 0.0, "admm": 0, "fact": 0, "admm_ms": 0.0, "n": 0,
           "nsgs_fail": 0, "admm_fail": 0}
    for f in files:
        d = dict(np.load(f))
        if int(d["nc"]) == 0:
            continue
        _, sw, res_n, t_n = nsgs(d, None, a.tol, a.nsgs_cap)
        r = D.solve_step(d, tol=a.tol, max_iter=a.max_iter)
        hy = []
        for k in a.hybrid:
            lam_k, sk, res_k, t_k = nsgs(d, None, a.tol, k)
            h = tot.setdefault(f"hybrid {k}", {"sweeps": 0, "admm": 0, "fact": 0, "ms": 0.0,
                                               "fail": 0})
            h["sweeps"] += sk
            h["ms"] += 1e3 * t_k
            if res_k <= a.tol:
                hy.append(f"{sk} sweeps, no ADMM")
                continue
            rk = D.solve_step(d, lam0=lam_k, tol=a.tol, max_iter=a.max_iter)
            h["admm"] += rk["iterations"]
            h["fact"] += rk["factorizations"]
            h["ms"] += 1e3 * (rk["factor_s"] + rk["iterate_s"])
            h["fail"] += rk["status"] != 0
            hy.append(f"{rk['iterations']}/{rk['factorizations']}"
                      + ("" if rk["status"] == 0 else f" (res {rk['residual']:.1e})"))
        ts, ti, tf, nnz = unit_costs(d)
        ms = 1e3 * (r["factor_s"] + r["iterate_s"])
        print(f"{f.name} | {int(d['nc'])} | {sw} ({res_n:.1e}, {1e3 * t_n:.1f}) | "
              f"{r['iterations']} / {r['factorizations']} ({r['residual']:.1e}; "
              f"{1e3 * r['factor_s']:.1f} + {1e3 * r['iterate_s']:.1f}) | " + " | ".join(hy)
              + f" | {1e6 * ts:.2f}, {1e6 * ti:.1f} (= {ti / ts:.0f}), {1e6 * tf:.0f} "
              f"(= {tf / ts:.0f}), {nnz}", flush=True)
        tot["n"] += 1
        tot["nsgs"] += sw
        tot["nsgs_ms"] += 1e3 * t_n
        tot["admm"] += r["iterations"]
        tot["fact"] += r["factorizations"]
        tot["admm_ms"] += ms
        tot["nsgs_fail"] += res_n > a.tol
        tot["admm_fail"] += r["status"] != 0
    print(f"# {tot['n']} steps: NSGS {tot['nsgs']} sweeps, {tot['nsgs_ms']:.0f} ms, "
          f"{tot['nsgs_fail']} not converged | ADMM {tot['admm']} iterations, {tot['fact']} "
          f"factorisations, {tot['admm_ms']:.0f} ms, {tot['admm_fail']} not converged")
    for k in a.hybrid:
        h = tot.get(f"hybrid {k}")
        if h:
            print(f"#   NSGS {k} -> ADMM: {h['sweeps']} sweeps + {h['admm']} iterations, "
                  f"{h['fact']} factorisations, {h['ms']:.0f} ms, {h['fail']} not converged")


if __name__ == "__main__":
    main()
