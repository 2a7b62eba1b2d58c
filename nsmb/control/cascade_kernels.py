"""Numba kernel of the cascade controller's per-step work (twin of the numpy code).

:func:`cascade_step` does, for every arm, the desired end-effector trajectory from the desired
object trajectory (through the grasp constraints), the internal-wrench error (3.16) with the
squeeze ``h_Iid = [f_Id p̂_i; 0]``, the
internal-force impedance (3.61) and the task-space inverse dynamics (3.42)/(3.49), and advances the
reference states in place. :class:`nsmb.control.cooperative.CascadeController` keeps a plain-numpy
path with the same arithmetic; the tests compare the two.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _Lmat(Rt, Ra, out):
    """``out = L = −½ Σ_c Λ(c_t) Λ(c_a)`` (3.47) without temporaries
    (``Λ(x)Λ(y) = y xᵀ − (x·y) I``)."""
    tr = 0.0
    for k in range(3):
        tr += Rt[0, k] * Ra[0, k] + Rt[1, k] * Ra[1, k] + Rt[2, k] * Ra[2, k]
    for i in range(3):
        for j in range(3):
            v = 0.0
            for k in range(3):
                v += Ra[i, k] * Rt[j, k]
            out[i, j] = -0.5 * v + (0.5 * tr if i == j else 0.0)


@njit(cache=True)
def _Ldmat(Rt, wt, Ra, wa, out):
    """``out = L̇ = −½ Σ_c (Λ(ω_t × c_t)Λ(c_a) + Λ(c_t)Λ(ω_a × c_a))``

    The time derivative of ``L`` of (3.46), for which the thesis refers to its ref. [90].
    """
    tr = 0.0
    for i in range(3):
        for j in range(3):
            out[i, j] = 0.0
    for k in range(3):
        t0, t1, t2 = Rt[0, k], Rt[1, k], Rt[2, k]
        a0, a1, a2 = Ra[0, k], Ra[1, k], Ra[2, k]
        x0 = wt[1] * t2 - wt[2] * t1  # x = ω_t × c_t
        x1 = wt[2] * t0 - wt[0] * t2
        x2 = wt[0] * t1 - wt[1] * t0
        y0 = wa[1] * a2 - wa[2] * a1  # y = ω_a × c_a
        y1 = wa[2] * a0 - wa[0] * a2
        y2 = wa[0] * a1 - wa[1] * a0
        tr += x0 * a0 + x1 * a1 + x2 * a2 + t0 * y0 + t1 * y1 + t2 * y2
        a = (a0, a1, a2)
        x = (x0, x1, x2)
        y = (y0, y1, y2)
        t = (t0, t1, t2)
        for i in range(3):
            for j in range(3):
                out[i, j] -= 0.5 * (a[i] * x[j] + y[i] * t[j])
    for i in range(3):
        out[i, i] += 0.5 * tr


@njit(cache=True)
def _roterr(Ra, Rt, out, o):
    """``out[o:o+3] = ½ Σ_c c_a × c_t`` (angle/axis error, (3.45))."""
    e0 = 0.0
    e1 = 0.0
    e2 = 0.0
    for k in range(3):
        e0 += Ra[1, k] * Rt[2, k] - Ra[2, k] * Rt[1, k]
        e1 += Ra[2, k] * Rt[0, k] - Ra[0, k] * Rt[2, k]
        e2 += Ra[0, k] * Rt[1, k] - Ra[1, k] * Rt[0, k]
    out[o] = 0.5 * e0
    out[o + 1] = 0.5 * e1
    out[o + 2] = 0.5 * e2


@njit(cache=True)
def _solve_small(A, b, x, n, W):
    """``x = A⁻¹ b`` for ``n ≤ 6`` by Gaussian elimination with partial pivoting (scratch
    ``W`` (6, 7)); ``numpy.linalg.solve`` semantics up to round-off."""
    for i in range(n):
        for j in range(n):
            W[i, j] = A[i, j]
        W[i, n] = b[i]
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(W[r, c]) > abs(W[p, c]):
                p = r
        if p != c:
            for j in range(n + 1):
                tmp = W[c, j]
                W[c, j] = W[p, j]
                W[p, j] = tmp
        for r in range(c + 1, n):
            f = W[r, c] / W[c, c]
            for j in range(c, n + 1):
                W[r, j] -= f * W[c, j]
    for i in range(n - 1, -1, -1):
        v = W[i, n]
        for j in range(i + 1, n):
            v -= W[i, j] * x[j]
        x[i] = v / W[i, i]


@njit(cache=True)
def _advance_rotation(w, dt, R, T):
    """``R ← polar(Exp(ω dt) R)``: Rodrigues, then one Newton step of the polar decomposition
    ``R ← ½ (R + R⁻ᵀ)`` with ``R⁻ᵀ = cof(R)/det R`` (scratch ``T`` (2, 3, 3))."""
    p0, p1, p2 = w[0] * dt, w[1] * dt, w[2] * dt
    th2 = p0 * p0 + p1 * p1 + p2 * p2
    th = np.sqrt(th2)
    if th < 1e-12:
        a = 1.0
        b = 0.5
    else:
        a = np.sin(th) / th
        b = (1.0 - np.cos(th)) / th2
    K = ((0.0, -p2, p1), (p2, 0.0, -p0), (-p1, p0, 0.0))
    p = (p0, p1, p2)
    E = T[0]
    for i in range(3):
        for j in range(3):
            E[i, j] = a * K[i][j] + b * (p[i] * p[j] - (th2 if i == j else 0.0))
        E[i, i] += 1.0
    Q = T[1]
    for i in range(3):
        for j in range(3):
            Q[i, j] = E[i, 0] * R[0, j] + E[i, 1] * R[1, j] + E[i, 2] * R[2, j]
    det = (Q[0, 0] * (Q[1, 1] * Q[2, 2] - Q[1, 2] * Q[2, 1])
           - Q[0, 1] * (Q[1, 0] * Q[2, 2] - Q[1, 2] * Q[2, 0])
           + Q[0, 2] * (Q[1, 0] * Q[2, 1] - Q[1, 1] * Q[2, 0]))
    for i in range(3):
        i1 = (i + 1) % 3
        i2 = (i + 2) % 3
        for j in range(3):
            j1 = (j + 1) % 3
            j2 = (j + 2) % 3
            cof = Q[i1, j1] * Q[i2, j2] - Q[i1, j2] * Q[i2, j1]
            R[i, j] = 0.5 * (Q[i, j] + cof / det)


@njit(cache=True)
def cascade_step(
    x_od, w_od, a_od, wd_od, R_od, p_local, R_oi, h_s, f_Id, sign, Dinv, Bm, Sm,
    chi_r, R_r, v_r, w_r, chis, Rs, Js, Jdqds, Ms, bs, qds, Kp, Kv, dt,
    tau_out, u_out, h_Iid_out, motion_err_out, imp_err_out,
):  # fmt: skip
    """One controller step for n arms; reference states (chi_r, R_r, v_r, w_r) advanced in place.

    ``x_od`` position, ``w_od``/``wd_od`` angular velocity/acceleration and ``a_od`` linear
    acceleration of the desired object motion; ``R_od`` its orientation; the linear velocity is
    passed in ``x_od[3:6]``. Desired ee trajectory (through the grasp constraints), internal wrench
    error (3.16) with the squeeze ``h_Iid = [f_Id p̂_i; 0]``, internal-force impedance (3.61),
    task-space inverse dynamics
    (3.42)/(3.49). Written without temporaries (a fixed handful of scratch arrays per call);
    the numpy twin is :meth:`nsmb.control.cooperative.CascadeController._arms_numpy`.
    """
    n = p_local.shape[0]
    nj = Js.shape[2]
    W = np.empty((6, 7))
    M3 = np.empty((4, 3, 3))  # R_id, Lt, dLt, scratch
    L = np.empty((2, 3, 3))  # L, dL
    T2 = np.empty((2, 3, 3))
    V = np.empty((12, 6))  # vectors
    ps = np.empty((n, 3))
    F = np.zeros(3)
    Mo = np.zeros(3)
    # actual sticks and the motion part of the sensed wrench, (J_oᵀ)^# of (3.15)
    for i in range(n):
        for r in range(3):
            ps[i, r] = Rs[i, r, 0] * p_local[i, 0] + Rs[i, r, 1] * p_local[i, 1] \
                + Rs[i, r, 2] * p_local[i, 2]
    for i in range(n):
        f0, f1, f2 = h_s[6 * i], h_s[6 * i + 1], h_s[6 * i + 2]
        F[0] += f0
        F[1] += f1
        F[2] += f2
        Mo[0] += h_s[6 * i + 3] - (ps[i, 1] * f2 - ps[i, 2] * f1)
        Mo[1] += h_s[6 * i + 4] - (ps[i, 2] * f0 - ps[i, 0] * f2)
        Mo[2] += h_s[6 * i + 5] - (ps[i, 0] * f1 - ps[i, 1] * f0)
    for r in range(3):
        F[r] /= n
        Mo[r] /= n
    wo0, wo1, wo2 = w_od[0], w_od[1], w_od[2]
    for i in range(n):
        R_id, Lt, dLt = M3[0], M3[1], M3[2]
        p_id, chi_id, v_id, a_id = V[0], V[1], V[2], V[3]
        dh, e, ed, edd, rhs, wd_r = V[4], V[5], V[6], V[7], V[8], V[9]
        tw, u = V[10], V[11]
        # desired ee trajectory from the desired object trajectory and the grasp constants
        for r in range(3):
            for c in range(3):
                R_id[r, c] = R_od[r, 0] * R_oi[i, 0, c] + R_od[r, 1] * R_oi[i, 1, c] \
                    + R_od[r, 2] * R_oi[i, 2, c]
        for r in range(3):
            p_id[r] = R_id[r, 0] * p_local[i, 0] + R_id[r, 1] * p_local[i, 1] \
                + R_id[r, 2] * p_local[i, 2]
        q0, q1, q2 = p_id[0], p_id[1], p_id[2]
        c0, c1, c2 = wo1 * q2 - wo2 * q1, wo2 * q0 - wo0 * q2, wo0 * q1 - wo1 * q0  # ω × p
        chi_id[0], chi_id[1], chi_id[2] = x_od[0] - q0, x_od[1] - q1, x_od[2] - q2
        v_id[0], v_id[1], v_id[2] = x_od[3] - c0, x_od[4] - c1, x_od[5] - c2  # v + p × ω
        # a_id = a_od + (ω × p) × ω + p × ω̇
        a_id[0] = a_od[0] + (c1 * wo2 - c2 * wo1) + (q1 * wd_od[2] - q2 * wd_od[1])
        a_id[1] = a_od[1] + (c2 * wo0 - c0 * wo2) + (q2 * wd_od[0] - q0 * wd_od[2])
        a_id[2] = a_od[2] + (c0 * wo1 - c1 * wo0) + (q0 * wd_od[1] - q1 * wd_od[0])
        # internal wrench h_I = h_s − (J_oᵀ)^# J_oᵀ h_s and its desired value
        pn = np.sqrt(ps[i, 0] ** 2 + ps[i, 1] ** 2 + ps[i, 2] ** 2)
        hm0 = ps[i, 1] * F[2] - ps[i, 2] * F[1] + Mo[0]
        hm1 = ps[i, 2] * F[0] - ps[i, 0] * F[2] + Mo[1]
        hm2 = ps[i, 0] * F[1] - ps[i, 1] * F[0] + Mo[2]
        hm = (hm0, hm1, hm2)
        for k in range(3):
            h_Iid_out[6 * i + k] = f_Id * ps[i, k] / pn
            h_Iid_out[6 * i + 3 + k] = 0.0
            dh[k] = sign * (h_s[6 * i + k] - F[k] - f_Id * ps[i, k] / pn)
            dh[3 + k] = sign * (h_s[6 * i + 3 + k] - hm[k])
        # internal-force impedance (3.61)
        _Lmat(R_id, R_r[i], Lt)
        _Ldmat(R_id, w_od, R_r[i], w_r[i], dLt)
        for r in range(3):
            e[r] = chi_id[r] - chi_r[i, r]
            ed[r] = v_id[r] - v_r[i, r]
        _roterr(R_r[i], R_id, e, 3)
        for r in range(3):
            ed[3 + r] = (Lt[0, r] * wo0 + Lt[1, r] * wo1 + Lt[2, r] * wo2
                         - Lt[r, 0] * w_r[i, 0] - Lt[r, 1] * w_r[i, 1] - Lt[r, 2] * w_r[i, 2])
        for r in range(6):
            v = dh[r]
            for c in range(6):
                v -= Bm[i, r, c] * ed[c] + Sm[i, r, c] * e[c]
            rhs[r] = v
        for r in range(6):
            v = 0.0
            for c in range(6):
                v += Dinv[i, r, c] * rhs[c]
            edd[r] = v
        a_r0, a_r1, a_r2 = a_id[0] - edd[0], a_id[1] - edd[1], a_id[2] - edd[2]
        for r in range(3):
            v = -edd[3 + r]
            for c in range(3):
                w_c = w_od[c]
                v += dLt[c, r] * w_c + Lt[c, r] * wd_od[c] - dLt[r, c] * w_r[i, c]
            rhs[r] = v
        _solve_small(Lt, rhs, wd_r, 3, W)
        # task-space inverse dynamics (3.42), (3.49)
        for r in range(6):
            v = 0.0
            for c in range(nj):
                v += Js[i, r, c] * qds[i, c]
            tw[r] = v
        Lm, dL = L[0], L[1]
        _Lmat(R_r[i], Rs[i], Lm)
        _Ldmat(R_r[i], w_r[i], Rs[i], tw[3:], dL)
        for r in range(3):
            motion_err_out[6 * i + r] = chi_r[i, r] - chis[i, r]
        _roterr(Rs[i], R_r[i], motion_err_out, 6 * i + 3)
        a_r = (a_r0, a_r1, a_r2)
        for r in range(3):
            v = a_r[r]
            for c in range(3):
                v += Kv[r, c] * (v_r[i, c] - tw[c]) + Kp[r, c] * motion_err_out[6 * i + c]
            u[r] = v
        for r in range(3):
            v = 0.0
            for c in range(3):
                xid_c = (Lm[0, c] * w_r[i, 0] + Lm[1, c] * w_r[i, 1] + Lm[2, c] * w_r[i, 2]
                         - Lm[c, 0] * tw[3] - Lm[c, 1] * tw[4] - Lm[c, 2] * tw[5])
                v += (dL[c, r] * w_r[i, c] + Lm[c, r] * wd_r[c] - dL[r, c] * tw[3 + c]
                      + Kv[3 + r, 3 + c] * xid_c + Kp[3 + r, 3 + c] * motion_err_out[6 * i + 3 + c])
            rhs[r] = v
        _solve_small(Lm, rhs, e, 3, W)  # e reused as scratch
        for r in range(3):
            u[3 + r] = e[r]
        for r in range(6):
            rhs[r] = u[r] - Jdqds[i, r]
        _solve_small(Js[i], rhs, ed, 6, W)  # ed reused: J⁻¹ (u − J̇q̇)
        for r in range(nj):
            v = bs[i, r]
            for c in range(6):
                v += Js[i, c, r] * h_s[6 * i + c]
            for c in range(nj):
                v += Ms[i, r, c] * ed[c]
            tau_out[i, r] = v
        for r in range(6):
            u_out[i, r] = u[r]
        # impedance error (recorded) = [chi_id − chi_r; ξ̃] before the reference advances
        for r in range(3):
            imp_err_out[6 * i + r] = chi_id[r] - chi_r[i, r]
        _roterr(R_r[i], R_id, imp_err_out, 6 * i + 3)
        # advance the reference: semi-implicit Euler, rotation by the exponential map
        v_r[i, 0] += dt * a_r0
        v_r[i, 1] += dt * a_r1
        v_r[i, 2] += dt * a_r2
        for r in range(3):
            chi_r[i, r] += dt * v_r[i, r]
            w_r[i, r] += dt * wd_r[r]
        _advance_rotation(w_r[i], dt, R_r[i], T2)
