"""One spatial Moreau step — midpoint scheme, the same conventions as :mod:`nsmb.stepping`.

For a step ``[t_A, t_E]`` of length ``h`` (thesis (3.39)–(3.41)):

1. ``q_M = q_A ⊕ (h/2) u_A`` (joints and positions linearly, quaternions by ``⊗ Exp``);
2. ``M = M(q_M)``, ``h_M = τ − b(q_M, u_A) − τ_f(u_A) + h_body + h_KV(q_M, u_A)`` with the
   controller's ``τ`` evaluated once at ``(t_M, q_M, u_A)`` and held (zero-order hold);
3. rows at ``q_M``: 6 per weld (:func:`nsmb.spatial.kinematics.weld_rows`) and, for the point
   contacts with ``g_N(q_M) <= gap_tol``, 3 per contact (normal, two tangents);
4. ``M (u_E − u_A) − h h_M = W Λ`` and, with ``u_free = u_A + h M⁻¹ h_M``, **one**
   per-step problem ``ξ = G Λ + c`` (a :class:`contact.ContactProblem` with ``dim = 3``,
   unknowns ``[bilateral (6 per weld), normals, (t_1, t_2) per contact]``),
   ``G = Wᵀ M⁻¹ W``; ``c_N = W_Nᵀ u_free + e_N W_Nᵀ u_A`` (Newton, (D.26)), tangents likewise;
   a **compliant** point contact (finite ``k``, Kelvin–Voigt (3.119) evaluated at the step's
   end) has ``c_N = W_Nᵀ u_free + k g_N(q_M)/s`` and ``G_NN += 1/(h s)``, ``s = d + h k/2``,
   i.e. ``Λ_N ≥ 0 ⊥ ξ_N + Λ_N/(h s) + k g_N(q_M)/s ≥ 0`` — the planar engine's row
   (:mod:`nsmb.stepping`, midpoint θ = 1/2); its tangents, the solvers and the residual are
   those of a rigid contact;
5. **drift stabilisation on the bilateral rows** (velocity level, the planar engine's choice):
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
   impulses); if prox does not converge on a pure-equality problem (welds only) the
   bilateral system ``G Λ = −c`` is solved by Cholesky instead (exact; ``METH = 2``).
   ``solver = "cholesky"`` solves pure-equality steps by Cholesky first (exact to round-off,
   no tolerance bias; prox on steps with active unilateral rows); any other
   :func:`contact.solve` method runs through the Python hook;
7. ``u_E = u_free + M⁻¹ W Λ``, ``q_E = q_M ⊕ (h/2) u_E``;
8. opt-in (``proj``): the position projection of :mod:`nsmb.spatial.projection` moves
   ``q_E`` so that the welds hold at position level and the active rigid contacts have
   ``g_N ≥ 0`` (loaded ones ``= 0``) at the next midpoint; velocities are not touched.

Everything is compiled and allocation-free per step except small scratch arrays inside the
robot kernels. (numba's ``cache=True`` does not track callees in other files: an edit of
:mod:`nsmb.spatial.kinematics` must come with an edit of this file, or stale machine code of
:func:`run_steps` is reused.) A Python controller / solver is entered through
``numba.objmode`` with scalars only, like the planar engine.
"""

from __future__ import annotations

from typing import Any, NamedTuple, get_type_hints

import numpy as np
from numba import njit

from contact.kernels import natural_map_residual_spatial, prox_spatial
from nsmb.control.cascade_law import cascade_law
from nsmb.dense import (
    cholesky_range,
    cholesky_solve_range,
    delassus_blocks,
    solve_equalities,
    solve_rows,
)
from nsmb.hooks import call_controller, call_solver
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

SOLVER_PROX = 0
SOLVER_CHOLESKY = 1
SOLVER_EXTERNAL = 2
METHOD_NONE = 0
METHOD_PROX = 1
METHOD_DIRECT = 2
METHOD_EXTERNAL = 3
STATUS_OK = 0
STATUS_UNCONVERGED = 1
STATUS_NONFINITE = 2
STATUS_NOT_SPD = 3
#: the step was solved but the position projection (``projection=True``) missed its tolerance
#: within its Newton passes (flagged, the run goes on; the planar engine's code)
STATUS_PROJECTION = 4
#: the controller stopped the run before this step (internal: the step is not in the result)
STATUS_STOPPED = 5
#: compiled control laws the loop can evaluate in place of a Python controller (``law``)
LAW_NONE = 0
#: :func:`nsmb.control.cascade_law.cascade_law` (data: its ``CascadeLaw``)
LAW_CASCADE = 1


class CompiledLaw(NamedTuple):
    """A compiled control law for :func:`run_steps`: its ``kind`` (:data:`LAW_CASCADE`) and its
    ``data`` (the law's NamedTuple of arrays; ``data.par[2]`` is its stop threshold and
    ``data.out[0]`` the value it last returned)."""

    kind: int
    data: Any


class StepOptions(NamedTuple):
    """The scalar settings of a run's steps (one value per run, read by every step).

    The planar engine's :class:`nsmb.stepping.StepOptions` for the spatial step. Each field
    has one Python type: :func:`run_steps` converts the values to it, so one specialisation of
    the loop has one numba signature.
    """

    #: step length ``h = t_E - t_A`` (s)
    h: float
    #: ``SOLVER_PROX`` (0: compiled prox, Cholesky fallback on pure-equality problems),
    #: ``SOLVER_CHOLESKY`` (1: Cholesky first on pure-equality steps, prox when unilateral rows
    #: are active or ``G`` is singular) or ``SOLVER_EXTERNAL`` (2: the Python solver in
    #: ``nsmb.hooks.SOLVER_SLOT``)
    solver: int
    #: solver tolerance on the natural-map residual of the per-step problem (m/s)
    tol: float
    #: prox iterations at most
    max_iter: int
    #: drift stabilisation β of the weld rows, ``c_B = W_B^T u_free + (2β/h) g_B(q_M)``
    #: (dimensionless)
    beta: float
    #: gap below which a contact is active at ``q_M`` (m)
    gap_tol: float
    #: position projection of the welds and the active rigid contacts after each step
    #: (:func:`nsmb.spatial.projection.project`)
    proj: bool
    #: projection tolerance (m); with ``proj`` a contact loaded in the previous step also
    #: stays active while ``g_N(q_M) <= proj_tol``
    proj_tol: float
    #: Newton passes of the projection at most
    proj_iter: int
    #: welds in the projection: closed (0) or held to first order (1)
    proj_welds: int


class StepControl(NamedTuple):
    """The actuation ``tau`` of the steps and where it comes from (zero-order hold)."""

    #: a Python controller is installed in ``nsmb.hooks.CONTROLLER_SLOT``: it is called as
    #: ``(k, t_M)`` after ``w.qM`` holds ``q_M``, reads ``U[k]`` and writes ``tau``; if it
    #: sets ``stop[0] = 1`` the run ends before step ``k`` (``STAT[k] = STATUS_STOPPED``)
    has_ctrl: bool
    #: generalised actuation forces added to ``h_M`` (N, N m; n_u), held over each step
    tau: np.ndarray
    #: the Python controller's stop flag (int64, length 1)
    stop: np.ndarray
    #: the compiled law evaluated in the loop: :data:`LAW_NONE` or :data:`LAW_CASCADE`
    law_kind: int
    #: the compiled law's data (its NamedTuple of arrays, e.g. a
    #: :class:`nsmb.control.cascade_law.CascadeLaw`; any array with :data:`LAW_NONE`)
    law: Any


class Records(NamedTuple):
    """The arrays :func:`run_steps` writes: the states and one row per step.

    ``Q[k], U[k]`` is the state at ``t0 + k h``; row ``k`` of the per-step arrays describes
    the step ``k -> k + 1``. Per-contact columns follow the model's point contacts; impulses
    are those of the step, ``Λ = ∫ dΛ`` over ``[t_A, t_E]`` (N s, or N m s for a moment).
    ``PRES``, ``PITS`` may have length 1 when ``StepOptions.proj`` is False (not written).
    """

    #: generalised positions ``q`` (joints, positions, unit quaternions; steps + 1, n_q)
    Q: np.ndarray
    #: generalised velocities ``u`` (joint rates, body twists; steps + 1, n_u)
    U: np.ndarray
    #: weld impulses ``Λ_B``, 6 per weld (steps, n_bilateral)
    LB: np.ndarray
    #: normal impulses ``Λ_N`` (0 on inactive contacts; steps, n_contacts)
    LN: np.ndarray
    #: tangential impulses ``(Λ_T1, Λ_T2)`` (steps, n_contacts, 2)
    LT: np.ndarray
    #: gaps ``g_N(q_M)`` at the step's midpoint (m; steps, n_contacts)
    GAP: np.ndarray
    #: normal relative velocities after the step ``γ_N,E = W_N(q_M)^T u_E`` (m/s)
    GN: np.ndarray
    #: tangential relative velocities after the step (m/s; steps, n_contacts, 2)
    GT: np.ndarray
    #: Kelvin–Voigt element forces at ``(q_M, u_A)`` (N; steps, n_kelvin_voigt)
    KV: np.ndarray
    #: closure error at ``q_E``: max over the welds of ``|o_b − o_a|`` (m) and of the rotation
    #: error (rad) (steps, 2)
    DRIFT: np.ndarray
    #: natural-map residual of the per-step problem (m/s; steps)
    RES: np.ndarray
    #: prox iterations (steps)
    ITS: np.ndarray
    #: method that gave the kept solution, ``METHOD_*`` (steps)
    METH: np.ndarray
    #: step status, ``STATUS_*`` (steps)
    STAT: np.ndarray
    #: active contacts (steps)
    NACT: np.ndarray
    #: position projection residual (m; steps, or 1)
    PRES: np.ndarray
    #: Newton passes the projection applied (steps, or 1)
    PITS: np.ndarray


class Work(NamedTuple):
    """Preallocated per-run arrays of the spatial step."""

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


def make_work(fl) -> Work:
    """Allocate the work arrays for flat model ``fl``."""
    nu = int(fl.n_u)
    nq = int(fl.n_q)
    nch = fl.ch_n.shape[0]
    nl = int(fl.ch_n.sum())
    nf = fl.fr_kind.shape[0]
    nb = 6 * fl.wd_a.shape[0]
    nc = fl.ct_fr.shape[0]
    m = nb + 3 * nc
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
        Wa=z((m, nu)), Y=z((m, nu)), Gbuf=z(m * m), Lbuf=z(nb * nb), c=z(m), lam=z(m), xi=z(m),
        mu_a=z(nc), warmB=z(nb), warmN=z(nc), warmT=z((nc, 2)),
    )


# --------------------------------------------------------------------------- the loop
def _make_loop(PROJ: bool, PY: bool, LAW: int):  # noqa: N803 (compile-time constants)
    """Compile-time specialisation of the loop (see :func:`run_steps`).

    ``PROJ``: the position projection; ``PY``: the ``numba.objmode`` hooks (Python
    controller / solver); ``LAW``: the compiled control law evaluated in the loop
    (:data:`LAW_NONE`, :data:`LAW_CASCADE`). All are closure constants, so numba prunes the
    branches a run does not take before typing and their kernels are neither compiled nor
    linked. Every specialisation executes the same floating-point operations as the others on
    the paths they share.
    """
    CASCADE = LAW == LAW_CASCADE  # noqa: N806 (compile-time constant)

    @njit(cache=True)
    def loop(fl, w, pw, opts, rec, k0, k1, t0, ctrl):
        """One specialisation of :func:`run_steps` (same arguments)."""
        # the options, the actuation and the records by name, once
        h, solver, tol, max_iter, beta = opts.h, opts.solver, opts.tol, opts.max_iter, opts.beta
        gap_tol, proj_tol, proj_iter = opts.gap_tol, opts.proj_tol, opts.proj_iter
        proj_welds = opts.proj_welds
        has_ctrl, tau, stop, law = ctrl.has_ctrl, ctrl.tau, ctrl.stop, ctrl.law
        Q, U, LB, LN, LT, GAP = rec.Q, rec.U, rec.LB, rec.LN, rec.LT, rec.GAP
        GN, GT, KV, DRIFT, RES, ITS = rec.GN, rec.GT, rec.KV, rec.DRIFT, rec.RES, rec.ITS
        METH, STAT, NACT, PRES, PITS = rec.METH, rec.STAT, rec.NACT, rec.PRES, rec.PITS
        qM, M, L, hv, ufree = w.qM, w.M, w.L, w.hv, w.ufree
        FP, FR, FJ = w.FP, w.FR, w.FJ
        gB, gE, WB, gaps, WN, WT1, WT2, act = w.gB, w.gE, w.WB, w.gaps, w.WN, w.WT1, w.WT2, w.act
        Wa, Y, cvec, lam, xi, mu_a = w.Wa, w.Y, w.c, w.lam, w.xi, w.mu_a
        warmB, warmN, warmT = w.warmB, w.warmN, w.warmT
        nu = U.shape[1]
        nb = gB.shape[0]
        nw = nb // 6
        nc = gaps.shape[0]
        nkv = w.kv_f.shape[0]
        blk, mask = w.blk, w.mask
        nblk = blk.shape[0]
        info = np.zeros(3)
        half = 0.5 * h
        for k in range(k0, k1):
            q_A = Q[k]
            u_A = U[k]
            q_E = Q[k + 1]
            u_E = U[k + 1]
            # 1. midpoint, controller (ZOH)
            advance(fl, q_A, u_A, half, qM)
            if PY and has_ctrl:
                call_controller(k, t0 + k * h + half)
                if stop[0] != 0:
                    STAT[k] = STATUS_STOPPED
                    return k
            # 2. M, h at the midpoint
            chain_fk(fl, qM, w.Tbuf, w.qbuf)
            # np.bool_: a plain bool argument, so frames_at / weld_rows compile once (a literal
            # True and a literal False are two numba types)
            frames_at(fl, qM, w.Tbuf, FP, FR, FJ, np.bool_(True))
            chain_dynamics(fl, qM, u_A, w.qbuf, w.ubuf, w.Mbuf, w.bbuf, w.fbuf)
            if CASCADE:
                big = cascade_law(k, t0 + k * h + half, qM, u_A, warmB, FP, FR, FJ, w.Mbuf,
                                  w.bbuf, tau, law)
                if not big <= law.par[2]:
                    STAT[k] = STATUS_STOPPED
                    return k
            smooth_dynamics(fl, u_A, tau, FP, FJ, M, hv, w.kv_f, w.Mbuf, w.bbuf, w.fbuf)
            # M is block diagonal (chains, bodies): factor and solve block by block (the
            # bits of the dense factor: the skipped terms are exact zeros)
            for b in range(nblk):
                if not cholesky_range(M, L, blk[b, 0], blk[b, 1]):
                    STAT[k] = STATUS_NOT_SPD
                    return k
            for j in range(nu):
                ufree[j] = h * hv[j]
            for b in range(nblk):
                cholesky_solve_range(L, ufree, blk[b, 0], blk[b, 1])
            for j in range(nu):
                ufree[j] += u_A[j]
                u_E[j] = ufree[j]
            # 3. rows at q_M
            if nb > 0:
                weld_rows(fl, FP, FR, FJ, gB, WB, np.bool_(True))
            # np.int64, not the literal 0: numba would type the projection's call once with
            # na = Literal[int](0) before the loop below widens it, compiling it twice
            na = np.int64(0)
            if nc > 0:
                contact_rows(fl, FP, FJ, gaps, WN, WT1, WT2)
                for i in range(nc):
                    if gaps[i] <= gap_tol or (PROJ and warmN[i] > 0.0 and gaps[i] <= proj_tol
                                              and fl.ct_k[i] == np.inf):
                        act[na] = i
                        na += 1
            m = nb + 3 * na
            meth = METHOD_NONE
            it = 0
            res = 0.0
            st = STATUS_OK
            if m > 0:
                # 4.-5. xi = G Lambda + c, rows [bilateral, normals, (t1, t2) per contact]
                for r in range(nb):
                    for j in range(nu):
                        Wa[r, j] = WB[r, j]
                for a in range(na):
                    i = act[a]
                    t = nb + na + 2 * a
                    for j in range(nu):
                        Wa[nb + a, j] = WN[i, j]
                        Wa[t, j] = WT1[i, j]
                        Wa[t + 1, j] = WT2[i, j]
                    mu_a[a] = fl.ct_mu[i]
                solve_rows(L, Wa, Y, m, blk, mask)
                G = delassus_blocks(Wa, Y, w.Gbuf, m, blk, mask)
                for r in range(m):
                    vf = 0.0
                    va = 0.0
                    for j in range(nu):
                        vf += Wa[r, j] * ufree[j]
                        va += Wa[r, j] * u_A[j]
                    if r < nb:
                        cvec[r] = vf + beta * gB[r] / half
                        lam[r] = warmB[r]
                    elif r < nb + na:
                        i = act[r - nb]
                        kc = fl.ct_k[i]
                        if kc < np.inf:
                            # compliant (Kelvin–Voigt) row: Λ_N = h max(0, f_E), f_E =
                            # −k g_N(q_E) − d ξ_N with g_N(q_E) ≈ g_N(q_M) + (h/2) ξ_N, i.e.
                            # Λ_N ≥ 0 ⊥ ξ_N + Λ_N/(h s) + k g_N(q_M)/s ≥ 0, s = d + h k/2
                            s_c = fl.ct_d[i] + half * kc
                            cvec[r] = vf + kc * gaps[i] / s_c
                            G[r, r] += 1.0 / (h * s_c)
                        elif PROJ:
                            # with the projection, Newton's law acts on resolvable impacts only
                            # (approach faster than one step's free-flight change |vf − va|); the
                            # slower ones close inelastically and are held by the projection
                            e_i = fl.ct_eN[i] if va < -abs(vf - va) else 0.0
                            pw.imp[i] = 1 if e_i > 0.0 else 0
                            cvec[r] = vf + e_i * va
                        else:
                            cvec[r] = vf + fl.ct_eN[i] * va
                        lam[r] = warmN[i]
                    else:
                        a = (r - nb - na) // 2
                        i = act[a]
                        cvec[r] = vf + fl.ct_eT[i] * va
                        lam[r] = warmT[i, (r - nb - na) % 2]
                c = cvec[:m]
                mu = mu_a[:na]
                lm = lam[:m]
                xm = xi[:m]
                direct_ok = False
                if solver == SOLVER_CHOLESKY and na == 0:
                    # pure equality step (welds, no active unilateral row): G Λ = −c directly
                    if solve_equalities(G, c, w.Lbuf, lm, m):
                        res = natural_map_residual_spatial(G, c, mu, nb, lm, xm)
                        meth = METHOD_DIRECT
                        direct_ok = res <= max(tol, 1e-8)
                        if not direct_ok:
                            for r in range(m):
                                lm[r] = warmB[r]
                if direct_ok:
                    pass
                elif PY and solver == SOLVER_EXTERNAL:
                    call_solver(k, G, c, mu, nb, lm, xm, info)
                    meth = METHOD_EXTERNAL
                    it = int(info[0])
                    st = int(info[1])
                    res = natural_map_residual_spatial(G, c, mu, nb, lm, xm)
                    if st == 0 and not res <= max(tol, 1e-8):
                        st = STATUS_UNCONVERGED
                else:
                    it, code = prox_spatial(G, c, mu, nb, lm, xm, tol, max_iter)
                    meth = METHOD_PROX
                    res = natural_map_residual_spatial(G, c, mu, nb, lm, xm)
                    if not (code == 0 and res <= tol):
                        st = STATUS_UNCONVERGED
                        if na == 0:
                            # pure equality problem: G Λ = −c exactly (G = W M⁻¹ Wᵀ SPD iff
                            # the weld rows are independent)
                            if solve_equalities(G, c, w.Lbuf, lm, m):
                                res2 = natural_map_residual_spatial(G, c, mu, nb, lm, xm)
                                meth = METHOD_DIRECT
                                res = res2
                                if res2 <= max(tol, 1e-8):
                                    st = STATUS_OK
                for r in range(m):
                    lr = lam[r]
                    if lr != 0.0:
                        for b in range(nblk):
                            if mask[r] & (1 << b):
                                for j in range(blk[b, 0], blk[b, 1]):
                                    u_E[j] += lr * Y[r, j]
            # 6. end of step
            advance(fl, qM, u_E, half, q_E)
            # warm starts and records
            for i in range(nc):
                warmN[i] = 0.0
                warmT[i, 0] = 0.0
                warmT[i, 1] = 0.0
            for r in range(nb):
                warmB[r] = lam[r]
            for a in range(na):
                i = act[a]
                warmN[i] = lam[nb + a]
                warmT[i, 0] = lam[nb + na + 2 * a]
                warmT[i, 1] = lam[nb + na + 2 * a + 1]
            METH[k] = meth
            ITS[k] = it
            RES[k] = res
            STAT[k] = st
            NACT[k] = na
            for r in range(nb):
                LB[k, r] = warmB[r]
            for i in range(nc):
                LN[k, i] = warmN[i]
                LT[k, i, 0] = warmT[i, 0]
                LT[k, i, 1] = warmT[i, 1]
                GAP[k, i] = gaps[i]
                gn = 0.0
                g1 = 0.0
                g2 = 0.0
                for j in range(nu):
                    gn += WN[i, j] * u_E[j]
                    g1 += WT1[i, j] * u_E[j]
                    g2 += WT2[i, j] * u_E[j]
                GN[k, i] = gn
                GT[k, i, 0] = g1
                GT[k, i, 1] = g2
            for i in range(nkv):
                KV[k, i] = w.kv_f[i]
            if PROJ:
                finite = True
                for j in range(nu):
                    if not (np.isfinite(q_E[j]) and np.isfinite(u_E[j])):
                        finite = False
                if finite:
                    n_p, p_it, p_res = project(fl, w, pw, q_E, u_E, half, na, nb, lam, proj_tol,
                                               proj_iter, proj_welds)
                    PRES[k] = p_res
                    PITS[k] = p_it
                    if n_p > 0 and not p_res <= proj_tol and st == STATUS_OK:
                        STAT[k] = STATUS_PROJECTION
            if nb > 0:
                # closure drift at q_E (positions only, no Jacobians)
                chain_fk(fl, q_E, w.Tbuf, w.qbuf)
                frames_at(fl, q_E, w.Tbuf, FP, FR, FJ, np.bool_(False))
                weld_rows(fl, FP, FR, FJ, gE, WB, np.bool_(False))
                dp, dr = weld_error(gE, nw)
                DRIFT[k, 0] = dp
                DRIFT[k, 1] = dr
            finite = True
            for j in range(nu):
                if not np.isfinite(u_E[j]):
                    finite = False
            for j in range(q_E.shape[0]):
                if not np.isfinite(q_E[j]):
                    finite = False
            if not finite:
                STAT[k] = STATUS_NONFINITE
                return k + 1
        return k1

    return loop


_LOOPS: dict[tuple[bool, bool, int], object] = {}


def loop_key(solver: int, has_ctrl: bool, proj: bool,
             law: int = LAW_NONE) -> tuple[bool, bool, int]:
    """The specialisation ``(PROJ, PY, LAW)`` of the loop a run with these settings uses
    (``has_ctrl``: a Python controller; ``law``: a compiled law, :data:`LAW_CASCADE`)."""
    return bool(proj), bool(has_ctrl or solver == SOLVER_EXTERNAL), int(law)


def compiled_loop(key: tuple[bool, bool, int]):
    """The numba dispatcher of specialisation ``key`` (created on first use, compiled on its
    first call or loaded from numba's cache)."""
    loop = _LOOPS.get(key)
    if loop is None:
        loop = _LOOPS[key] = _make_loop(*key)
    return loop


_OPTION_TYPES = tuple(get_type_hints(StepOptions).values())


def run_steps(fl: Any, w: Work, pw: Any, opts: StepOptions, rec: Records, k0: int, k1: int,
              t0: float, ctrl: StepControl) -> int:
    """Integrate steps ``k0 .. k1-1`` in place; returns the index of the last state written.

    Parameters
    ----------
    fl
        The flat model (:meth:`nsmb.spatial.SpatialModel.flatten`).
    w
        Its work arrays (:func:`make_work`).
    pw
        The projection's work arrays (:func:`nsmb.spatial.projection.make_proj_work`;
        placeholders when ``opts.proj`` is False).
    opts
        The run's step settings; each value is converted to its field's type.
    rec
        The states and per-step records, written in place: ``rec.Q[k0], rec.U[k0]`` is the
        start state, steps ``k0 .. k1-1`` write rows ``k0 + 1 .. k1`` of ``Q``, ``U`` and rows
        ``k0 .. k1-1`` of the per-step arrays.
    k0, k1
        The rows of the steps to take.
    t0
        Time of row 0 (s): ``Q[k], U[k]`` is the state at ``t0 + k h``.
    ctrl
        The actuation: a Python controller, a compiled law or a fixed ``tau``. A compiled law
        is evaluated at ``(t_M, q_M, u_A)`` after the chains' ``M_c``, ``b_c`` (zero-order
        hold, the Python controller's arguments) and writes ``tau``; when it returns a value
        above ``law.par[2]`` the run ends before the step.

    Returns
    -------
    int
        ``k1``, or the row the run stopped at: ``k`` when the controller or the law stopped
        it or the mass matrix is not SPD, ``k + 1`` on a non-finite state (``rec.STAT`` tells
        which).

    Notes
    -----
    The specialisation of the loop (:func:`loop_key`) follows from ``opts.solver``,
    ``opts.proj``, ``ctrl.has_ctrl`` and ``ctrl.law_kind``. With ``opts.proj`` the welds and
    the active rigid contacts are projected after each step (``STAT[k] = 4`` when it misses
    ``proj_tol``), a contact loaded in the previous step stays active while
    ``g_N(q_M) <= proj_tol``, and restitution acts on resolvable impacts only; with it False
    nothing of this runs and every operation is that of the plain step.
    """
    opts = StepOptions(*(t(v) for t, v in zip(_OPTION_TYPES, opts, strict=True)))
    law = _NO_LAW if ctrl.law is None else ctrl.law
    ctrl = StepControl(bool(ctrl.has_ctrl), ctrl.tau, ctrl.stop, int(ctrl.law_kind), law)
    key = loop_key(opts.solver, ctrl.has_ctrl, opts.proj, ctrl.law_kind)
    return compiled_loop(key)(fl, w, pw, opts, rec, int(k0), int(k1), float(t0), ctrl)


#: the ``law`` argument of the loops without a compiled law (never read)
_NO_LAW = np.zeros(1)
