"""One Moreau time step — the hot loop of nsmb (thesis (3.39)–(3.41), App. D).

Midpoint scheme, for a step ``[t_A, t_E]`` of length ``h``:

1. ``t_M = t_A + h/2``, ``q_M = q_A + h/2 u_A``;
2. ``M_M = M(q_M)``, ``h_M = h(q_M, u_A, t_M) + tau`` (``tau`` = controller output, held);
3. active set by gap prediction ``A = {i : g_N,i(q_M) <= gap_tol}``; ``gap_tol`` = 1e-9 m by
   default ([P]: bodies placed exactly in contact, whose gaps evaluate to ±1e-17, start closed,
   and the velocity residue of the 1e-9 solver tolerance does not reopen a resting contact;
   the plain rule ``g_N(q_M) <= 0`` has no margin);
4. discretised (3.39): ``M_M (u_E - u_A) - h_M h = W_M Lambda``;
5. Newton impact law (D.26) on active contacts, ``xi = gamma_E + E gamma_A``, with the
   Signorini–Coulomb impulse law (D.17)–(D.18); bilateral rows ``xi_B = 0``;
6. ``q_E = q_M + h/2 u_E``.

Eliminating ``u_E`` gives the per-step problem ``xi = G Lambda + c`` with the Delassus
matrix ``G = W^T M^{-1} W`` and ``c = W^T u_free + E W^T u_A``, ``u_free = u_A + h M^{-1} h_M``
(a :class:`contact.ContactProblem`, unknowns ``[bilateral, normals, tangents]``), solved by
:func:`contact.kernels.prox_planar` (tolerance 1e-9), with :func:`contact.kernels.lemke_planar`
as fallback; a step neither solves is kept and flagged (``status != 0``).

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

Everything here is numba-compiled and allocation-free per step; :func:`run_steps` runs many
steps in one call. A Python controller is called once per step from inside the compiled loop
(``numba.objmode``), so the rest stays compiled; the same hook runs any Python
:func:`contact.solve` method on the assembled problem. A controller that is one of the
engine's compiled laws (:mod:`nsmb.actuation`) is evaluated in the loop instead, without the
hook. ``tests/engine/reference_step.py`` is the plain-numpy twin the tests compare against.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, get_type_hints

import numpy as np
from numba import njit
from numpy.typing import NDArray

from contact.kernels import (
    lemke_planar,
    lu_factor,
    lu_solve,
    natural_map_residual_planar,
    prox_planar,
)
from nsmb.actuation import eval_law
from nsmb.dense import delassus
from nsmb.forces import (
    chain_forces,
    kv_forces,
    mass_factor,
    mass_matrix,
    mass_solve,
    rigid_gravity,
)
from nsmb.geometry import all_contacts, bilateral_kinematics, compute_frames
from nsmb.hooks import call_controller, call_solver
from nsmb.projection import mixed_lcp_pgs, projection_residual

if TYPE_CHECKING:
    from nsmb.model import FlatModel

SCHEME_MIDPOINT = 0
SCHEME_THETA = 1
SOLVER_PROX = 0
SOLVER_LEMKE = 1
SOLVER_EXTERNAL = 2
SOLVER_CAPTURE = 3
CTRL_NONE = 0
CTRL_PYTHON = 1
CTRL_COMPILED = 2
METHOD_NONE = 0
METHOD_PROX = 1
METHOD_LEMKE = 2
METHOD_EXTERNAL = 3
#: step status: 0 solved; 1 no solver converged (flagged); 2 non-finite state (run stopped);
#: 3 mass matrix not positive definite (run stopped)
STATUS_OK = 0
STATUS_UNCONVERGED = 1
STATUS_NONFINITE = 2
STATUS_NOT_SPD = 3
#: 4: the step's problem was solved but the position projection (``projection=True``) did not
#: reach its tolerance within its Newton iterations (flagged, the run goes on)
STATUS_PROJECTION = 4


class Work(NamedTuple):
    """Preallocated per-run work arrays (no allocation inside the step)."""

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


def make_work(fm) -> Work:
    """Allocate the work arrays for flat model ``fm``."""
    nu = int(fm.n_u)
    nf = fm.fr_kind.shape[0]
    nc = fm.ct_kind.shape[0]
    nb = 2 * fm.pin_a.shape[0] + fm.ang_a.shape[0]
    nkv = fm.kv_kind.shape[0]
    nmax = fm.ch_len.shape[1]
    m = nb + 2 * nc
    z = np.zeros
    return Work(
        pose=z((nf, 3)), J=z((nf, 3, nu)), M=z((nu, nu)), L=z((nu, nu)), hv=z(nu),
        ufree=z(nu), qM=z(nu), gaps=z(nc), WN=z((nc, nu)), WT=z((nc, nu)), gB=z(nb),
        WB=z((nb, nu)), act=np.zeros(nc, dtype=np.int64), Wa=z((m, nu)), Y=z((m, nu)),
        Gbuf=z(m * m), c=z(m), lam=z(m), lam2=z(m), xi=z(m), mu_a=z(nc), kv_f=z(nkv),
        warmN=z(nc), warmT=z(nc), warmB=z(nb), K=z((nu, nu)), C=z((nu, nu)),
        Mhat=z((nu, nu)), piv=np.zeros(nu, dtype=np.int64), qP=z(nu), uP=z(nu), hP=z(nu),
        hQ=z(nu), kvP=z(nkv), pose2=z((nf, 3)), J2=z((nf, 3, nu)), wN=z(nu), wT=z(nu),
        sc=z((8, max(nu, 2))), cs=z((nmax + 1, 8)),
        qN=z(nu), gN2=z(nc), WN2=z((nc, nu)), WT2=z((nc, nu)), gB2=z(nb), WB2=z((nb, nu)),
        prow=np.zeros(nc, dtype=np.int64), Wp=z((nb + nc, nu)), Yp=z((nb + nc, nu)),
        Gp=z((nb + nc) ** 2), cp=z(nb + nc), Pp=z(nb + nc), wp=z(nb + nc), Pacc=z(nb + nc),
        gp=z(nb + nc), imp=np.zeros(nc, dtype=np.int64),
    )


class StepOptions(NamedTuple):
    """The scalar settings of a run's steps (one value per run, read by every step).

    Each field has one Python type (``float``, ``int`` or ``bool``): :func:`run_steps`
    converts the values to it, so one specialisation of the loop has one numba signature.
    """

    #: step length ``h = t_E - t_A`` (s)
    h: float
    #: time-stepping scheme: ``SCHEME_MIDPOINT`` (0, Moreau's midpoint step, thesis (3.39)) or
    #: ``SCHEME_THETA`` (1, the θ-method)
    scheme: int
    #: θ of the θ-method, in (0, 1]; the midpoint scheme ignores it
    theta: float
    #: the smooth forces depend on the state (chains or Kelvin–Voigt elements): with the
    #: θ-method the step uses the iteration matrix ``M_hat = M - θhC - θ²h²K``
    stdep: bool
    #: per-step solver: ``SOLVER_PROX`` (0), ``SOLVER_LEMKE`` (1) (compiled, each the other's
    #: fallback), ``SOLVER_EXTERNAL`` (2, the Python solver in ``nsmb.hooks.SOLVER_SLOT``) or
    #: ``SOLVER_CAPTURE`` (3, the problem is handed to that slot, impulses 0)
    solver: int
    #: solver tolerance on the natural-map residual of the per-step problem (m/s)
    tol: float
    #: prox iterations at most
    max_iter: int
    #: Lemke pivots at most
    max_pivots: int
    #: position correction β of the bilateral rows, ``ξ_B = W_B^T u_E + β g_B``-prediction
    #: (dimensionless)
    beta: float
    #: gap below which a contact is active at ``q_M`` (m)
    gap_tol: float
    #: position projection of the active rigid contacts after each step
    proj: bool
    #: projection tolerance (m); with ``proj`` a contact loaded in the previous step also
    #: stays active while ``g_N(q_M) <= proj_tol``
    proj_tol: float
    #: Newton corrections of the projection at most
    proj_iter: int


class StepControl(NamedTuple):
    """The actuation ``tau`` of the steps and where it comes from (zero-order hold)."""

    #: ``CTRL_NONE`` (0: ``tau`` fixed), ``CTRL_PYTHON`` (1: the Python controller in
    #: ``nsmb.hooks.CONTROLLER_SLOT`` is called once per step as ``(k, t_M)`` after ``w.qM``
    #: holds ``q_M``; it reads ``U[k]`` and writes ``tau``) or ``CTRL_COMPILED`` (2: the
    #: compiled law ``law`` evaluated at ``(t_M, q_M, u_A)`` into ``tau``,
    #: :func:`nsmb.actuation.eval_law`)
    mode: int
    #: the compiled law's kind (:mod:`nsmb.actuation`; read with ``CTRL_COMPILED`` only)
    law: int
    #: the compiled law's float data (``ControlLaw.fp``; length 1 when unused)
    fp: NDArray[np.float64]
    #: the compiled law's integer data (``ControlLaw.ip``; length 1 when unused)
    ip: NDArray[np.int64]
    #: generalised actuation forces added to the smooth forces ``h`` of (3.39) (N, N m; n_u),
    #: held over each step
    tau: NDArray[np.float64]


class Records(NamedTuple):
    """The arrays :func:`run_steps` writes: the states and one row per step.

    ``Q[k], U[k]`` is the state at ``t0 + (kb + k) h``; row ``k`` of the per-step arrays
    describes the step from ``Q[k], U[k]`` to ``Q[k + 1], U[k + 1]``. Per-contact columns
    follow ``FlatModel.ct_kind``; impulses are those of the step, ``Λ = ∫ dΛ`` over
    ``[t_A, t_E]`` (N s, or N m s for a moment). ``PRES``, ``PITS`` may have length 1 when
    ``StepOptions.proj`` is False (not written).
    """

    #: generalised positions ``q`` (m, rad; steps + 1, n_u)
    Q: NDArray[np.float64]
    #: generalised velocities ``u`` (m/s, rad/s; steps + 1, n_u)
    U: NDArray[np.float64]
    #: normal impulses ``Λ_N`` (0 on inactive contacts; steps, n_contacts)
    LN: NDArray[np.float64]
    #: tangential impulses ``Λ_T`` (steps, n_contacts)
    LT: NDArray[np.float64]
    #: bilateral impulses ``Λ_B``, two per pin, one per angle weld (steps, n_bilateral)
    LB: NDArray[np.float64]
    #: gaps ``g_N(q_M)`` at the step's midpoint (m; steps, n_contacts)
    GAP: NDArray[np.float64]
    #: normal relative velocities after the step ``γ_N,E = W_N(q_M)^T u_E`` (m/s)
    GN: NDArray[np.float64]
    #: tangential relative velocities after the step ``γ_T,E = W_T(q_M)^T u_E`` (m/s)
    GT: NDArray[np.float64]
    #: normal relative velocities before the step ``γ_N,A = W_N(q_M)^T u_A`` (m/s), the
    #: ``γ_A`` of Newton's impact law (D.26)
    GNPRE: NDArray[np.float64]
    #: Kelvin–Voigt element forces where the step evaluates its smooth forces: ``(q_M, u_A)``,
    #: or ``(q_A, u_A)`` with the θ-method's iteration matrix (N; steps, n_kelvin_voigt)
    KV: NDArray[np.float64]
    #: natural-map residual of the per-step problem (m/s; steps)
    RES: NDArray[np.float64]
    #: solver iterations (prox) or pivots (Lemke) (steps)
    ITS: NDArray[np.int64]
    #: method that gave the kept solution, ``METHOD_*`` (steps)
    METH: NDArray[np.int64]
    #: step status, ``STATUS_*`` (steps)
    STAT: NDArray[np.int64]
    #: active contacts (steps)
    NACT: NDArray[np.int64]
    #: position projection residual (m; steps, or 1)
    PRES: NDArray[np.float64]
    #: Newton corrections the projection applied (steps, or 1)
    PITS: NDArray[np.int64]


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
        kv_forces(fm.kv_kind, fm.kv_a, fm.kv_b, fm.kv_k, fm.kv_d, fm.pt_frame, fm.pt_local,
                  fm.pt_radius, fm.hp_point, fm.hp_normal, pose, J, u, out_h, kv_f, wN, wT, sc)


@njit(cache=True)
def _frames_at(fm, q, pose, J):
    compute_frames(fm.fr_kind, fm.fr_owner, fm.fr_link, fm.rb_off, fm.ch_off, fm.ch_base,
                   fm.ch_len, q, pose, J)


@njit(cache=True)
def _theta_free_velocity(fm, w, q_A, u_A, tau, h, theta):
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
def _solve_problem(G, c, mu, nb, lam, lam2, xi, solver, tol, max_iter, max_pivots):
    """Primary solver (prox or lemke), the other as fallback.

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
            it, st = prox_planar(G, c, mu, nb, lam, xi, tol, max_iter)
            meth = METHOD_PROX
        else:
            it, st = lemke_planar(G, c, mu, nb, lam, xi, max_pivots)
            meth = METHOD_LEMKE
        res = natural_map_residual_planar(G, c, mu, nb, lam, xi)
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
def _project(fr_kind, fr_owner, fr_link, rb_off, ch_off, ch_n, ch_base, ch_len, ct_kind, ct_a,
             ct_b, ct_k, pt_frame, pt_local, pt_radius, hp_point, hp_normal, pin_a, pin_b,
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
        all_contacts(ct_kind, ct_a, ct_b, pt_frame, pt_local, pt_radius, hp_point, hp_normal,
                     pose2, J2, gN2, WN2, WT2, sc)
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


# --------------------------------------------------------------------------- the loop
def _make_loop(LU: bool, PROJ: bool, PY: bool):  # noqa: N803 (compile-time constants)
    """Compile-time specialisation of the loop (see :func:`run_steps`).

    ``LU``: θ-method with state-dependent forces (``M_hat``, LU factors); ``PROJ``: the
    position projection; ``PY``: the ``numba.objmode`` hooks (Python controller / solver).
    The three are closure constants, so numba prunes the branches a run does not take before
    typing and their kernels are neither compiled nor linked. Every specialisation executes
    the same floating-point operations as the others on the paths they share.
    """
    SYM = not LU  # noqa: N806 (G is symmetric unless M_hat is)

    @njit(cache=True)
    def loop(fm, w, opts, rec, k0, k1, t0, ctrl, kb):
        """One specialisation of :func:`run_steps` (same arguments)."""
        # the options, the actuation and the records by name, once
        h, scheme, theta, solver = opts.h, opts.scheme, opts.theta, opts.solver
        tol, max_iter, max_pivots = opts.tol, opts.max_iter, opts.max_pivots
        beta, gap_tol = opts.beta, opts.gap_tol
        proj_tol, proj_iter = opts.proj_tol, opts.proj_iter
        mode, law, law_fp, law_ip, tau = ctrl.mode, ctrl.law, ctrl.fp, ctrl.ip, ctrl.tau
        Q, U, LN, LT, LB, GAP = rec.Q, rec.U, rec.LN, rec.LT, rec.LB, rec.GAP
        GN, GT, GNPRE, KV, RES, ITS = rec.GN, rec.GT, rec.GNPRE, rec.KV, rec.RES, rec.ITS
        METH, STAT, NACT, PRES, PITS = rec.METH, rec.STAT, rec.NACT, rec.PRES, rec.PITS
        # unpack once: kernels get explicit arrays (cheap calls), see nsmb.geometry
        fr_kind, fr_owner, fr_link = fm.fr_kind, fm.fr_owner, fm.fr_link
        rb_off, rb_mass, rb_inertia = fm.rb_off, fm.rb_mass, fm.rb_inertia
        ch_off, ch_n, ch_len, ch_com = fm.ch_off, fm.ch_n, fm.ch_len, fm.ch_com
        ch_mass, ch_inertia, ch_base = fm.ch_mass, fm.ch_inertia, fm.ch_base
        pt_frame, pt_local, pt_radius = fm.pt_frame, fm.pt_local, fm.pt_radius
        hp_point, hp_normal = fm.hp_point, fm.hp_normal
        ct_kind, ct_a, ct_b = fm.ct_kind, fm.ct_a, fm.ct_b
        ct_mu, ct_eN, ct_eT = fm.ct_mu, fm.ct_eN, fm.ct_eT
        ct_k, ct_d = fm.ct_k, fm.ct_d
        gravity = fm.gravity
        pose, J, M, L, hv, ufree, qM = w.pose, w.J, w.M, w.L, w.hv, w.ufree, w.qM
        gaps, WN, WT, gB, WB, act = w.gaps, w.WN, w.WT, w.gB, w.WB, w.act
        Wa, Y, Gbuf, cvec, lam, lam2, xi = w.Wa, w.Y, w.Gbuf, w.c, w.lam, w.lam2, w.xi
        mu_a, kv_f, warmN, warmT, warmB = w.mu_a, w.kv_f, w.warmN, w.warmT, w.warmB
        sc, cs, wN, wT = w.sc, w.cs, w.wN, w.wT
        pin_a, pin_b, ang_a, ang_b, ang_val = fm.pin_a, fm.pin_b, fm.ang_a, fm.ang_b, fm.ang_val
        pose2, J2, gN2, WN2, WT2, gB2, WB2 = w.pose2, w.J2, w.gN2, w.WN2, w.WT2, w.gB2, w.WB2
        prow, Wp, Yp, Gp, cp, Pp, wp = w.prow, w.Wp, w.Yp, w.Gp, w.cp, w.Pp, w.wp
        Pacc, gproj, qN, imp = w.Pacc, w.gp, w.qN, w.imp
        nu = Q.shape[1]
        nc = gaps.shape[0]
        nb = gB.shape[0]
        n_ch = ch_off.shape[0]
        n_kv = fm.kv_kind.shape[0]
        info = np.zeros(3)
        half = 0.5 * h
        th_c = theta if scheme == SCHEME_THETA else 0.5  # where q_E sits between q_A and u_E
        # the projection's last kinematics were evaluated at the next midpoint: reused (copied)
        # when that is bit for bit this step's q_M
        reuse = False
        for k in range(k0, k1):
            t_A = t0 + (kb + k) * h
            q_A = Q[k]
            u_A = U[k]
            q_E = Q[k + 1]
            u_E = U[k + 1]
            # 1. midpoint
            for j in range(nu):
                qM[j] = q_A[j] + half * u_A[j]
            if PY and mode == CTRL_PYTHON:
                call_controller(kb + k, t_A + half)
            elif mode == CTRL_COMPILED:
                eval_law(law, t_A + half, qM, u_A, law_fp, law_ip, tau)
            # 2. M, h at the midpoint
            if reuse:
                for j in range(nu):
                    if qM[j] != qN[j]:
                        reuse = False
            if reuse:
                pose[:, :] = pose2
                J[:, :, :] = J2
            else:
                compute_frames(fr_kind, fr_owner, fr_link, rb_off, ch_off, ch_base, ch_len, qM,
                               pose, J)
            if n_ch > 0:
                mass_matrix(rb_off, rb_mass, rb_inertia, ch_off, ch_n, ch_len, ch_com, ch_mass,
                            ch_inertia, ch_base, qM, M, cs)
            elif k == k0:
                mass_matrix(rb_off, rb_mass, rb_inertia, ch_off, ch_n, ch_len, ch_com, ch_mass,
                            ch_inertia, ch_base, qM, M, cs)
            if not mass_factor(rb_off, ch_off, ch_n, M, L):
                STAT[k] = STATUS_NOT_SPD
                return k
            if LU:
                if not _theta_free_velocity(fm, w, q_A, u_A, tau, h, theta):
                    STAT[k] = STATUS_NOT_SPD
                    return k
            else:
                rigid_gravity(rb_off, rb_mass, gravity, hv)
                if n_ch > 0:
                    chain_forces(ch_off, ch_n, ch_len, ch_com, ch_mass, ch_base, fm.ch_visc,
                                 fm.ch_coul, fm.ch_fofs, fm.ch_smooth, fm.ch_rest, gravity, qM,
                                 u_A, hv, cs)
                if n_kv > 0:
                    kv_forces(fm.kv_kind, fm.kv_a, fm.kv_b, fm.kv_k, fm.kv_d, pt_frame, pt_local,
                              pt_radius, hp_point, hp_normal, pose, J, u_A, hv, kv_f, wN, wT, sc)
                for j in range(nu):
                    ufree[j] = h * (hv[j] + tau[j])
                mass_solve(rb_off, ch_off, ch_n, M, L, ufree)
            for j in range(nu):
                ufree[j] += u_A[j]
            # 3. contact kinematics at q_M, active set by gap prediction
            if reuse:
                gaps[:] = gN2
                WN[:, :] = WN2
                WT[:, :] = WT2
            else:
                all_contacts(ct_kind, ct_a, ct_b, pt_frame, pt_local, pt_radius, hp_point,
                             hp_normal, pose, J, gaps, WN, WT, sc)
            reuse = False
            if nb > 0:
                bilateral_kinematics(pt_frame, pt_local, pt_radius, fm.pin_a, fm.pin_b, fm.ang_a,
                                     fm.ang_b, fm.ang_val, pose, J, gB, WB, sc)
            # np.int64, not the literal 0: numba would type the projection's call once with
            # na = Literal[int](0) before the loop below widens it, compiling it twice
            na = np.int64(0)
            for i in range(nc):
                if gaps[i] <= gap_tol or (PROJ and warmN[i] > 0.0 and gaps[i] <= proj_tol
                                          and ct_k[i] == np.inf):
                    act[na] = i
                    na += 1
            m = nb + 2 * na
            for j in range(nu):
                u_E[j] = ufree[j]
            meth = METHOD_NONE
            it = 0
            res = 0.0
            st = STATUS_OK
            if m > 0:
                # 4.-5. the per-step problem xi = G Lambda + c, rows [bilateral, normals, tangents]
                for r in range(nb):
                    for j in range(nu):
                        Wa[r, j] = WB[r, j]
                for a in range(na):
                    i = act[a]
                    for j in range(nu):
                        Wa[nb + a, j] = WN[i, j]
                        Wa[nb + na + a, j] = WT[i, j]
                    mu_a[a] = ct_mu[i]
                for r in range(m):
                    for j in range(nu):
                        Y[r, j] = Wa[r, j]
                    if LU:
                        lu_solve(w.Mhat, w.piv, Y[r])
                    else:
                        mass_solve(rb_off, ch_off, ch_n, M, L, Y[r])
                G = delassus(Wa, Y, Gbuf, m, nu, SYM)
                for r in range(m):
                    vf = 0.0
                    va = 0.0
                    for j in range(nu):
                        vf += Wa[r, j] * ufree[j]
                        va += Wa[r, j] * u_A[j]
                    if r < nb:
                        # drift correction: predicted g_B(q_E) ~ g_B(q_M) + W_B (q_E - q_M) = 0
                        if scheme == SCHEME_THETA:
                            cvec[r] = vf + beta * (gB[r] + h * (0.5 - theta) * va) / (theta * h)
                        else:
                            cvec[r] = vf + beta * gB[r] / half
                        lam[r] = warmB[r]
                    elif r < nb + na:
                        i = act[r - nb]
                        kc = ct_k[i]
                        if kc < np.inf:
                            # compliant (Kelvin–Voigt) row: Lambda_N = h max(0, f_E), f_E =
                            # -k g_N(q_E) - d xi_N with g_N(q_E) ~ g_tilde + th h xi_N, i.e.
                            # Lambda_N >= 0 _|_ xi_N + Lambda_N / (h s) + k g_tilde / s >= 0
                            s_c = ct_d[i] + th_c * h * kc
                            cvec[r] = vf + kc * (gaps[i] + h * (0.5 - th_c) * va) / s_c
                            G[r, r] += 1.0 / (h * s_c)
                        elif PROJ:
                            # with the projection, Newton's law acts on resolvable impacts only:
                            # approaching faster than one step's free-flight change |vf - va|
                            # (the variant e = 0 for gamma_A >= 0, plus that threshold);
                            # slower ones close inelastically and are held by the projection
                            e_i = ct_eN[i] if va < -abs(vf - va) else 0.0
                            imp[i] = 1 if e_i > 0.0 else 0
                            cvec[r] = vf + e_i * va
                        else:
                            cvec[r] = vf + ct_eN[i] * va
                        lam[r] = warmN[i]
                    else:
                        i = act[r - nb - na]
                        cvec[r] = vf + ct_eT[i] * va
                        lam[r] = warmT[i]
                c = cvec[:m]
                mu = mu_a[:na]
                lm = lam[:m]
                xm = xi[:m]
                if PY and solver > SOLVER_LEMKE:
                    call_solver(kb + k, G, c, mu, nb, lm, xm, info)
                    meth = METHOD_EXTERNAL
                    it = int(info[0])
                    st = int(info[1])
                    res = natural_map_residual_planar(G, c, mu, nb, lm, xm)
                    if st == 0 and not res <= max(tol, 1e-8):
                        st = STATUS_UNCONVERGED
                else:
                    meth, it, res, st = _solve_problem(G, c, mu, nb, lm, lam2[:m], xm, solver,
                                                       tol, max_iter, max_pivots)
                # u_E = u_free + M^{-1} W Lambda
                for r in range(m):
                    lr = lam[r]
                    if lr != 0.0:
                        for j in range(nu):
                            u_E[j] += lr * Y[r, j]
            # 6. end of step
            if scheme == SCHEME_THETA:
                for j in range(nu):
                    q_E[j] = q_A[j] + h * ((1.0 - theta) * u_A[j] + theta * u_E[j])
            else:
                for j in range(nu):
                    q_E[j] = qM[j] + half * u_E[j]
            # warm starts and records
            for i in range(nc):
                warmN[i] = 0.0
                warmT[i] = 0.0
            for r in range(nb):
                warmB[r] = lam[r]
            for a in range(na):
                i = act[a]
                warmN[i] = lam[nb + a]
                warmT[i] = lam[nb + na + a]
            METH[k] = meth
            ITS[k] = it
            RES[k] = res
            STAT[k] = st
            NACT[k] = na
            for i in range(nc):
                LN[k, i] = warmN[i]
                LT[k, i] = warmT[i]
                GAP[k, i] = gaps[i]
                gn = 0.0
                gt = 0.0
                gp = 0.0
                for j in range(nu):
                    gn += WN[i, j] * u_E[j]
                    gt += WT[i, j] * u_E[j]
                    gp += WN[i, j] * u_A[j]
                GN[k, i] = gn
                GT[k, i] = gt
                GNPRE[k, i] = gp
            for r in range(nb):
                LB[k, r] = warmB[r]
            for i in range(n_kv):
                KV[k, i] = kv_f[i]
            finite = True
            for j in range(nu):
                if not (np.isfinite(q_E[j]) and np.isfinite(u_E[j])):
                    finite = False
            if PROJ and finite:
                n_p, p_it, p_res = _project(
                    fr_kind, fr_owner, fr_link, rb_off, ch_off, ch_n, ch_base, ch_len, ct_kind,
                    ct_a, ct_b, ct_k, pt_frame, pt_local, pt_radius, hp_point, hp_normal, pin_a,
                    pin_b, ang_a, ang_b, ang_val, M, L, pose2, J2, gN2, WN2, WT2, gB2, WB2, sc,
                    act, prow, Wp, Yp, Gp, cp, Pp, wp, Pacc, gproj, qN, q_E, u_E, half, na, nb,
                    lam, imp, proj_tol, proj_iter)
                PRES[k] = p_res
                PITS[k] = p_it
                reuse = n_p > 0
                if n_p > 0 and not p_res <= proj_tol and st == STATUS_OK:
                    STAT[k] = STATUS_PROJECTION
                for j in range(nu):
                    if not np.isfinite(q_E[j]):
                        finite = False
            if not finite:
                STAT[k] = STATUS_NONFINITE
                return k + 1
        return k1

    return loop


_LOOPS: dict[tuple[bool, bool, bool], object] = {}


def loop_key(scheme: int, stdep: bool, proj: bool, ctrl: int, solver: int
             ) -> tuple[bool, bool, bool]:
    """The specialisation ``(LU, PROJ, PY)`` of the loop a run with these settings uses."""
    lu = bool(scheme == SCHEME_THETA and stdep)
    py = bool(ctrl == CTRL_PYTHON or solver > SOLVER_LEMKE)
    return lu, bool(proj), py


def compiled_loop(key: tuple[bool, bool, bool]):
    """The numba dispatcher of specialisation ``key`` (created on first use, compiled on its
    first call or loaded from numba's cache)."""
    loop = _LOOPS.get(key)
    if loop is None:
        loop = _LOOPS[key] = _make_loop(*key)
    return loop


_OPTION_TYPES = tuple(get_type_hints(StepOptions).values())


def run_steps(fm: FlatModel, w: Work, opts: StepOptions, rec: Records, k0: int, k1: int,
              t0: float, ctrl: StepControl, kb: int = 0) -> int:
    """Integrate steps ``k0 .. k1-1`` in place; returns the index of the last state written.

    Parameters
    ----------
    fm
        The flat model (:meth:`nsmb.model.Model.flatten`).
    w
        Its work arrays (:func:`make_work`).
    opts
        The run's step settings; each value is converted to its field's type.
    rec
        The states and per-step records, written in place: ``rec.Q[k0], rec.U[k0]`` is the
        start state, steps ``k0 .. k1-1`` write rows ``k0 + 1 .. k1`` of ``Q``, ``U`` and
        rows ``k0 .. k1-1`` of the per-step arrays.
    k0, k1
        The rows of the steps to take.
    t0
        Time of row ``-kb`` (s): ``Q[k], U[k]`` is the state at ``t0 + (kb + k) h``.
    ctrl
        The actuation ``tau`` (its array is written by a controller).
    kb
        Offset of the rows in the run (``kb`` > 0: the arrays hold a window of a longer run,
        e.g. one batch of a run that stores every N-th state); the hooks get step ``kb + k``.

    Returns
    -------
    int
        ``k1``, or the row the run stopped at: ``k`` on a non-SPD mass matrix, ``k + 1`` on
        a non-finite state (``rec.STAT`` tells which).

    Notes
    -----
    The specialisation of the loop (:func:`loop_key`) follows from ``opts.scheme``,
    ``opts.stdep``, ``opts.proj``, ``opts.solver`` and ``ctrl.mode``. With ``opts.proj`` the
    active rigid contacts are projected after each step (:func:`_project`, ``rec.PRES[k]``
    its residual, ``rec.PITS[k]`` the corrections applied).
    """
    opts = StepOptions(*(t(v) for t, v in zip(_OPTION_TYPES, opts, strict=True)))
    ctrl = StepControl(int(ctrl.mode), int(ctrl.law), ctrl.fp, ctrl.ip, ctrl.tau)
    key = loop_key(opts.scheme, opts.stdep, opts.proj, ctrl.mode, opts.solver)
    return compiled_loop(key)(fm, w, opts, rec, int(k0), int(k1), float(t0), ctrl, int(kb))
