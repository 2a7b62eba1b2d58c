"""Numba kernels of the cascade controller's per-step work (twins of the numpy code).

:func:`cascade_step` does, for every arm, the desired end-effector trajectory from the desired
object trajectory (spec §4.3), the internal-wrench error (3.16) with the squeeze of spec §6, the
internal-force impedance (3.61) and the task-space inverse dynamics (3.42)/(3.49), and advances the
reference states in place. ``nsmb.control.cooperative`` keeps a plain-numpy path with the same
arithmetic; the tests compare the two.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _cross(a, b):
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@njit(cache=True)
def _skew(x):
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


@njit(cache=True)
def _rot_error(Ra, Rt):
    out = np.zeros(3)
    for k in range(3):
        out += 0.5 * _cross(Ra[:, k].copy(), Rt[:, k].copy())
    return out


@njit(cache=True)
def _L(Rt, Ra):
    out = np.zeros((3, 3))
    for k in range(3):
        out -= 0.5 * _skew(Rt[:, k].copy()) @ _skew(Ra[:, k].copy())
    return out


@njit(cache=True)
def _Ld(Rt, wt, Ra, wa):
    out = np.zeros((3, 3))
    for k in range(3):
        ct = Rt[:, k].copy()
        ca = Ra[:, k].copy()
        out -= 0.5 * (_skew(_cross(wt, ct)) @ _skew(ca) + _skew(ct) @ _skew(_cross(wa, ca)))
    return out


@njit(cache=True)
def _exp(w):
    th = np.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
    K = _skew(w)
    if th < 1e-12:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + (np.sin(th) / th) * K + ((1.0 - np.cos(th)) / th**2) * K @ K


@njit(cache=True)
def _reortho(R):
    # one Newton step of the polar decomposition: R ← ½ (R + R⁻ᵀ) (quadratic convergence)
    return 0.5 * (R + np.linalg.inv(R).T)


@njit(cache=True)
def cascade_step(
    x_od, w_od, a_od, wd_od, R_od, p_local, R_oi, h_s, f_Id, sign, Dinv, Bm, Sm,
    chi_r, R_r, v_r, w_r, chis, Rs, Js, Jdqds, Ms, bs, qds, Kp, Kv, dt,
    tau_out, u_out, h_Iid_out, motion_err_out, imp_err_out,
):  # fmt: skip
    """One controller step for n arms; reference states (chi_r, R_r, v_r, w_r) advanced in place.

    ``x_od`` position, ``w_od``/``wd_od`` angular velocity/acceleration and ``a_od`` linear
    acceleration of the desired object motion; ``R_od`` its orientation; the linear velocity is
    passed in ``x_od[3:6]``.
    """
    n = p_local.shape[0]
    v_od = x_od[3:6].copy()
    Kpt, Kpa = np.ascontiguousarray(Kp[:3, :3]), np.ascontiguousarray(Kp[3:, 3:])
    Kvt, Kva = np.ascontiguousarray(Kv[:3, :3]), np.ascontiguousarray(Kv[3:, 3:])
    # actual sticks and the internal part of the sensed wrench, (J_oᵀ)^# of (3.15)
    ps = np.zeros((n, 3))
    for i in range(n):
        ps[i] = Rs[i] @ p_local[i]
    F = np.zeros(3)
    Mo = np.zeros(3)
    for i in range(n):
        f = h_s[6 * i : 6 * i + 3]
        F += f
        Mo += h_s[6 * i + 3 : 6 * i + 6] - _cross(ps[i], f.copy())
    F /= n
    Mo /= n
    for i in range(n):
        # desired ee trajectory (spec §4.3)
        R_id = R_od @ R_oi[i]
        p_id = R_id @ p_local[i]
        chi_id = x_od[:3] - p_id
        v_id = v_od + _cross(p_id, w_od)
        a_id = a_od + _cross(_cross(w_od, p_id), w_od) + _cross(p_id, wd_od)
        # internal wrench h_I = h_s − (J_oᵀ)^# J_oᵀ h_s and its desired value
        hM_f = F
        hM_m = _cross(ps[i], F) + Mo
        pn = ps[i] / np.sqrt(ps[i] @ ps[i])
        dh = np.zeros(6)
        for k in range(3):
            h_Iid_out[6 * i + k] = f_Id * pn[k]
            h_Iid_out[6 * i + 3 + k] = 0.0
            dh[k] = sign * (h_s[6 * i + k] - hM_f[k] - f_Id * pn[k])
            dh[3 + k] = sign * (h_s[6 * i + 3 + k] - hM_m[k])
        # internal-force impedance (3.61)
        Lt = _L(R_id, R_r[i])
        dLt = _Ld(R_id, w_od, R_r[i], w_r[i])
        e = np.zeros(6)
        ed = np.zeros(6)
        e[:3] = chi_id - chi_r[i]
        e[3:] = _rot_error(R_r[i], R_id)
        ed[:3] = v_id - v_r[i]
        ed[3:] = Lt.T @ w_od - Lt @ w_r[i]
        edd = Dinv[i] @ (dh - Bm[i] @ ed - Sm[i] @ e)
        a_r = a_id - edd[:3]
        wd_r = np.linalg.solve(Lt, dLt.T @ w_od + Lt.T @ wd_od - dLt @ w_r[i] - edd[3:])
        # task-space inverse dynamics (3.42), (3.49)
        tw = Js[i] @ qds[i]
        L = _L(R_r[i], Rs[i])
        dL = _Ld(R_r[i], w_r[i], Rs[i], tw[3:].copy())
        e_p = chi_r[i] - chis[i]
        e_v = v_r[i] - tw[:3]
        xi = _rot_error(Rs[i], R_r[i])
        xid = L.T @ w_r[i] - L @ tw[3:]
        u = np.zeros(6)
        u[:3] = a_r + Kvt @ e_v + Kpt @ e_p
        u[3:] = np.linalg.solve(L, dL.T @ w_r[i] + L.T @ wd_r - dL @ tw[3:] + Kva @ xid + Kpa @ xi)
        tau_out[i] = (
            bs[i] + Js[i].T @ h_s[6 * i : 6 * i + 6] + Ms[i] @ np.linalg.solve(Js[i], u - Jdqds[i])
        )
        u_out[i] = u
        motion_err_out[6 * i : 6 * i + 3] = e_p
        motion_err_out[6 * i + 3 : 6 * i + 6] = xi
        imp_err_out[6 * i : 6 * i + 6] = e
        # advance the reference: semi-implicit Euler, rotation by the exponential map
        v_r[i] += dt * a_r
        chi_r[i] += dt * v_r[i]
        w_r[i] += dt * wd_r
        R_r[i] = _reortho(_exp(w_r[i] * dt) @ R_r[i])


@njit(cache=True)
def constrained_step(
    Ms, bs, Js, Jdqds, taus, qds, chis, Rs, chi_o, R_o, nu_o, p_local, R_oi, I_body, m_o, g,
    h_ext, alpha, h_out, qdd_out, nud_out, e_out,
):  # fmt: skip
    """Acceleration-level closed-chain solve of spec §7 (joint-space form, Baumgarte-stabilized).

    ``(J M⁻¹ Jᵀ + J_o M_o⁻¹ J_oᵀ) h = J M⁻¹(τ − b) + J̇q̇ − J̇_o ν_o − J_o M_o⁻¹ w_o + 2α ė + α² e``
    by Cholesky; then ``q̈ = M⁻¹(τ − b − Jᵀ h)``, ``ν̇_o = M_o⁻¹(J_oᵀ h + w_o)``; ``e_out`` gets the
    closure error e (spec §4.2). Returns the smallest Cholesky pivot of A (≤ 0: singular).
    """
    n = Ms.shape[0]
    m = 6 * n
    w = nu_o[3:].copy()
    Iw = R_o @ I_body @ R_o.T
    Mo_inv = np.zeros((6, 6))
    for k in range(3):
        Mo_inv[k, k] = 1.0 / m_o
    Mo_inv[3:, 3:] = np.linalg.inv(Iw)
    w_o = np.zeros(6)
    w_o[:3] = m_o * g - h_ext[:3]
    w_o[3:] = -_cross(w, Iw @ w) - h_ext[3:]
    Jo = np.zeros((m, 6))
    rhs = np.zeros(m)
    A = np.zeros((m, m))
    MinvJT = np.zeros((n, 6, 6))
    Minv_f = np.zeros((n, 6))
    for i in range(n):
        p = R_o @ (R_oi[i] @ p_local[i])
        Jo[6 * i : 6 * i + 6, :] = np.eye(6)
        Jo[6 * i : 6 * i + 3, 3:] = _skew(p)
        jd = _cross(_cross(w, p), w)
        Li = np.linalg.cholesky(Ms[i])
        X = np.linalg.solve(Li.T, np.linalg.solve(Li, Js[i].T))
        y = np.linalg.solve(Li.T, np.linalg.solve(Li, taus[i] - bs[i]))
        MinvJT[i] = X
        Minv_f[i] = y
        A[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] += Js[i] @ X
        tw = Js[i] @ qds[i]
        # closure error and its velocity counterpart
        ep = chis[i] + Rs[i] @ p_local[i] - chi_o
        eR = _rot_error(R_o @ R_oi[i], Rs[i])
        ev = tw.copy()
        ev[:3] -= nu_o[:3] + _cross(p, w)
        ev[3:] -= w
        for k in range(3):
            e_out[6 * i + k] = ep[k]
            e_out[6 * i + 3 + k] = eR[k]
        r = Js[i] @ y + Jdqds[i] + 2.0 * alpha * ev
        r[:3] -= jd
        for k in range(6):
            rhs[6 * i + k] += r[k] + alpha * alpha * e_out[6 * i + k]
    A += Jo @ Mo_inv @ Jo.T
    rhs -= Jo @ (Mo_inv @ w_o)
    A = 0.5 * (A + A.T)
    # Cholesky with pivot monitoring
    Lc = np.zeros((m, m))
    piv = np.inf
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= Lc[j, k] * Lc[j, k]
        piv = min(piv, s)
        if s <= 0.0:
            return s
        Lc[j, j] = np.sqrt(s)
        for i2 in range(j + 1, m):
            t = A[i2, j]
            for k in range(j):
                t -= Lc[i2, k] * Lc[j, k]
            Lc[i2, j] = t / Lc[j, j]
    y2 = np.linalg.solve(Lc, rhs)
    hh = np.linalg.solve(Lc.T, y2)
    h_out[:] = hh
    for i in range(n):
        qdd_out[i] = Minv_f[i] - MinvJT[i] @ hh[6 * i : 6 * i + 6]
    nud_out[:] = Mo_inv @ (Jo.T @ hh + w_o)
    return piv
