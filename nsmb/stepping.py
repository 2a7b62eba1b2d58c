"""One Moreau time step — the hot loop of nsmb (spec nonsmooth-contact §5.2).

Midpoint scheme (normative, §5.2), for a step ``[t_A, t_E]`` of length ``h``:

1. ``t_M = t_A + h/2``, ``q_M = q_A + h/2 u_A``;
2. ``M_M = M(q_M)``, ``h_M = h(q_M, u_A, t_M) + tau`` (``tau`` = controller output, held);
3. active set by gap prediction ``A = {i : g_N,i(q_M) <= 0}``;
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

Bilateral constraints (pins, welds) are imposed on velocity level with a position correction
``xi_B = W_B^T u_E + β g_B(q_E)``-prediction (β = 1 default, [P]: the thesis eliminates
bilateral constraints by coordinates, spec §4; the correction removes the O(h²) drift).

Everything here is numba-compiled and allocation-free per step; :func:`run_steps` runs many
steps in one call. A Python controller is called once per step from inside the compiled loop
(``numba.objmode``), so the rest stays compiled. :mod:`nsmb.reference` is the plain-numpy twin
the tests compare against.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
from numba import njit

from contact.kernels import lemke_planar, natural_map_residual_planar, prox_planar
from nsmb.forces import mass_factor, mass_matrix, mass_solve, smooth_forces
from nsmb.geometry import all_contacts, bilateral_kinematics, compute_frames

SCHEME_MIDPOINT = 0
SCHEME_THETA = 1
SOLVER_PROX = 0
SOLVER_LEMKE = 1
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


class Scratch(NamedTuple):
    pa: np.ndarray
    pb: np.ndarray
    Ja: np.ndarray
    Jb: np.ndarray
    wa: np.ndarray
    wb: np.ndarray
    jp: np.ndarray
    cp: np.ndarray
    ph: np.ndarray
    om: np.ndarray
    jc: np.ndarray
    kn: np.ndarray
    kt: np.ndarray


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
    pose2: np.ndarray
    J2: np.ndarray
    s: Scratch


def make_work(fm) -> Work:
    """Allocate the work arrays for flat model ``fm``."""
    nu = int(fm.n_u)
    nf = fm.fr_kind.shape[0]
    nc = fm.ct_kind.shape[0]
    nb = 2 * fm.pin_a.shape[0] + fm.ang_a.shape[0]
    nkv = fm.kv_kind.shape[0]
    nmax = max(1, fm.ch_len.shape[1] if fm.ch_len.ndim == 2 else 1)
    m = nb + 2 * nc
    z = np.zeros
    s = Scratch(z(2), z(2), z((2, nu)), z((2, nu)), z(nu), z(nu), z((nmax + 1, 2)),
                z((nmax, 2)), z(nmax), z(nmax), z((2, nmax)), z(nu), z(nu))
    return Work(
        pose=z((nf, 3)), J=z((nf, 3, nu)), M=z((nu, nu)), L=z((nu, nu)), hv=z(nu),
        ufree=z(nu), qM=z(nu), gaps=z(nc), WN=z((nc, nu)), WT=z((nc, nu)), gB=z(nb),
        WB=z((nb, nu)), act=np.zeros(nc, dtype=np.int64), Wa=z((m, nu)), Y=z((m, nu)),
        Gbuf=z(m * m), c=z(m), lam=z(m), lam2=z(m), xi=z(m), mu_a=z(nc), kv_f=z(nkv),
        warmN=z(nc), warmT=z(nc), warmB=z(nb), K=z((nu, nu)), C=z((nu, nu)),
        Mhat=z((nu, nu)), piv=np.zeros(nu, dtype=np.int64), qP=z(nu), uP=z(nu), hP=z(nu),
        hQ=z(nu), pose2=z((nf, 3)), J2=z((nf, 3, nu)), s=s,
    )


# --------------------------------------------------------------------------- dense LU
@njit(cache=True)
def _lu_factor(A, piv):
    """In-place LU with partial pivoting; returns False if singular."""
    n = A.shape[0]
    for k in range(n):
        p = k
        amax = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > amax:
                amax = abs(A[i, k])
                p = i
        piv[k] = p
        if not amax > 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        for i in range(k + 1, n):
            A[i, k] /= A[k, k]
            f = A[i, k]
            for j in range(k + 1, n):
                A[i, j] -= f * A[k, j]
    return True


@njit(cache=True)
def _lu_solve(A, piv, x):
    n = A.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = x[k]
            x[k] = x[p]
            x[p] = tmp
    for i in range(n):
        v = x[i]
        for j in range(i):
            v -= A[i, j] * x[j]
        x[i] = v
    for i in range(n - 1, -1, -1):
        v = x[i]
        for j in range(i + 1, n):
            v -= A[i, j] * x[j]
        x[i] = v / A[i, i]


@njit(cache=True)
def _solve(fm, w, use_lu, x):
    if use_lu:
        _lu_solve(w.Mhat, w.piv, x)
    else:
        mass_solve(fm, w.M, w.L, x)


# --------------------------------------------------------------------------- one step
@njit(cache=True)
def step_assemble(fm, w, t_A, q_A, u_A, tau, h, scheme, theta, stdep, beta):
    """Steps 1–5 up to the contact problem. Returns ``(m, n_active, ok)``.

    On return ``G = w.Gbuf[:m*m].reshape(m, m)``, ``c = w.c[:m]``, ``mu = w.mu_a[:n_active]``
    form the per-step problem (unknowns ``[bilateral, normals, tangents]``), and
    ``w.lam[:m]`` holds the warm start. ``ok`` is False if the mass matrix is not SPD.
    """
    nu = q_A.shape[0]
    half = 0.5 * h
    for k in range(nu):
        w.qM[k] = q_A[k] + half * u_A[k]
    compute_frames(fm, w.qM, w.pose, w.J)
    mass_matrix(fm, w.qM, w.M, w.s)
    if not mass_factor(fm, w.M, w.L):
        return 0, 0, False
    use_lu = scheme == SCHEME_THETA and stdep
    if scheme == SCHEME_MIDPOINT or not stdep:
        smooth_forces(fm, w.qM, u_A, w.pose, w.J, w.hv, w.kv_f, w.s)
        for k in range(nu):
            w.ufree[k] = h * (w.hv[k] + tau[k])
        mass_solve(fm, w.M, w.L, w.ufree)
    else:
        # theta-method: h_A, K = dh/dq, C = dh/du at (q_A, u_A) by central differences
        compute_frames(fm, q_A, w.pose2, w.J2)
        smooth_forces(fm, q_A, u_A, w.pose2, w.J2, w.hv, w.kv_f, w.s)
        for j in range(nu):
            for k in range(nu):
                w.qP[k] = q_A[k]
                w.uP[k] = u_A[k]
            eq = 1e-7 * (1.0 + abs(q_A[j]))
            w.qP[j] = q_A[j] + eq
            compute_frames(fm, w.qP, w.pose2, w.J2)
            smooth_forces(fm, w.qP, u_A, w.pose2, w.J2, w.hP, w.s.kt, w.s)
            w.qP[j] = q_A[j] - eq
            compute_frames(fm, w.qP, w.pose2, w.J2)
            smooth_forces(fm, w.qP, u_A, w.pose2, w.J2, w.hQ, w.s.kt, w.s)
            for k in range(nu):
                w.K[k, j] = (w.hP[k] - w.hQ[k]) / (2.0 * eq)
            compute_frames(fm, q_A, w.pose2, w.J2)
            eu = 1e-7 * (1.0 + abs(u_A[j]))
            w.uP[j] = u_A[j] + eu
            smooth_forces(fm, q_A, w.uP, w.pose2, w.J2, w.hP, w.s.kt, w.s)
            w.uP[j] = u_A[j] - eu
            smooth_forces(fm, q_A, w.uP, w.pose2, w.J2, w.hQ, w.s.kt, w.s)
            for k in range(nu):
                w.C[k, j] = (w.hP[k] - w.hQ[k]) / (2.0 * eu)
        th = theta * h
        for i in range(nu):
            v = 0.0
            for j in range(nu):
                w.Mhat[i, j] = w.M[i, j] - th * w.C[i, j] - th * th * w.K[i, j]
                v += w.K[i, j] * u_A[j]
            w.ufree[i] = h * (w.hv[i] + th * v + tau[i])
        if not _lu_factor(w.Mhat, w.piv):
            return 0, 0, False
        _lu_solve(w.Mhat, w.piv, w.ufree)
    for k in range(nu):
        w.ufree[k] += u_A[k]

    # contact kinematics at q_M and the active set (gap prediction)
    all_contacts(fm, w.pose, w.J, w.gaps, w.WN, w.WT, w.s)
    nb = w.gB.shape[0]
    if nb > 0:
        bilateral_kinematics(fm, w.pose, w.J, w.gB, w.WB, w.s)
    na = 0
    for i in range(w.gaps.shape[0]):
        if w.gaps[i] <= 0.0:
            w.act[na] = i
            na += 1
    m = nb + 2 * na
    if m == 0:
        return 0, 0, True
    # rows of W^T: [bilateral, normals, tangents]
    for r in range(nb):
        for k in range(nu):
            w.Wa[r, k] = w.WB[r, k]
    for a in range(na):
        i = w.act[a]
        for k in range(nu):
            w.Wa[nb + a, k] = w.WN[i, k]
            w.Wa[nb + na + a, k] = w.WT[i, k]
        w.mu_a[a] = fm.ct_mu[i]
    for r in range(m):
        for k in range(nu):
            w.Y[r, k] = w.Wa[r, k]
        _solve(fm, w, use_lu, w.Y[r])
    G = w.Gbuf[: m * m].reshape(m, m)
    for r in range(m):
        for s_ in range(r, m):
            v = 0.0
            for k in range(nu):
                v += w.Wa[r, k] * w.Y[s_, k]
            G[r, s_] = v
            if s_ != r:
                if use_lu:
                    v2 = 0.0
                    for k in range(nu):
                        v2 += w.Wa[s_, k] * w.Y[r, k]
                    G[s_, r] = v2
                else:
                    G[s_, r] = v
    for r in range(m):
        vf = 0.0
        va = 0.0
        for k in range(nu):
            vf += w.Wa[r, k] * w.ufree[k]
            va += w.Wa[r, k] * u_A[k]
        if r < nb:
            # drift correction: predicted g_B(q_E) ~ g_B(q_M) + W_B (q_E - q_M) = 0
            if scheme == SCHEME_THETA:
                w.c[r] = vf + beta * (w.gB[r] + h * (0.5 - theta) * va) / (theta * h)
            else:
                w.c[r] = vf + beta * w.gB[r] / half
            w.lam[r] = w.warmB[r]
        elif r < nb + na:
            i = w.act[r - nb]
            w.c[r] = vf + fm.ct_eN[i] * va
            w.lam[r] = w.warmN[i]
        else:
            i = w.act[r - nb - na]
            w.c[r] = vf + fm.ct_eT[i] * va
            w.lam[r] = w.warmT[i]
    return m, na, True


@njit(cache=True)
def step_finish(fm, w, q_A, u_A, m, na, h, scheme, theta, q_E, u_E):
    """Steps 5–6 from the impulses ``w.lam[:m]``: ``u_E``, ``q_E`` and the warm starts."""
    nu = q_A.shape[0]
    nb = w.gB.shape[0]
    for k in range(nu):
        u_E[k] = w.ufree[k]
    for r in range(m):
        lr = w.lam[r]
        if lr != 0.0:
            for k in range(nu):
                u_E[k] += lr * w.Y[r, k]
    if scheme == SCHEME_THETA:
        for k in range(nu):
            q_E[k] = q_A[k] + h * ((1.0 - theta) * u_A[k] + theta * u_E[k])
    else:
        for k in range(nu):
            q_E[k] = w.qM[k] + 0.5 * h * u_E[k]
    for i in range(w.warmN.shape[0]):
        w.warmN[i] = 0.0
        w.warmT[i] = 0.0
    for r in range(nb):
        w.warmB[r] = w.lam[r]
    for a in range(na):
        i = w.act[a]
        w.warmN[i] = w.lam[nb + a]
        w.warmT[i] = w.lam[nb + na + a]


@njit(cache=True)
def solve_problem(w, m, na, solver, tol, max_iter, max_pivots):
    """Solve the assembled problem in ``w``: returns ``(method, iterations, residual, status)``.

    Primary ``solver`` (prox or lemke), the other as fallback; if neither converges, the
    solution with the smaller natural-map residual is kept and ``status = 1``.
    """
    if m == 0:
        return METHOD_NONE, 0, 0.0, STATUS_OK
    nb = m - 2 * na
    G = w.Gbuf[: m * m].reshape(m, m)
    c = w.c[:m]
    mu = w.mu_a[:na]
    lam = w.lam[:m]
    xi = w.xi[:m]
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
        ok = st == 0 and res <= max(tol, 1e-8) and np.isfinite(res)
        if ok:
            return meth, it, res, STATUS_OK
        if first == 0:
            if np.isfinite(res):
                best_res = res
            best_it = it
            best_meth = meth
            for r in range(m):
                w.lam2[r] = lam[r]
    # neither solver accepted: keep the better of the two
    if not (res <= best_res):
        for r in range(m):
            lam[r] = w.lam2[r]
        return best_meth, best_it, best_res, STATUS_UNCONVERGED
    return meth, it, res, STATUS_UNCONVERGED


def _controller_callback(k, t, q, u, tau):  # pragma: no cover - replaced at run time
    _CONTROLLER_SLOT[0](k, t, q, u, tau)


_CONTROLLER_SLOT: list = [None]


@njit(cache=True)
def run_steps(fm, w, k0, k1, t0, h, scheme, theta, stdep, solver, tol, max_iter,
              max_pivots, beta, has_ctrl, tau, Q, U, LN, LT, LB, GAP, GN, GT, GNPRE, KV,
              RES, ITS, METH, STAT, NACT):
    """Integrate steps ``k0 .. k1-1`` in place; returns the index of the last state written.

    ``Q[k], U[k]`` is the state at ``t0 + k h``; row ``k`` of the per-step arrays describes
    step ``k -> k+1``. With ``has_ctrl`` the Python controller installed in
    ``_CONTROLLER_SLOT`` is called once per step at ``(k, t_M, q_M, u_A, tau)`` (ZOH).
    Stops early (returning ``k``) on a non-finite state or a non-SPD mass matrix.
    """
    nu = Q.shape[1]
    nc = w.gaps.shape[0]
    nb = w.gB.shape[0]
    for k in range(k0, k1):
        t_A = t0 + k * h
        q_A = Q[k]
        u_A = U[k]
        if has_ctrl:
            for j in range(nu):
                w.qM[j] = q_A[j] + 0.5 * h * u_A[j]
            qm = w.qM
            tm = t_A + 0.5 * h
            with numba.objmode():
                _controller_callback(k, tm, qm, u_A, tau)
        m, na, ok = step_assemble(fm, w, t_A, q_A, u_A, tau, h, scheme, theta, stdep, beta)
        if not ok:
            STAT[k] = STATUS_NOT_SPD
            return k
        meth, it, res, st = solve_problem(w, m, na, solver, tol, max_iter, max_pivots)
        step_finish(fm, w, q_A, u_A, m, na, h, scheme, theta, Q[k + 1], U[k + 1])
        METH[k] = meth
        ITS[k] = it
        RES[k] = res
        STAT[k] = st
        NACT[k] = na
        for i in range(nc):
            LN[k, i] = w.warmN[i]
            LT[k, i] = w.warmT[i]
            GAP[k, i] = w.gaps[i]
            gn = 0.0
            gt = 0.0
            gp = 0.0
            for j in range(nu):
                gn += w.WN[i, j] * U[k + 1, j]
                gt += w.WT[i, j] * U[k + 1, j]
                gp += w.WN[i, j] * u_A[j]
            GN[k, i] = gn
            GT[k, i] = gt
            GNPRE[k, i] = gp
        for r in range(nb):
            LB[k, r] = w.warmB[r]
        for i in range(w.kv_f.shape[0]):
            KV[k, i] = w.kv_f[i]
        finite = True
        for j in range(nu):
            if not (np.isfinite(Q[k + 1, j]) and np.isfinite(U[k + 1, j])):
                finite = False
        if not finite:
            STAT[k] = STATUS_NONFINITE
            return k + 1
    return k1
