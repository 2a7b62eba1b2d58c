"""Where a fixed-grasp engine step spends its time: the step's parts replayed one by one.

Usage::

    python benchmarks/bench_fixed_grasp_parts.py [--t-final 0.3] [--repeat 3]

A reference run of the default scene (h = 1e-4, compiled cascade law, prox, tol 1e-9) stores
every step's state; the parts of the step (:mod:`nsmb.spatial.step`) are then run again over
these states in compiled loops that stop after part ``p`` (``p = 1 … 10``), and the difference
of consecutive loops is the part's µs/step (best of ``--repeat``). The controller's torques of
the replay are those of the reference run (its law is replayed first, from its initial state),
so the prox solves see the run's problems and warm starts; the solve is timed with prox and
with the direct Cholesky solve of the weld block (``--solver cholesky``). The last lines are the
reference run's own loop (µs/step, both solvers) and the machine's load.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

from contact.kernels import natural_map_residual_spatial, prox_spatial  # noqa: E402
from nsmb import dense  # noqa: E402
from nsmb.control.cascade_law import cascade_law  # noqa: E402
from nsmb.spatial import simulate  # noqa: E402
from nsmb.spatial.kinematics import (  # noqa: E402
    advance,
    chain_dynamics,
    chain_fk,
    frames_at,
    smooth_dynamics,
    weld_rows,
)
from nsmb.spatial.projection import weld_error  # noqa: E402
from nsmb.spatial.step import make_work  # noqa: E402
from nsmb.studies.fixed_grasp.engine_closure import CompiledCascade, spatial_model  # noqa: E402
from nsmb.studies.fixed_grasp.scene import build  # noqa: E402

PARTS = ("q_M = q_A ⊕ (h/2) u_A", "chain FK, frames + Jacobians", "chains M_c, b_c (CRBA, RNEA)",
         "cascade law (compiled, in the loop)", "h, block Cholesky of M, u_free",
         "weld rows W_B, Y = M⁻¹ W_Bᵀ", "G = W_Bᵀ M⁻¹ W_B, c, warm start", "solve",
         "natural-map residual", "u_E, q_E", "closure drift at q_E (FK)")


@njit(cache=True)
def _law_torques(fl, w, Q, U, LB, h, law, TAU):
    """Replay the law along the run from its initial state; ``TAU[k]`` = step ``k``'s torque."""
    for k in range(Q.shape[0] - 1):
        advance(fl, Q[k], U[k], 0.5 * h, w.qM)
        chain_fk(fl, w.qM, w.Tbuf, w.qbuf)
        frames_at(fl, w.qM, w.Tbuf, w.FP, w.FR, w.FJ, np.bool_(True))
        chain_dynamics(fl, w.qM, U[k], w.qbuf, w.ubuf, w.Mbuf, w.bbuf, w.fbuf)
        prev = LB[max(k - 1, 0)]
        cascade_law(k, (k + 0.5) * h, w.qM, U[k], prev, w.FP, w.FR, w.FJ, w.Mbuf, w.bbuf,
                    TAU[k], law)


@njit(cache=True)
def _parts(fl, w, Q, U, LB, TAU, h, beta, tol, upto, direct, law):
    """The step over the run's states, stopping after part ``upto``; returns prox sweeps."""
    half = 0.5 * h
    nu = U.shape[1]
    m = w.gB.shape[0]
    mu = np.zeros(0)
    tau = np.zeros(nu)
    u_E = np.zeros(nu)
    q_E = np.zeros(Q.shape[1])
    sweeps = 0
    G = w.Gbuf[: m * m].reshape(m, m)
    for k in range(Q.shape[0] - 1):
        advance(fl, Q[k], U[k], half, w.qM)
        if upto >= 1:
            chain_fk(fl, w.qM, w.Tbuf, w.qbuf)
            frames_at(fl, w.qM, w.Tbuf, w.FP, w.FR, w.FJ, np.bool_(True))
        if upto >= 2:
            chain_dynamics(fl, w.qM, U[k], w.qbuf, w.ubuf, w.Mbuf, w.bbuf, w.fbuf)
        if upto >= 3:
            cascade_law(k, (k + 0.5) * h, w.qM, U[k], LB[max(k - 1, 0)], w.FP, w.FR, w.FJ,
                        w.Mbuf, w.bbuf, tau, law)
        if upto >= 4:
            smooth_dynamics(fl, U[k], TAU[k], w.FP, w.FJ, w.M, w.hv, w.kv_f, w.Mbuf, w.bbuf,
                            w.fbuf)
            for b in range(w.blk.shape[0]):
                dense.cholesky_range(w.M, w.L, w.blk[b, 0], w.blk[b, 1])
            for j in range(nu):
                w.ufree[j] = h * w.hv[j]
            for b in range(w.blk.shape[0]):
                dense.cholesky_solve_range(w.L, w.ufree, w.blk[b, 0], w.blk[b, 1])
            for j in range(nu):
                w.ufree[j] += U[k, j]
                u_E[j] = w.ufree[j]
        if upto >= 5:
            weld_rows(fl, w.FP, w.FR, w.FJ, w.gB, w.Wa, np.bool_(True))
            dense.solve_rows(w.L, w.Wa, w.Y, m, w.blk, w.mask)
        if upto >= 6:
            G = dense.delassus_blocks(w.Wa, w.Y, w.Gbuf, m, w.blk, w.mask)
            for r in range(m):
                w.c[r] = np.dot(w.Wa[r], w.ufree) + beta * w.gB[r] / half
                w.lam[r] = LB[max(k - 1, 0), r] if k > 0 else 0.0
        if upto >= 7:
            if direct:
                dense.solve_equalities(G, w.c[:m], w.Lbuf, w.lam, m)
            else:
                sweeps += prox_spatial(G, w.c[:m], mu, m, w.lam[:m], w.xi[:m], tol, 10_000)[0]
        if upto >= 8:
            natural_map_residual_spatial(G, w.c[:m], mu, m, w.lam[:m], w.xi[:m])
        if upto >= 9:
            for r in range(m):
                for j in range(nu):
                    u_E[j] += w.lam[r] * w.Y[r, j]
            advance(fl, w.qM, u_E, half, q_E)
        if upto >= 10:
            chain_fk(fl, q_E, w.Tbuf, w.qbuf)
            frames_at(fl, q_E, w.Tbuf, w.FP, w.FR, w.FJ, np.bool_(False))
            weld_rows(fl, w.FP, w.FR, w.FJ, w.gE, w.WB, np.bool_(False))
            weld_error(w.gE, m // 6)
    return sweeps


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-final", type=float, default=0.3)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    h, tol, beta = 1e-4, 1e-9, 0.5
    system, ctrl, task, _ = build()
    model, s0 = spatial_model(system)
    n = int(round(a.t_final / h))

    def law():
        return CompiledCascade(ctrl, system, model, h, 10, task, n)

    runs = {s: simulate(model, s0, h=h, t_final=a.t_final, law=law().law, tol=tol, beta=beta,
                        solver=s) for s in ("prox", "cholesky")}
    r = runs["prox"]
    fl = model.flatten()
    w = make_work(fl)
    TAU = np.zeros((n, model.n_u))
    _law_torques(fl, w, r.q, r.u, r.lambda_b, h, law().data, TAU)
    best: dict[tuple[bool, int], float] = {}
    sweeps = 0
    for _ in range(a.repeat):
        for direct in (False, True):
            for upto in range(len(PARTS)):
                d = law().data
                t0 = time.perf_counter()
                s = _parts(fl, w, r.q, r.u, r.lambda_b, TAU, h, beta, tol, upto, direct, d)
                dt = 1e6 * (time.perf_counter() - t0) / n
                best[direct, upto] = min(best.get((direct, upto), np.inf), dt)
                sweeps = max(sweeps, s)
    print(f"{n} steps; prox sweeps per step: replay {sweeps / n:.1f}, run "
          f"{r.iterations.mean():.1f}")
    print(f"{'part':40s} {'prox':>8s} {'cholesky':>9s}   µs/step")
    prev = {False: 0.0, True: 0.0}
    for upto, name in enumerate(PARTS):
        row = []
        for direct in (False, True):
            row.append(best[direct, upto] - prev[direct])
            prev[direct] = best[direct, upto]
        print(f"{name:40s} {row[0]:8.2f} {row[1]:9.2f}")
    print(f"{'sum of the parts':40s} {prev[False]:8.2f} {prev[True]:9.2f}")
    print(f"{'the run loop (records, checks included)':40s} {runs['prox'].us_per_step:8.2f} "
          f"{runs['cholesky'].us_per_step:9.2f}")
    print("load average", " ".join(f"{x:.2f}" for x in os.getloadavg()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
