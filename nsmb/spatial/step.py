"""The spatial family of the engine: its work arrays, records and step kernels.

The engine's loop (:func:`nsmb.engine.run_steps`) runs this family's midpoint Moreau step,
with the planar family's conventions (:mod:`nsmb.stepping`), for spatial models
(:mod:`nsmb.spatial.model`: DH chains, free bodies with quaternions, welds, point contacts
with a Coulomb cone, two tangent rows per contact).

For a step ``[t_A, t_E]`` of length ``h`` (thesis (3.39)–(3.41)):

1. ``q_M = q_A ⊕ (h/2) u_A`` (joints and positions linearly, quaternions by ``⊗ Exp``);
2. ``M = M(q_M)``, ``h_M = τ − b(q_M, u_A) − τ_f(u_A) + h_body + h_KV(q_M, u_A)`` with the
   controller's ``τ`` evaluated once at ``(t_M, q_M, u_A)`` and held (zero-order hold);
3. rows at ``q_M``: 6 per weld (:func:`nsmb.spatial.kinematics.weld_rows`), for the point
   contacts with ``g_N(q_M) <= gap_tol`` 3 per contact (normal, two tangents), and one row
   ``W_F = e_i`` per chain joint with set-valued Coulomb friction (thesis §2.8,
   :attr:`nsmb.spatial.SpatialModel.joint_coulomb`; ``i`` the joint's velocity column);
4. the per-step problem ``ξ = G Λ + c`` of :mod:`nsmb.engine` (a
   :class:`contact.ContactProblem` with ``dim = 3``, unknowns ``[bilateral (6 per weld),
   normals, (t_1, t_2) per contact, joint friction]``), Newton's law (D.26) and the
   compliant Kelvin–Voigt row (3.119) with ``s = d + h k/2`` as in the planar family; the
   joint friction rows are its box rows, ``-Λ_F ∈ h τ_c Sign(ξ_F)``, ``c_F = u_free,i``;
5. **drift stabilisation on the bilateral rows** (velocity level, the planar family's choice):
   ``c_B = W_Bᵀ u_free + (2β/h) g_B(q_M)``, i.e. ``ξ_B = 0`` sets ``(h/2) W_Bᵀ u_E =
   −β g_B(q_M)``. To first order the weld error then propagates from midpoint to midpoint as
   ``g_B(q_M') = (1 − 2β) g_B(q_M) + (h²/2) κ + h ε`` (``κ`` the rows' curvature term
   ``Ẇ_Bᵀ u``, ``ε`` the solve's residual on the rows) and ``g_B(q_E) = (1 − β) g_B(q_M) +
   (h²/8) κ + (h/2) ε``. β = 1/2 (default) is deadbeat at the midpoints, where the rows and
   the forces are evaluated; β = 1 zeroes the first-order prediction at ``q_E`` but leaves
   ``g_B(q_M)`` an undamped alternating mode (``(1 − 2β) = −1``); β = 0 integrates the error.
   The closure error left at ``q_E`` is ``O(h² |u|²)`` and not accumulated for 0 < β < 1
   (measured every step: ``DRIFT``);
6. solved by :func:`contact.kernels.prox_spatial` (warm-started with the previous step's
   impulses; :func:`contact.kernels.prox_spatial_box` when there are joint friction rows); if
   prox does not converge on a pure-equality problem (welds only) the
   bilateral system ``G Λ = −c`` is solved by Cholesky instead (exact; ``METH = 2``).
   ``solver = "cholesky"`` solves every step by Cholesky first, on its predicted active set
   (welds; active contacts closed and sticking, or frictionless), and keeps that answer when
   it lies in the cones (exact to round-off, no tolerance bias), prox otherwise
   (:func:`direct_solve`; on a step with joint friction rows prox alone: the direct solve's
   predicted active set covers the cones, not the boxes); any other :func:`contact.solve`
   method runs through the Python hook;
7. ``u_E = u_free + M⁻¹ W Λ``, ``q_E = q_M ⊕ (h/2) u_E``;
8. opt-in (``proj``): the position projection of :mod:`nsmb.spatial.projection` moves
   ``q_E`` so that the welds hold at position level and the active rigid contacts have
   ``g_N ≥ 0`` (loaded ones ``= 0``) at the next midpoint; velocities are not touched.

Everything is compiled and allocation-free per step except small scratch arrays inside the
robot kernels. A Python controller / solver is entered through ``numba.objmode`` with scalars
only, as in the planar family.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import njit

from contact.kernels import (
    natural_map_residual_spatial_box,
    prox_spatial_box,
)
from nsmb.control.cascade_law import cascade_law
from nsmb.control.fthic_law import fthic_law
from nsmb.dense import (
    cholesky_range,
    cholesky_solve_range,
    delassus_blocks,
    solve_equalities,
    solve_rows,
)
from nsmb.engine.options import (
    METHOD_DIRECT,
    METHOD_PROX,
    SOLVER_CHOLESKY,
    STATUS_OK,
    STATUS_UNCONVERGED,
)
from nsmb.spatial.kinematics import (
    advance,
    chain_dynamics,
    chain_fk,
    contact_rows,
    frames_at,
    smooth_dynamics,
    weld_rows,
)
from nsmb.spatial.projection import project, weld_error

#: the spatial family's kernels the engine's loop (:mod:`nsmb.engine`) calls, and this
#: module's types
__all__ = [
    "CompiledLaw", "Work", "advance", "cascade_law", "chain_dynamics", "chain_fk",
    "contact_rows", "delassus_blocks", "frames_at", "free_velocity", "fthic_law", "make_work",
    "project",
    "record_tangents", "smooth_dynamics", "solve_problem", "solve_rows", "weld_error",
    "weld_rows",
]


class CompiledLaw(NamedTuple):
    """A compiled control law for :func:`nsmb.engine.run_steps`: its ``kind``
    (:data:`nsmb.engine.LAW_CASCADE`, :data:`nsmb.engine.LAW_FTHIC`) and its ``data`` (the
    law's NamedTuple of arrays; ``data.par[2]`` is its stop threshold and ``data.out[0]``
    the value it last returned)."""

    kind: int
    data: Any


class Work(NamedTuple):
    """Preallocated per-run arrays of the spatial step."""

    #: the family this work belongs to (read by :func:`nsmb.engine.run_steps`)
    SPATIAL = True

    qM: np.ndarray
    qE2: np.ndarray
    Tbuf: np.ndarray
    qbuf: np.ndarray
    ubuf: np.ndarray
    Mbuf: np.ndarray
    bbuf: np.ndarray
    fbuf: np.ndarray
    blk: np.ndarray
    mask: np.ndarray
    FP: np.ndarray
    FR: np.ndarray
    FJ: np.ndarray
    M: np.ndarray
    L: np.ndarray
    hv: np.ndarray
    ufree: np.ndarray
    kv_f: np.ndarray
    gB: np.ndarray
    gE: np.ndarray
    WB: np.ndarray
    gaps: np.ndarray
    WN: np.ndarray
    WT1: np.ndarray
    WT2: np.ndarray
    act: np.ndarray
    Wa: np.ndarray
    Y: np.ndarray
    Gbuf: np.ndarray
    Lbuf: np.ndarray
    c: np.ndarray
    lam: np.ndarray
    xi: np.ndarray
    mu_a: np.ndarray
    warmB: np.ndarray
    warmN: np.ndarray
    warmT: np.ndarray
    #: set-valued joint friction: the box bounds ``h τ_c`` of the step and the impulses
    #: ``Λ_F`` of the last step (the warm start)
    box: np.ndarray
    warmF: np.ndarray


def make_work(fl) -> Work:
    """Allocate the work arrays for flat model ``fl``."""
    nu = int(fl.n_u)
    nq = int(fl.n_q)
    nch = fl.ch_n.shape[0]
    nl = int(fl.ch_n.sum())
    nf = fl.fr_kind.shape[0]
    nb = 6 * fl.wd_a.shape[0]
    nc = fl.ct_fr.shape[0]
    nfr = fl.jf_dof.shape[0]
    m = nb + 3 * nc + nfr
    z = np.zeros
    # M(q) is block diagonal: one block per chain and per free body, in velocity order
    blk = sorted([(int(fl.ch_uo[c]), int(fl.ch_uo[c] + fl.ch_n[c])) for c in range(nch)]
                 + [(int(o), int(o) + 6) for o in fl.bd_uo])
    if len(blk) > 62:  # the row masks are int64 bit sets; one dense block beyond that
        blk = [(0, nu)]
    return Work(
        qM=z(nq), qE2=z(nq), Tbuf=z(16 * (nl + nch)), qbuf=z(max(nl, 1)), ubuf=z(max(nl, 1)),
        Mbuf=z(max(int((fl.ch_n ** 2).sum()), 1)), bbuf=z(max(nl, 1)), fbuf=z(max(nl, 1)),
        blk=np.array(blk, dtype=np.int64).reshape(-1, 2), mask=np.zeros(max(m, 1), dtype=np.int64),
        FP=z((nf, 3)),
        FR=z((nf, 3, 3)), FJ=z((nf, 6, nu)), M=z((nu, nu)), L=z((nu, nu)), hv=z(nu),
        ufree=z(nu), kv_f=z(fl.kv_fr.shape[0]), gB=z(nb), gE=z(nb), WB=z((nb, nu)), gaps=z(nc),
        WN=z((nc, nu)), WT1=z((nc, nu)), WT2=z((nc, nu)), act=np.zeros(nc, dtype=np.int64),
        Wa=z((m, nu)), Y=z((m, nu)), Gbuf=z(m * m), Lbuf=z(m * m + m), c=z(m), lam=z(m), xi=z(m),
        mu_a=z(nc), warmB=z(nb), warmN=z(nc), warmT=z((nc, 2)), box=z(nfr), warmF=z(nfr),
    )


# --------------------------------------------------------------------------- family kernels
@njit(cache=True)
def free_velocity(M, L, hv, u_A, h, blk, ufree):
    """``u_free = u_A + h M⁻¹ h_M``; ``M`` is block diagonal (chains, bodies): factored into
    ``L`` and solved block by block (the bits of the dense factor: the skipped terms are exact
    zeros). False if a block is not positive definite."""
    nblk = blk.shape[0]
    for b in range(nblk):
        if not cholesky_range(M, L, blk[b, 0], blk[b, 1]):
            return False
    for j in range(ufree.shape[0]):
        ufree[j] = h * hv[j]
    for b in range(nblk):
        cholesky_solve_range(L, ufree, blk[b, 0], blk[b, 1])
    for j in range(ufree.shape[0]):
        ufree[j] += u_A[j]
    return True


@njit(cache=True)
def _in_cones(lam, mu, nb, na):
    """True when every active contact's impulse of ``lam`` lies in its Coulomb cone:
    ``Λ_N >= 0`` and ``|Λ_T| <= μ Λ_N`` (D.13)."""
    for a in range(na):
        ln = lam[nb + a]
        t = nb + na + 2 * a
        if not (ln >= 0.0 and np.hypot(lam[t], lam[t + 1]) <= mu[a] * ln):
            return False
    return True


@njit(cache=True)
def direct_solve(G, c, mu, nb, na, lam, Lbuf):
    """The step problem solved directly on its predicted active set; False if the set's
    equality system is not positive definite or its solution leaves a cone.

    The prediction: every active contact stays closed (``ξ_N = 0``) and sticks (``ξ_T = 0``),
    or, when every active contact is frictionless (``μ = 0``), has ``Λ_T = 0``; with the
    welds (``ξ_B = 0``) that is the linear system ``G_S Λ_S = −c_S`` on the rows ``S``, solved
    by Cholesky (the leading block of ``G``: bilateral and normal rows first). It is the
    problem's solution exactly when ``Λ`` lies in every cone (:func:`_in_cones`): the
    equalities then hold on every row and each contact's law is met with ``ξ = 0``.
    """
    m = c.shape[0]
    frictionless = True
    for a in range(na):
        if mu[a] != 0.0:
            frictionless = False
    ms = nb + na if frictionless else m
    if not solve_equalities(G, c, Lbuf, lam, ms):
        return False
    for r in range(ms, m):
        lam[r] = 0.0
    return _in_cones(lam, mu, nb, na)


@njit(cache=True)
def solve_problem(G, c, mu, nb, na, box, lam, xi, solver, tol, max_iter, Lbuf, warmB):
    """The compiled solve of the step problem ``ξ = G Λ + c`` (``dim = 3``), warm-started in
    ``lam``: prox, and the direct solve of ``G Λ = −c`` on pure-equality steps (welds, no
    active contact, ``na == 0``, no joint friction rows) as its fallback.

    With ``SOLVER_CHOLESKY`` the direct solve comes first, on every step without joint
    friction rows: on pure-equality steps the weld system, on steps with active contacts the
    predicted active set of :func:`direct_solve` (every contact closed and sticking); the
    answer is kept when it lies in the cones and its natural-map residual is at most
    ``max(tol, 1e-8)``, otherwise prox runs from the warm start. ``Lbuf`` holds the factor
    (``m × m``) and a copy of the warm start (``m``).

    With joint friction rows (``box``: the bounds ``h τ_c``, the last unknowns) the step is
    solved by :func:`contact.kernels.prox_spatial_box` and its residual is the box-aware
    natural map's (:func:`contact.kernels.natural_map_residual_spatial_box`). Without them
    (``box`` empty) the same two kernels are called with the empty bounds, which is what
    :func:`contact.kernels.prox_spatial` and :func:`contact.kernels.natural_map_residual_spatial`
    compute; those wrappers pass a module-level empty array, which numba types as a read-only
    array, so calling them here would compile the box kernels and their callees a second time
    (7.5 s of a cold fixed-grasp run's compile CPU).

    Returns ``(method, iterations, residual, status)``.
    """
    m = c.shape[0]
    if box.shape[0] > 0:
        it, code = prox_spatial_box(G, c, mu, nb, box, lam, xi, tol, max_iter)
        res = natural_map_residual_spatial_box(G, c, mu, nb, box, lam, xi)
        st = STATUS_OK if code == 0 and res <= tol else STATUS_UNCONVERGED
        return METHOD_PROX, it, res, st
    if solver == SOLVER_CHOLESKY:
        lam0 = Lbuf[m * m: m * m + m]
        for r in range(m):
            lam0[r] = lam[r]
        if direct_solve(G, c, mu, nb, na, lam, Lbuf):
            res = natural_map_residual_spatial_box(G, c, mu, nb, box, lam, xi)
            if res <= max(tol, 1e-8):
                return METHOD_DIRECT, 0, res, STATUS_OK
        for r in range(m):
            lam[r] = lam0[r]
    it, code = prox_spatial_box(G, c, mu, nb, box, lam, xi, tol, max_iter)
    meth = METHOD_PROX
    st = STATUS_OK
    res = natural_map_residual_spatial_box(G, c, mu, nb, box, lam, xi)
    if not (code == 0 and res <= tol):
        st = STATUS_UNCONVERGED
        # pure equality problem: G Λ = −c exactly (G = W M⁻¹ Wᵀ SPD iff the weld rows are
        # independent)
        if na == 0 and solve_equalities(G, c, Lbuf, lam, m):
            res = natural_map_residual_spatial_box(G, c, mu, nb, box, lam, xi)
            meth = METHOD_DIRECT
            if res <= max(tol, 1e-8):
                st = STATUS_OK
    return meth, it, res, st


@njit(cache=True)
def record_tangents(k, warmT, WT1, WT2, u_E, LT, GT):
    """Row ``k`` of the spatial tangent records: ``(Λ_T1, Λ_T2)`` and ``γ_T,E``."""
    for i in range(warmT.shape[0]):
        LT[k, i, 0] = warmT[i, 0]
        LT[k, i, 1] = warmT[i, 1]
        g1 = 0.0
        g2 = 0.0
        for j in range(u_E.shape[0]):
            g1 += WT1[i, j] * u_E[j]
            g2 += WT2[i, j] * u_E[j]
        GT[k, i, 0] = g1
        GT[k, i, 1] = g2
