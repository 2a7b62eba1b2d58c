"""Numba kernel of the closed chain's acceleration-level dynamics (thesis (3.1)–(3.20)).

:func:`constrained_step` solves the arms + object dynamics with the grasp constraints for one
step; the plain-numpy twin is :func:`nsmb.studies.fixed_grasp.closed_chain.constrained_numpy`
and the tests compare the two. The cascade controller's kernel is
:func:`nsmb.control.cascade_kernels.cascade_step`.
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
def constrained_step(
    Ms, bs, Js, Jdqds, taus, qds, chis, Rs, chi_o, R_o, nu_o, p_local, R_oi, I_body, m_o, g,
    h_ext, alpha, h_out, qdd_out, nud_out, e_out,
):  # fmt: skip
    """Acceleration-level closed-chain solve (joint-space form, Baumgarte-stabilized).

    ``(J M⁻¹ Jᵀ + J_o M_o⁻¹ J_oᵀ) h = J M⁻¹(τ − b) + J̇q̇ − J̇_o ν_o − J_o M_o⁻¹ w_o + 2α ė + α² e``
    by Cholesky; then ``q̈ = M⁻¹(τ − b − Jᵀ h)``, ``ν̇_o = M_o⁻¹(J_oᵀ h + w_o)``; ``e_out`` gets the
    closure error e (end-effector pose minus object-implied pose). Returns the smallest Cholesky
    pivot of A (≤ 0: singular).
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
