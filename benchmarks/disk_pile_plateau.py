"""Why the hard disk-pile steps are hard: residual plateaus and the contacts that end them.

For each saved step (default: the two regression fixtures in ``tests/sweep/fixtures``) prints

1. the exact natural-map residual of plain NSGS (``nsmb.engine.sparse.pgs``) after
   1, 10, 100, 1000, 10 000, ... sweeps — a fast drop to a plateau just above ``tol``, a long
   flat stretch, then a fall to round-off;
2. the contacts whose impulses change most between the plateau (``--plateau`` sweeps) and the
   converged solution, with their bodies (wall partners: -1 floor, -2 left, -3 right) — on the
   N = 100 fixture the corner disk's floor and wall contacts, a self-equilibrated "wedge";
3. the sweeps NSGS needs when the contacts of every disk touching two walls (the corners) are
   solved jointly and exactly after each sweep (``contact.kernels.lemke_planar`` on their
   Delassus block, the other impulses frozen).

Item 3 runs the block solves from Python: it counts sweeps, it does not time them (a compiled
version of such block solves did not pay off in wall time; docs/sweeps.md).

Usage: python benchmarks/disk_pile_plateau.py [STEP.npz ...] [--plateau K] [--tol TOL]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from contact.kernels import lemke_planar  # noqa: E402
from nsmb.engine import sparse as K  # noqa: E402
from nsmb.studies.disk_pile.scene import body_data  # noqa: E402

FIXTURES = ROOT / "tests" / "sweep" / "fixtures"


def _pgs(d, ln, lt, u, tol, sweeps):
    return K.pgs(int(d["nc"]), d["ca"], d["cb"], d["nx"], d["ny"], d["gpre"], ln, lt, d["fx"],
                 d["fy"], d["fw"], *u, body_data(d), float(d["mu"]), float(d["e"]), tol,
                 sweeps, 1.0, np.zeros((int(d["nc"]), 2)))


def residual_history(d, tol, caps=(1, 10, 100, 1000, 10_000, 100_000)):
    """``[(sweeps, residual), ...]`` of plain NSGS from the step's warm start."""
    ln, lt = d["ln"].copy(), d["lt"].copy()
    u = (d["fx"].copy(), d["fy"].copy(), d["fw"].copy())
    out, done = [], 0
    for cap in caps:
        its, st, res = _pgs(d, ln, lt, u, tol, cap - done)
        done += its
        out.append((done, res))
        if st == K.CONVERGED:
            break
    return out


def plateau_changes(d, plateau, tol, top=6):
    """Contacts with the largest impulse change from ``plateau`` sweeps to convergence."""
    ln, lt = d["ln"].copy(), d["lt"].copy()
    u = (d["fx"].copy(), d["fy"].copy(), d["fw"].copy())
    _pgs(d, ln, lt, u, 0.0, plateau)
    ln0, lt0 = ln.copy(), lt.copy()
    its, st, _ = _pgs(d, ln, lt, u, tol, 1_000_000)
    change = np.maximum(np.abs(ln - ln0), np.abs(lt - lt0))
    idx = np.argsort(-change)[:top]
    return its + plateau, st, [(int(d["ca"][c]), int(d["cb"][c]), float(change[c])) for c in idx]


def corner_block_sweeps(d, tol, max_sweeps=200_000):
    """Sweeps of NSGS + an exact joint solve of each corner disk's contacts after every sweep."""
    nc, bd = int(d["nc"]), body_data(d)
    mu, e = float(d["mu"]), float(d["e"])
    ca, cb = d["ca"][:nc], d["cb"][:nc]
    walls = {b: int(np.sum((ca == b) & (cb < 0))) for b in np.unique(ca)}
    blocks = [np.flatnonzero((ca == b) | (cb == b)) for b, k in walls.items() if k >= 2]
    ln, lt = d["ln"].copy(), d["lt"].copy()
    ux, uy, uw = d["fx"].copy(), d["fy"].copy(), d["fw"].copy()
    args = (nc, d["ca"], d["cb"], d["nx"], d["ny"], d["gpre"])
    K.rebuild_velocity(*args[:5], ln, lt, d["fx"], d["fy"], d["fw"], ux, uy, uw, bd)
    dg = np.zeros((nc, 2))
    K.local_inverse(nc, d["ca"], d["cb"], bd, 1.0, dg)
    for it in range(1, max_sweeps + 1):
        K.sweep(*args, ln, lt, ux, uy, uw, bd, mu, e, dg)
        for blk in blocks:
            k = blk.size
            G_b, xi_b = K.dense_problem(k, ca[blk], cb[blk], d["nx"][blk], d["ny"][blk],
                                        d["gpre"][blk], ux, uy, uw, bd, e)
            lam = np.concatenate([ln[blk], lt[blk]])
            sol = lam.copy()
            _, st = lemke_planar(G_b, xi_b - G_b @ lam, np.full(k, mu), 0, sol,
                                 np.zeros(2 * k), 50 * (2 * k + 10))
            if st == 0:
                for j, c in enumerate(blk):
                    K._apply(c, sol[j] - ln[c], sol[k + j] - lt[c], d["ca"], d["cb"],
                             d["nx"], d["ny"], ux, uy, uw, bd)
                    ln[c], lt[c] = sol[j], sol[k + j]
        if it % 10 == 0 and K.residual(*args, ln, lt, ux, uy, uw, bd, mu, e) <= tol:
            return it, len(blocks)
    return max_sweeps, len(blocks)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("steps", nargs="*", type=Path,
                    default=sorted(FIXTURES.glob("disk_pile_hard_n*.npz")))
    ap.add_argument("--plateau", type=int, default=1000)
    ap.add_argument("--tol", type=float, default=1e-6)
    a = ap.parse_args()
    for path in a.steps:
        d = dict(np.load(path))
        print(f"# {path.name}: {int(d['nc'])} contacts, {d['fx'].shape[0]} disks")
        print("  residual after sweeps: " + ", ".join(f"{k}: {r:.2e}"
                                                      for k, r in residual_history(d, a.tol)))
        its, st, top = plateau_changes(d, a.plateau, a.tol)
        print(f"  largest changes plateau ({a.plateau} sweeps) -> solution "
              f"({'converged' if st == K.CONVERGED else 'NOT converged'} at {its}): "
              + ", ".join(f"({p}, {q}) {c:.1e}" for p, q, c in top))
        sweeps, nblocks = corner_block_sweeps(d, a.tol)
        print(f"  with exact corner-disk blocks ({nblocks}): {sweeps} sweeps")


if __name__ == "__main__":
    main()
