"""The planar family of the engine: its work arrays, records and step kernels.

The engine's loop (:func:`nsmb.engine.run_steps`) runs this family's Moreau step (thesis
(3.39)–(3.41), App. D) for planar models (:mod:`nsmb.model`: rigid bodies and planar chains,
one tangent row per contact): the midpoint step of :mod:`nsmb.engine` with
``q_M = q_A + h/2 u_A``, ``h_M = h(q_M, u_A, t_M) + tau``, the active set by gap prediction
``g_N(q_M) <= gap_tol`` (1e-9 m by default [P]: bodies placed exactly in contact, whose gaps
evaluate to ±1e-17, start closed, and the velocity residue of the 1e-9 solver tolerance does
not reopen a resting contact), Newton's impact law (D.26) with the Signorini–Coulomb impulse
law (D.17)–(D.18), solved by :func:`contact.kernels.prox_planar` with
:func:`contact.kernels.lemke_planar` as fallback (:func:`solve_problem`).

θ-method (Moreau–Jean, θ = 1/2 default as in Siconos): same kinematics (``W``, ``M`` and the
active set at ``q_M``, a first-order choice), smooth forces treated by the θ-rule,
``M (u_E - u_A) = h[(1-θ) h_A + θ h_E] + W Lambda`` linearised about ``(q_A, u_A)`` with
``q_E - q_A = h[(1-θ) u_A + θ u_E]``, i.e. the iteration matrix
``M_hat = M - θ h C - θ² h² K`` (``K = dh/dq``, ``C = dh/du`` by central differences) and
``q_E = q_A + h[(1-θ) u_A + θ u_E]``. For state-independent forces (rigid bodies under
gravity) it coincides with the midpoint scheme.

Compliant contacts (:class:`nsmb.model.Contact` with a finite stiffness ``k``, damping
``d``): the Kelvin–Voigt force ``f = max(0, k δ + d δ̇)`` on the penetration ``δ = -g_N`` is
evaluated at the end of the step, ``δ_E ≈ -g_N(q_M) - θ h ξ_N``, so ``Λ_N = h max(0, f_E)``
is the complementarity ``Λ_N ≥ 0 ⊥ ξ_N + Λ_N/(h s) + k g_N(q_M)/s ≥ 0`` with
``s = d + θ h k``: one more diagonal term in ``G`` and a gap term in ``c``. The compliant
contact is then a row of the same step problem, with Coulomb friction ``|Λ_T| ≤ μ Λ_N``
and the same solvers and residual as a rigid one (``k → ∞`` recovers the rigid row plus a
position correction of the penetration).

Bilateral constraints (pins, welds) are imposed on velocity level with a position correction
``xi_B = W_B^T u_E + β g_B(q_E)``-prediction (β = 1 default, [P]: the thesis eliminates
bilateral constraints by coordinates, App. D.3; the correction removes the O(h²) drift).

Set-valued joint friction (thesis §2.8, :attr:`nsmb.model.ChainBody.joint_coulomb`): each
chain joint ``i`` with a Coulomb friction torque bound ``τ_c > 0`` adds a row ``W_F = e_i``
after the contact rows, ``c_F = u_free,i`` and the box bound ``h τ_c`` (``Work.box``), i.e.
``-Λ_F ∈ h τ_c Sign(u_E,i)`` (stick: ``u_E,i = 0``, ``|Λ_F| < h τ_c``; slip: ``Λ_F = ∓h τ_c``);
:func:`solve_problem` solves it with the contact rows (prox projects it on the interval,
Lemke splits it as a box), and its impulses are recorded per step (``Records.LF``).

Everything here is numba-compiled and allocation-free per step; the kernels take explicit
arrays (a non-inlined call that takes the whole flat model as a tuple costs about 1 µs).
``tests/engine/reference_step.py`` is the plain-numpy twin the tests compare against.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from contact.kernels import (
    lemke_planar_box,
    lu_factor,
    lu_solve,
    natural_map_residual_planar_box,
    prox_planar_box,
)
from nsmb.actuation import eval_law
from nsmb.dense import delassus
from nsmb.engine.options import (
    METHOD_LEMKE,
    METHOD_NONE,
    METHOD_PROX,
    SOLVER_PROX,
    STATUS_OK,
    STATUS_UNCONVERGED,
)
from nsmb.forces import (
    chain_forces,
    joint_spring_forces,
    kv_forces,
    mass_factor,
    mass_matrix,
    mass_solve,
    rigid_gravity,
    spring_forces,
)
from nsmb.geometry import all_contacts, bilateral_kinematics, compute_frames
from nsmb.projection import mixed_lcp_pgs, projection_residual

if TYPE_CHECKING:
    from nsmb.model import FlatModel

#: the planar family's kernels the engine's loop (:mod:`nsmb.engine`) calls, and this
#: module's types
__all__ = [
    "Work", "all_contacts", "bilateral_kinematics", "chain_forces", "compute_frames",
    "delassus", "eval_law", "kv_forces", "lu_solve", "make_work", "mass_factor", "mass_matrix",
    "mass_solve", "project", "record_tangents", "rigid_gravity", "solve_problem",
    "joint_spring_forces", "spring_forces", "theta_free_velocity",
]

class Work(NamedTuple):
    """Preallocated per-run work arrays of the planar family (no allocation inside the step).

    ``warmT`` is ``(n_contacts, 1)`` (one tangent row per contact); ``blk``, ``mask`` are the
    one column block of the dense mass matrix and its row mask (every row touches it).
    """

    #: the family this work belongs to (read by :func:`nsmb.engine.run_steps`)
    SPATIAL = False

    pose: np.ndarray
    J: np.ndarray
    M: np.ndarray
    L: np.ndarray
    hv: np.ndarray
    ufree: np.ndarray
    qM: np.ndarray
    gaps: np.ndarray
    WN: np.ndarray
    WT: np.ndarray
    gB: np.ndarray
    WB: np.ndarray
    act: np.ndarray
    Wa: np.ndarray
    Y: np.ndarray
    Gbuf: np.ndarray
    c: np.ndarray
    lam: np.ndarray
    lam2: np.ndarray
    xi: np.ndarray
    mu_a: np.ndarray
    kv_f: np.ndarray
    warmN: np.ndarray
    warmT: np.ndarray
    warmB: np.ndarray
    K: np.ndarray
    C: np.ndarray
    Mhat: np.ndarray
    piv: np.ndarray
    qP: np.ndarray
    uP: np.ndarray
    hP: np.ndarray
    hQ: np.ndarray
    kvP: np.ndarray
    pose2: np.ndarray
    J2: np.ndarray
    wN: np.ndarray
    wT: np.ndarray
    sc: np.ndarray
    cs: np.ndarray
    # position projection (nsmb.projection): kinematics at the next midpoint, rows, MLCP
    qN: np.ndarray
    gN2: np.ndarray
    WN2: np.ndarray
    WT2: np.ndarray
    gB2: np.ndarray
    WB2: np.ndarray
    prow: np.ndarray
    Wp: np.ndarray
    Yp: np.ndarray
    Gp: np.ndarray
    cp: np.ndarray
    Pp: np.ndarray
    wp: np.ndarray
    Pacc: np.ndarray
    gp: np.ndarray
    imp: np.ndarray
    blk: np.ndarray
    mask: np.ndarray
    # set-valued joint friction: the box bounds h τ_c of the step and the impulses
    box: np.ndarray
    warmF: np.ndarray


def make_work(fm: FlatModel) -> Work:
    """Allocate the work arrays for flat model ``fm``."""
    nu = int(fm.n_u)
    nf = fm.fr_kind.shape[0]
    nc = fm.ct_kind.shape[0]
    nb = 2 * fm.pin_a.shape[0] + fm.ang_a.shape[0]
    nkv = fm.kv_kind.shape[0]
    nmax = fm.ch_len.shape[1]
    nfr = fm.jf_dof.shape[0]
    m = nb + 2 * nc + nfr
    # the sparse path (a contact group) has no dense n_u x n_u arrays
    nd = 0 if fm.cg_off.shape[0] else nu
    z = np.zeros
    return Work(
        pose=z((nf, 3)), J=z((nf, 3, nd)), M=z((nd, nd)), L=z((nd, nd)), hv=z(nu),
        ufree=z(nu), qM=z(nu), gaps=z(nc), WN=z((nc, nu)), WT=z((nc, nu)), gB=z(nb),
        WB=z((nb, nu)), act=np.zeros(nc, dtype=np.int64), Wa=z((m, nu)), Y=z((m, nu)),
        Gbuf=z(m * m), c=z(m), lam=z(m), lam2=z(m), xi=z(m), mu_a=z(nc), kv_f=z(nkv),
        warmN=z(nc), warmT=z((nc, 1)), warmB=z(nb), K=z((nd, nd)), C=z((nd, nd)),
        Mhat=z((nd, nd)), piv=np.zeros(nu, dtype=np.int64), qP=z(nu), uP=z(nu), hP=z(nu),
        hQ=z(nu), kvP=z(nkv), pose2=z((nf, 3)), J2=z((nf, 3, nd)), wN=z(nu), wT=z(nu),
        sc=z((8, max(nu, 2))), cs=z((nmax + 1, 8)),
        qN=z(nu), gN2=z(nc), WN2=z((nc, nu)), WT2=z((nc, nu)), gB2=z(nb), WB2=z((nb, nu)),
        prow=np.zeros(nc, dtype=np.int64), Wp=z((nb + nc, nu)), Yp=z((nb + nc, nu)),
        Gp=z((nb + nc) ** 2), cp=z(nb + nc), Pp=z(nb + nc), wp=z(nb + nc), Pacc=z(nb + nc),
        gp=z(nb + nc), imp=np.zeros(nc, dtype=np.int64),
        blk=np.array([[0, nu]], dtype=np.int64), mask=np.ones(max(m, 1), dtype=np.int64),
        box=z(nfr), warmF=z(nfr),
    )


# --------------------------------------------------------------------------- pieces of a step
@njit(cache=True)
def _forces_at(fm, q, u, pose, J, out_h, kv_f, wN, wT, sc, cs):
    """``h(q, u)`` (no actuation); frames at ``q`` must be in ``pose``, ``J``.

    Takes ``fm`` but is only called from the θ-method's finite differences (cold path).
    """
    rigid_gravity(fm.rb_off, fm.rb_mass, fm.gravity, out_h)
    if fm.ch_off.shape[0] > 0:
        chain_forces(fm.ch_off, fm.ch_n, fm.ch_len, fm.ch_com, fm.ch_mass, fm.ch_base,
                     fm.ch_visc, fm.ch_coul, fm.ch_fofs, fm.ch_smooth, fm.ch_rest, fm.gravity,
                     q, u, out_h, cs)
    if fm.kv_kind.shape[0] > 0:
        kv_forces(fm.kv_kind, fm.kv_a, fm.kv_b, fm.kv_pg, fm.kv_k, fm.kv_d, fm.pt_frame,
                  fm.pt_local, fm.pt_radius, fm.hp_point, fm.hp_normal, fm.pg, pose, J, u, out_h,
                  kv_f, wN, wT, sc)
    if fm.sp_a.shape[0] > 0:
        spring_forces(fm.sp_a, fm.sp_b, fm.sp_k, fm.sp_d, fm.sp_l0, fm.pt_frame, fm.pt_local,
                      fm.pt_radius, pose, J, u, out_h, sc)
    if fm.js_dof.shape[0] > 0:
        joint_spring_forces(fm.js_dof, fm.js_k, fm.js_d, fm.js_q0, q, u, out_h)


@njit(cache=True)
def _frames_at(fm, q, pose, J):
    compute_frames(fm.fr_kind, fm.fr_owner, fm.fr_link, fm.rb_off, fm.ch_off, fm.ch_base,
                   fm.ch_len, q, pose, J)


@njit(cache=True)
def theta_free_velocity(fm, w, q_A, u_A, tau, h, theta):
    """θ-method: ``u_free`` with ``M_hat = M - θhC - θ²h²K`` (central differences of h).

    Writes ``w.Mhat`` (LU factors), ``w.ufree`` (without ``u_A``); False if singular.
    """
    nu = q_A.shape[0]
    _frames_at(fm, q_A, w.pose2, w.J2)
    _forces_at(fm, q_A, u_A, w.pose2, w.J2, w.hv, w.kv_f, w.wN, w.wT, w.sc, w.cs)
    for j in range(nu):
        for k in range(nu):
            w.qP[k] = q_A[k]
            w.uP[k] = u_A[k]
        eq = 1e-7 * (1.0 + abs(q_A[j]))
        w.qP[j] = q_A[j] + eq
        _frames_at(fm, w.qP, w.pose2, w.J2)
        _forces_at(fm, w.qP, u_A, w.pose2, w.J2, w.hP, w.kvP, w.wN, w.wT, w.sc, w.cs)
        w.qP[j] = q_A[j] - eq
        _frames_at(fm, w.qP, w.pose2, w.J2)
        _forces_at(fm, w.qP, u_A, w.pose2, w.J2, w.hQ, w.kvP, w.wN, w.wT, w.sc, w.cs)
        for k in range(nu):
            w.K[k, j] = (w.hP[k] - w.hQ[k]) / (2.0 * eq)
        _frames_at(fm, q_A, w.pose2, w.J2)
        eu = 1e-7 * (1.0 + abs(u_A[j]))
        w.uP[j] = u_A[j] + eu
        _forces_at(fm, q_A, w.uP, w.pose2, w.J2, w.hP, w.kvP, w.wN, w.wT, w.sc, w.cs)
        w.uP[j] = u_A[j] - eu
        _forces_at(fm, q_A, w.uP, w.pose2, w.J2, w.hQ, w.kvP, w.wN, w.wT, w.sc, w.cs)
        for k in range(nu):
            w.C[k, j] = (w.hP[k] - w.hQ[k]) / (2.0 * eu)
    th = theta * h
    for i in range(nu):
        v = 0.0
        for j in range(nu):
            w.Mhat[i, j] = w.M[i, j] - th * w.C[i, j] - th * th * w.K[i, j]
            v += w.K[i, j] * u_A[j]
        w.ufree[i] = h * (w.hv[i] + th * v + tau[i])
    if not lu_factor(w.Mhat, w.piv, 0.0):
        return False
    lu_solve(w.Mhat, w.piv, w.ufree)
    return True


@njit(cache=True)
def solve_problem(G, c, mu, nb, box, lam, lam2, xi, solver, tol, max_iter, max_pivots):
    """Primary solver (prox or lemke), the other as fallback, on the problem with box rows
    ``box`` (the joint friction bounds ``h τ_c``, last; empty without joint friction).

    Returns ``(method, iterations, residual, status)``; if neither converges the solution
    with the smaller natural-map residual is kept and ``status = 1``.
    """
    m = G.shape[0]
    best_res = np.inf
    best_it = 0
    best_meth = METHOD_NONE
    res = np.inf
    it = 0
    meth = METHOD_NONE
    for first in range(2):
        use_prox = (solver == SOLVER_PROX) == (first == 0)
        if use_prox:
            if first == 1:
                for r in range(m):
                    lam[r] = 0.0
            it, st = prox_planar_box(G, c, mu, nb, box, lam, xi, tol, max_iter)
            meth = METHOD_PROX
        else:
            it, st = lemke_planar_box(G, c, mu, nb, box, lam, xi, max_pivots)
            meth = METHOD_LEMKE
        res = natural_map_residual_planar_box(G, c, mu, nb, box, lam, xi)
        if st == 0 and res <= max(tol, 1e-8) and np.isfinite(res):
            return meth, it, res, STATUS_OK
        if first == 0:
            if np.isfinite(res):
                best_res = res
            best_it = it
            best_meth = meth
            for r in range(m):
                lam2[r] = lam[r]
    if not (res <= best_res):
        for r in range(m):
            lam[r] = lam2[r]
        return best_meth, best_it, best_res, STATUS_UNCONVERGED
    return meth, it, res, STATUS_UNCONVERGED


@njit(cache=True)
def project(fr_kind, fr_owner, fr_link, rb_off, ch_off, ch_n, ch_base, ch_len, ct_kind, ct_a,
             ct_b, ct_pg, ct_k, pt_frame, pt_local, pt_radius, hp_point, hp_normal, pg, pin_a,
             pin_b,
             ang_a, ang_b, ang_val, M, L, pose2, J2, gN2, WN2, WT2, gB2, WB2, sc, act, prow, Wp,
             Yp, Gp, cp, Pp, wp, Pacc, gp, qN, q_E, u_E, half, na, nb, lam, imp, tol,
             max_newton):
    """Position projection of the step's active rigid contacts (:mod:`nsmb.projection`).

    Moves ``q_E`` along ``M_M^{-1} W_P`` so that at the next midpoint ``q_E + h/2 u_E`` the
    closed contacts (loaded, ``Λ_N > 0``, and not a rebounding impact, ``imp[i] == 0``)
    have ``g = 0`` and the other active ones ``g ≥ 0`` (bilateral rows held to first order,
    ``W_B^T Δq = 0``); ``u_E`` is not changed. ``lam`` holds the step's impulses
    ``[bilateral, normals, tangents]`` of the ``na`` active contacts in ``act``; ``imp``
    flags the contacts whose impact rebounds (restitution applied this step).

    Returns ``(n_p, newton_iterations, residual)``: projected rows, corrections applied and
    the final projection residual (m); ``(0, 0, 0.0)`` when no rigid contact is active.
    """
    nu = q_E.shape[0]
    n_ld = 0
    for a in range(na):
        i = act[a]
        if ct_k[i] == np.inf and lam[nb + a] > 0.0 and imp[i] == 0:
            prow[n_ld] = i
            n_ld += 1
    n_p = n_ld
    for a in range(na):
        i = act[a]
        if ct_k[i] == np.inf and not (lam[nb + a] > 0.0 and imp[i] == 0):
            prow[n_p] = i
            n_p += 1
    if n_p == 0:
        return 0, 0, 0.0
    m = nb + n_p
    n_eq = nb + n_ld
    for r in range(m):
        Pacc[r] = 0.0
    it = 0
    res = 0.0
    for it in range(max_newton + 1):
        for j in range(nu):
            qN[j] = q_E[j] + half * u_E[j]
        compute_frames(fr_kind, fr_owner, fr_link, rb_off, ch_off, ch_base, ch_len, qN,
                       pose2, J2)
        all_contacts(ct_kind, ct_a, ct_b, ct_pg, pt_frame, pt_local, pt_radius, hp_point,
                     hp_normal, pg, pose2, J2, gN2, WN2, WT2, sc)
        for a in range(n_p):
            gp[a] = gN2[prow[a]]
        res = projection_residual(gp[:n_p], n_ld, Pacc[nb:m])
        if res <= tol or it == max_newton:
            break
        if nb > 0:
            bilateral_kinematics(pt_frame, pt_local, pt_radius, pin_a, pin_b, ang_a, ang_b,
                                 ang_val, pose2, J2, gB2, WB2, sc)
        for r in range(m):
            for j in range(nu):
                Wp[r, j] = WB2[r, j] if r < nb else WN2[prow[r - nb], j]
                Yp[r, j] = Wp[r, j]
            mass_solve(rb_off, ch_off, ch_n, M, L, Yp[r])
            cp[r] = 0.0 if r < nb else gp[r - nb]
            Pp[r] = 0.0
        G = delassus(Wp, Yp, Gp, m, nu, True)
        mixed_lcp_pgs(G, cp[:m], n_eq, Pp[:m], wp[:m], 0.01 * tol, 1000)
        for r in range(m):
            pr = Pp[r]
            Pacc[r] += pr
            if pr != 0.0:
                for j in range(nu):
                    q_E[j] += pr * Yp[r, j]
    return n_p, it, res


@njit(cache=True)
def record_tangents(k, warmT, WT, WN, u_A, u_E, LT, GT, GNPRE):
    """Row ``k`` of the planar tangent records: ``Λ_T``, ``γ_T,E = W_T^T u_E`` and the
    pre-step normal velocity ``γ_N,A = W_N^T u_A`` of Newton's law (D.26)."""
    for i in range(warmT.shape[0]):
        LT[k, i] = warmT[i, 0]
        gt = 0.0
        gp = 0.0
        for j in range(u_E.shape[0]):
            gt += WT[i, j] * u_E[j]
            gp += WN[i, j] * u_A[j]
        GT[k, i] = gt
        GNPRE[k, i] = gp
