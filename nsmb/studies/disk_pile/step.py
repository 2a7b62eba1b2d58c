"""The compiled time-stepping loop of ``disk-pile`` (Moreau midpoint, thesis (D.10)-(D.14)).

Detection (:func:`~nsmb.studies.disk_pile.kernels.detect`), warm start by pair persistence,
the step's contact problem solved by plain NSGS or Anderson-accelerated NSGS
(:mod:`nsmb.studies.disk_pile.aa`), the dense Lemke fallback for small
unconverged steps, the position update. No allocation except on the Lemke fallback.
"""

from __future__ import annotations

from numba import njit

from nsmb.studies.disk_pile.aa import nsgs_aa
from nsmb.studies.disk_pile.kernels import (
    MAX_ITER,
    NONFINITE,
    OVERFLOW,
    _rel_vel,
    _store,
    _warm,
    detect,
    lemke_fallback,
    pgs,
)


@njit(cache=True)
def run_steps(q, u, n_steps, h, m, inertia, r, mu, e, g, half_w, tol, max_iter, omega,
              lemke_max, k0, aa_x, aa_g, aa_f, aa_dg, aa_df, aa_h, aa_l, aa_b, aa_gam, grid,
              cell_of, cell_start, cursor, order, xm, ym, ux, uy, uw, fx, fy, fw,
              ca, cb, nx, ny, gap, gpre, ln, lt, slot_b, slot_n, slot_t, slot_c,
              out_res, out_its, out_status, out_nc, out_pen, out_lemke):
    """Advance ``(q, u)`` in place by ``n_steps`` Moreau midpoint steps (thesis (D.10)–(D.14)).

    Per step ``k`` writes ``out_res[k]`` (natural-map residual), ``out_its[k]`` (sweeps),
    ``out_status[k]`` (0 converged, 1 max sweeps, 2 non-finite, 5 contact overflow),
    ``out_nc[k]`` (contacts in the index set) and ``out_pen[k]`` (largest penetration
    ``max(0, -g_N(q_M))``, m); ``out_lemke[k] = 1`` where the sweeps did not converge and
    the step was handed to the dense Lemke fallback (only for ``nc <= lemke_max``). The
    solver is :func:`~nsmb.studies.disk_pile.aa.nsgs_aa` (``k0`` plain sweeps, then Anderson
    acceleration with memory ``aa_dg.shape[0]``), or plain NSGS
    (:func:`~nsmb.studies.disk_pile.kernels.pgs`) when that memory is 0. Stops early on a
    non-finite state; returns the steps done.
    """
    n = xm.shape[0]
    ncx = grid[0]
    ncy = grid[1]
    cap = ca.shape[0]
    for k in range(n_steps):
        for i in range(n):
            xm[i] = q[3 * i] + 0.5 * h * u[3 * i]
            ym[i] = q[3 * i + 1] + 0.5 * h * u[3 * i + 1]
            fx[i] = u[3 * i]
            fy[i] = u[3 * i + 1] - h * g
            fw[i] = u[3 * i + 2]
        found = detect(xm, ym, n, r, half_w, ncx, ncy, cell_of, cell_start, cursor, order,
                       ca, cb, nx, ny, gap)
        nc = found if found < cap else cap
        pen = 0.0
        for c in range(nc):
            if -gap[c] > pen:
                pen = -gap[c]
        # pre-impact normal velocities gamma_N^A = W_N^T u_A
        for i in range(n):
            ux[i] = u[3 * i]
            uy[i] = u[3 * i + 1]
            uw[i] = u[3 * i + 2]
        for c in range(nc):
            gn, _ = _rel_vel(c, ca, cb, nx, ny, ux, uy, uw, r)
            gpre[c] = gn
        _warm(nc, ca, cb, ln, lt, slot_b, slot_n, slot_t, slot_c)
        if aa_dg.shape[0] == 0:
            its, st, res = pgs(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, m,
                               inertia, r, mu, e, tol, max_iter, omega)
        else:
            its, st, res = nsgs_aa(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, m,
                                   inertia, r, mu, e, tol, max_iter, omega, k0, aa_x, aa_g,
                                   aa_f, aa_dg, aa_df, aa_h, aa_l, aa_b, aa_gam)
        if st == MAX_ITER and nc <= lemke_max:
            st, res = lemke_fallback(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw,
                                     m, inertia, r, mu, e, tol)
            out_lemke[k] = 1
        if found > cap:
            st = OVERFLOW
        _store(nc, ca, cb, ln, lt, slot_b, slot_n, slot_t, slot_c)
        for i in range(n):
            u[3 * i] = ux[i]
            u[3 * i + 1] = uy[i]
            u[3 * i + 2] = uw[i]
            q[3 * i] = xm[i] + 0.5 * h * ux[i]
            q[3 * i + 1] = ym[i] + 0.5 * h * uy[i]
            q[3 * i + 2] += 0.5 * h * (fw[i] + uw[i])
        out_res[k] = res
        out_its[k] = its
        out_status[k] = st
        out_nc[k] = nc
        out_pen[k] = pen
        if st == NONFINITE:
            return k + 1
    return n_steps
