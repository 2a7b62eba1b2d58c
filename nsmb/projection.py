"""Position projection of active contacts after a Moreau step (opt-in; the thesis
mentions no position correction, so the plain scheme has none).

The midpoint scheme (thesis (3.39)–(3.41), (D.10)–(D.16)) imposes Signorini's condition on
velocity level only, ``0 ≤ Λ_N ⊥ ξ_N = γ_N^E + e γ_N^A ≥ 0`` with ``γ = W_N(q_M)^T u``.
Between two midpoints the gap then changes by second-order terms,
``g(q_M') - g(q_M) = O(h² |u|² κ)`` (curved profiles, rotating normals), which the velocity
law never sees: a persistent contact drifts into penetration or out of the index set (the
sliding fingertip of the non-fixed grasp: +6e-11 m per step at h = 4e-5, then one free step
and an e = 0 impact at −5e-8 m, repeated ∝ 1/h times per second).

The projection here is the position half of Siconos's *combined projection* Moreau–Jean
scheme, written for the midpoint scheme: the velocity step is unchanged (``u_E``, ``Λ`` and
the residual are those of (D.10)–(D.16)); afterwards the positions of the step's active
rigid contacts are moved along ``M^{-1} W_N``,

    q_E ← q_E + M_M^{-1} W_P P,

so that the gaps at the *next* midpoint ``q_M' = q_E + h/2 u_E`` (where the next step tests
activity and evaluates ``W``) satisfy position-level Signorini:

- contacts that carry load in this step (``Λ_N > 0``) and are not a rebounding impact are
  closed, ``g(q_M') = 0`` (equality rows, ``P`` free: position-level complementarity
  ``Λ_N > 0 ⇒ g = 0``); a rebounding impact (``e_N > 0``) is loaded but separates, so it
  only gets the push-out row below (closing it would pull the body back to the surface);
- other active contacts are not allowed to penetrate: ``0 ≤ P ⊥ g(q_M') ≥ 0``;
- bilateral rows (pins, welds) are held to first order, ``W_B^T Δq = 0``: the correction
  moves along the joints instead of opening them; the second-order remainder
  ``O(|Δq|²)`` is closed by their own β-correction in the next steps (closing them at
  ``q_M'`` instead would fight that correction, which targets ``q_E``).

Each Newton iteration linearises the gaps at the current ``q_M'`` (exact kinematics and
``W_N`` there) and solves the small mixed LCP ``w = G_P P + g``, ``G_P = W_P^T M_M^{-1} W_P``
by projected Gauss–Seidel (:func:`mixed_lcp_pgs`); iterations stop when the projection
residual (:func:`projection_residual`) is ``≤ tol``. A contact that carried load stays in
the next step's index set while ``g(q_M') ≤ tol`` (hysteresis by exactly the projection's
tolerance), so the ``±tol`` the projection leaves cannot open it.
 With the projection on, Newton's impact law acts on *resolvable* impacts only: an active contact
approaching faster than the normal velocity one step of free flight adds, ``γ_N^A < -|W_N^T(u_free
- u_A)|``, gets ``ξ_N = γ_N^E + e_N γ_N^A``; slower ones (and separating or resting ones:
restitution only for approaching contacts) get ``e_N = 0``. Without this, a body with ``e_N > 0``
pressed onto a surface never settles once its penetration is removed: the
Zeno tail of ever smaller bounces ends at approach speeds ``≈ a h`` and repeats there for
ever (the plain scheme ends it only through its residual penetration, which keeps the contact
in the index set). The threshold vanishes with ``h``, so the bounce sequence converges.

Consistency: the correction is ``O(h²)`` per step on a persistent contact (the size of the
drift it removes) and ``O(penetration)`` once after an impact, velocities untouched, so the
scheme stays first order and impacts keep the restitution law exactly.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def mixed_lcp_pgs(G, c, n_eq, P, w, tol, max_iter):
    """Projected Gauss–Seidel on ``w = G P + c``: rows ``< n_eq`` are equalities
    (``w_i = 0``, ``P_i`` free), the others ``0 ≤ P_i ⊥ w_i ≥ 0``.

    ``P`` is the start in / solution out, ``w`` is written. Stops when the residual in the
    units of ``c`` (eq rows ``|w_i|``, other rows ``|min(w_i, G_ii P_i)|``) is ``≤ tol``.
    Rows with ``G_ii ≤ 0`` (no force direction) keep ``P_i = 0``.

    Returns
    -------
    (iterations, residual)
    """
    m = c.shape[0]
    res = np.inf
    it = 0
    while it < max_iter:
        it += 1
        for i in range(m):
            d = G[i, i]
            if not d > 0.0:
                P[i] = 0.0
                continue
            v = c[i]
            for j in range(m):
                v += G[i, j] * P[j]
            p = P[i] - v / d
            if i >= n_eq and p < 0.0:
                p = 0.0
            P[i] = p
        res = 0.0
        for i in range(m):
            v = c[i]
            for j in range(m):
                v += G[i, j] * P[j]
            w[i] = v
            if not G[i, i] > 0.0:
                continue
            if i < n_eq:
                r = abs(v)
            else:
                r = abs(min(v, G[i, i] * P[i]))
            if r > res:
                res = r
        if res <= tol:
            break
    return it, res


@njit(cache=True)
def projection_residual(g, n_eq, P_tot):
    """Residual of position-level Signorini on the projection rows (m).

    Rows ``< n_eq`` (loaded contacts): ``|g|``; the others: ``max(0, -g)``, and ``|g|`` if
    the accumulated projection ``P_tot`` of the row is positive (complementarity).
    """
    res = 0.0
    for i in range(g.shape[0]):
        gi = g[i]
        if i < n_eq or P_tot[i] > 0.0:
            r = abs(gi)
        else:
            r = -gi if gi < 0.0 else 0.0
        if r > res:
            res = r
    return res
