"""Position projection of welds and active rigid contacts after a spatial Moreau step (opt-in).

The spatial counterpart of :mod:`nsmb.projection` (the planar engine's). The midpoint
step (:mod:`nsmb.spatial.step`) imposes the welds and Signorini's condition on velocity level
only; between two midpoints a closed contact's gap changes by second-order terms
``O(h² |u|² |r|)`` that the velocity law does not see (a point contact on a rotating body: the
centripetal term of ``R Exp(h Ω) r``), and an impact leaves the penetration of its detection
step (up to ``h/2 |γ_N|``) for ever when ``e_N = 0``. The welds' β-term removes their drift
at the next step only up to the prediction's own ``O(h² |u|²)`` remainder.

After the unchanged velocity step (``u_E``, ``Λ`` and the residual are the step's) the
positions are moved along ``M_M⁻¹ Wᵀ`` (``M_M``: the step's mass matrix),

    q_E ← q_E ⊕ M_M⁻¹ W_Pᵀ P        (quaternions by ``⊗ Exp`` of the body-axis part),

a Newton iteration on position-level constraints with exact kinematics on each pass:

- **welds** are closed at ``q_E`` (``welds = "close"``, default): ``g_B(q_E) = 0`` (all 6
  rows: ``o_b − o_a`` and ``½ Σ c_a × c_b``, whose derivative is ``W_B u`` at coincidence),
  rows ``W_B(q_E)``; ``q_E`` is where the step's β-term aims (closing them at ``q_M'`` instead
  was measured worse: 9.6e-7 m left at ``q_E`` on the pendulum below and more dissipation).
  ``welds = "hold"`` keeps them to first order only, ``W_B(q_E) Δ = 0`` (the planar engine's
  choice), and projects the contacts;
- rigid point contacts that are **loaded** in this step (``Λ_N > 0``) and are not a
  rebounding impact are closed at the **next midpoint** ``q_M' = q_E ⊕ (h/2) u_E`` (where the
  next step tests activity and builds ``W``): ``g_N(q_M') = 0``, rows ``W_N(q_M')``;
- the step's other active rigid contacts get push-out only, ``0 ≤ P ⊥ g_N(q_M') ≥ 0``;
- compliant rows (finite ``k``) and Kelvin–Voigt forces are not projected (their
  penetration is the model).

Each pass solves ``w = G_P P + g``, ``G_P = W_P M_M⁻¹ W_Pᵀ``, equality rows exactly
(Cholesky of their block, the inequality rows on the Schur complement by projected
Gauss–Seidel, :func:`nsmb.projection.mixed_lcp_pgs`). Passes stop when the projection residual
is ``≤ tol``: for the contacts :func:`nsmb.projection.projection_residual` (m), for the welds
the largest ``|o_b − o_a|`` (m) and ``|½ Σ c_a × c_b|`` (rad) — the ``drift`` record.
The welds' contact-row coupling is only through ``G_P``; the contact rows' Jacobian is taken at
``q_M'`` while the increment is applied at ``q_E`` (for a spinning body the two differ by
``Ad(Exp(h/2 Ω))``), so the iteration contracts at a rate ``O(h |Ω|)``, not quadratically.

With the projection on, the step (:func:`nsmb.engine.run_steps`) also keeps a contact
loaded in the previous step active while ``g_N(q_M) ≤ tol`` (hysteresis by the projection's
tolerance) and applies Newton's restitution to *resolvable* impacts only,
``γ_N^A < −|W_N(u_free − u_A)|`` (the planar rule and its reason: the ``e_N > 0`` Zeno tail).

**What it costs** (measured, docs/fixed-grasp.md "Position projection"): positions move,
velocities do not, so the next step's velocity law removes the normal velocity that the
moved configuration leaves, an ``O(h)`` dissipation (the planar note's caveat, for welds as
well as for contacts): a freely swinging welded pendulum's period error becomes first order
(−1.3e-4 at h = 1e-3, plain β = 1: −3e-7). With the welds closed the step's β-term is set to 0
by default (:func:`nsmb.spatial.simulate`): β = 1 propagates the midpoint error as
``g(q_M') = −g(q_M)``, an undamped mode that a rigid contact rectifies (a welded pendulum on a
rigid floor never comes to rest, with or without the projection); the plain step's default
β = 1/2 (deadbeat at the midpoints) rests there without the projection, inside
the floor by the impact's penetration. The projection is worth it where the plain scheme
really drifts: rigid contacts on rotating bodies (open/close cycles ∝ 1/h), penetration left
by impacts, β = 0.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from nsmb.dense import cholesky, cholesky_solve, delassus
from nsmb.projection import mixed_lcp_pgs, projection_residual
from nsmb.spatial.kinematics import advance, chain_fk, contact_rows, frames_at, weld_rows

#: ``welds`` of :func:`project`: close the welds at ``q_E`` / hold them to first order
WELDS_CLOSE = 0
WELDS_HOLD = 1


class ProjWork(NamedTuple):
    """Preallocated arrays of the projection (no allocation per step)."""

    qN: np.ndarray
    gB2: np.ndarray
    WB2: np.ndarray
    gN2: np.ndarray
    WN2: np.ndarray
    WT1b: np.ndarray
    WT2b: np.ndarray
    prow: np.ndarray
    imp: np.ndarray
    Wp: np.ndarray
    Yp: np.ndarray
    Gp: np.ndarray
    Lp: np.ndarray
    Sp: np.ndarray
    Zp: np.ndarray
    cp: np.ndarray
    cs: np.ndarray
    Pp: np.ndarray
    wp: np.ndarray
    Pacc: np.ndarray
    gp: np.ndarray
    dq: np.ndarray


def make_proj_work(fl, on: bool) -> ProjWork:
    """Projection work arrays for flat model ``fl`` (length-1 placeholders when ``on`` is
    False: the step never reads them then)."""
    nu = int(fl.n_u) if on else 1
    nq = int(fl.n_q) if on else 1
    nb = 6 * fl.wd_a.shape[0] if on else 1
    nc = fl.ct_fr.shape[0] if on else 1
    m = max(nb + nc, 1)
    z = np.zeros
    return ProjWork(
        qN=z(nq), gB2=z(nb), WB2=z((nb, nu)), gN2=z(nc), WN2=z((nc, nu)), WT1b=z((nc, nu)),
        WT2b=z((nc, nu)), prow=np.zeros(nc, dtype=np.int64), imp=np.zeros(nc, dtype=np.int64),
        Wp=z((m, nu)), Yp=z((m, nu)), Gp=z(m * m), Lp=z((m, m)), Sp=z((m, m)), Zp=z((m, m)),
        cp=z(m), cs=z(m), Pp=z(m), wp=z(m), Pacc=z(m), gp=z(m), dq=z(nu),
    )


@njit(cache=True)
def mixed_lcp_schur(G, c, n_eq, m, P, w, L, S, Z, cs, tol, max_iter):
    """Solve ``w = G P + c`` with rows ``< n_eq`` equalities (``w = 0``) and the others
    ``0 ≤ P ⊥ w ≥ 0``: the equality block by Cholesky, the inequality rows by projected
    Gauss–Seidel on its Schur complement ``S = G_II − G_IE G_EE⁻¹ G_EI`` (exact for the
    equalities however ill-conditioned the welds' block is).

    Falls back to :func:`nsmb.projection.mixed_lcp_pgs` on the whole system if ``G_EE`` is not
    positive definite (dependent equality rows). Returns the inequality rows' residual.
    """
    ni = m - n_eq
    for r in range(m):
        P[r] = 0.0
    if n_eq > 0 and not cholesky(G, L, n_eq):
        _, res = mixed_lcp_pgs(G[:m, :m], c[:m], n_eq, P[:m], w[:m], tol, max_iter)
        return res
    # Z[:, j] = G_EE⁻¹ G_E,(n_eq + j); cs_E = G_EE⁻¹ c_E
    for j in range(ni):
        for r in range(n_eq):
            cs[r] = G[r, n_eq + j]
        cholesky_solve(L, cs, n_eq)
        for r in range(n_eq):
            Z[r, j] = cs[r]
    for r in range(n_eq):
        cs[r] = c[r]
    cholesky_solve(L, cs, n_eq)
    res = 0.0
    if ni > 0:
        for a in range(ni):
            ia = n_eq + a
            v = c[ia]
            for r in range(n_eq):
                v -= G[ia, r] * cs[r]
            w[a] = v  # reduced c
            for b in range(ni):
                ib = n_eq + b
                s = G[ia, ib]
                for r in range(n_eq):
                    s -= G[ia, r] * Z[r, b]
                S[a, b] = s
        for a in range(ni):
            cs[n_eq + a] = w[a]
        _, res = mixed_lcp_pgs(S[:ni, :ni], cs[n_eq:m], 0, P[n_eq:m], w[:ni], tol, max_iter)
    # P_E = −G_EE⁻¹ (c_E + G_EI P_I) = −cs_E − Z P_I
    for r in range(n_eq):
        v = -cs[r]
        for b in range(ni):
            v -= Z[r, b] * P[n_eq + b]
        P[r] = v
    return res


@njit(cache=True)
def weld_error(gB, nw):
    """Largest weld position error ``|o_b − o_a|`` (m) and rotation error (rad) over welds."""
    dp = 0.0
    dr = 0.0
    for ww in range(nw):
        a2 = 0.0
        b2 = 0.0
        for r in range(3):
            a2 += gB[6 * ww + r] ** 2
            b2 += gB[6 * ww + 3 + r] ** 2
        dp = max(dp, np.sqrt(a2))
        dr = max(dr, np.sqrt(b2))
    return dp, dr


@njit(cache=True)
def project(fl, w, pw, q_E, u_E, half, na, nb, lam, tol, max_newton, welds):
    """Position projection of the welds and the step's active rigid contacts (module doc).

    ``w`` is the step's :class:`nsmb.spatial.step.Work` (its Cholesky factor ``L`` of
    ``M(q_M)``, the active set ``act`` of ``na`` contacts; its ``Tbuf``/``FP``/``FR``/``FJ`` are
    overwritten), ``pw`` the :class:`ProjWork` (``pw.imp`` flags the contacts whose impact
    rebounds this step), ``lam`` the step's impulses ``[bilateral, normals, tangents]``.
    ``q_E`` is moved in place; ``u_E`` is not changed. ``welds``: :data:`WELDS_CLOSE` closes
    the welds at ``q_E`` (their errors count in the residual), :data:`WELDS_HOLD` keeps them
    to first order (``W_B Δ = 0``, the planar engine's choice) and projects contacts only.

    Returns
    -------
    (n_rows, newton_iterations, residual)
        Projected rows (welds + contacts), corrections applied and the final residual;
        ``(0, 0, 0.0)`` when there is no weld and no active rigid contact.
    """
    act = w.act
    nu = u_E.shape[0]
    nw = nb // 6
    n_ld = 0
    for a in range(na):
        i = act[a]
        if fl.ct_k[i] == np.inf and lam[nb + a] > 0.0 and pw.imp[i] == 0:
            pw.prow[n_ld] = i
            n_ld += 1
    n_p = n_ld
    for a in range(na):
        i = act[a]
        if fl.ct_k[i] == np.inf and not (lam[nb + a] > 0.0 and pw.imp[i] == 0):
            pw.prow[n_p] = i
            n_p += 1
    m = nb + n_p
    if n_p == 0 and (nb == 0 or welds == WELDS_HOLD):
        return 0, 0, 0.0
    n_eq = nb + n_ld
    Pacc, gp, Wp, Yp, cp, Pp = pw.Pacc, pw.gp, pw.Wp, pw.Yp, pw.cp, pw.Pp
    for r in range(m):
        Pacc[r] = 0.0
    it = 0
    res = 0.0
    for it in range(max_newton + 1):
        res = 0.0
        if n_p > 0:  # contacts at the next midpoint
            advance(fl, q_E, u_E, half, pw.qN)
            chain_fk(fl, pw.qN, w.Tbuf, w.qbuf)
            frames_at(fl, pw.qN, w.Tbuf, w.FP, w.FR, w.FJ, np.bool_(True))
            contact_rows(fl, w.FP, w.FR, w.FJ, pw.gN2, pw.WN2, pw.WT1b, pw.WT2b)
            for a in range(n_p):
                gp[a] = pw.gN2[pw.prow[a]]
            res = projection_residual(gp[:n_p], n_ld, Pacc[nb:m])
        if nb > 0 and welds == WELDS_CLOSE:  # welds at q_E
            chain_fk(fl, q_E, w.Tbuf, w.qbuf)
            frames_at(fl, q_E, w.Tbuf, w.FP, w.FR, w.FJ, np.bool_(True))
            weld_rows(fl, w.FP, w.FR, w.FJ, pw.gB2, pw.WB2, np.bool_(True))
            dp, dr = weld_error(pw.gB2, nw)
            res = max(res, dp, dr)
        if res <= tol or it == max_newton:
            break
        if nb > 0 and welds == WELDS_HOLD:  # rows at q_E, error not corrected
            chain_fk(fl, q_E, w.Tbuf, w.qbuf)
            frames_at(fl, q_E, w.Tbuf, w.FP, w.FR, w.FJ, np.bool_(True))
            weld_rows(fl, w.FP, w.FR, w.FJ, pw.gB2, pw.WB2, np.bool_(True))
        for r in range(m):
            for j in range(nu):
                Wp[r, j] = pw.WB2[r, j] if r < nb else pw.WN2[pw.prow[r - nb], j]
                Yp[r, j] = Wp[r, j]
            cholesky_solve(w.L, Yp[r], nu)
            if r < nb:
                cp[r] = pw.gB2[r] if welds == WELDS_CLOSE else 0.0
            else:
                cp[r] = gp[r - nb]
        G = delassus(Wp, Yp, pw.Gp, m, nu, True)
        mixed_lcp_schur(G, cp, n_eq, m, Pp, pw.wp, pw.Lp, pw.Sp, pw.Zp, pw.cs, 0.01 * tol, 1000)
        for j in range(nu):
            pw.dq[j] = 0.0
        for r in range(m):
            pr = Pp[r]
            Pacc[r] += pr
            if pr != 0.0:
                for j in range(nu):
                    pw.dq[j] += pr * Yp[r, j]
        advance(fl, q_E, pw.dq, 1.0, q_E)
    return m, it, res
