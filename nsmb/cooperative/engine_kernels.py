"""Compiled cascade controller for the engine closure: one numba call per step.

:func:`engine_cascade_step` does in one compiled call what
:class:`nsmb.cooperative.engine_closure.EngineCascade` does with Python glue around
:class:`nsmb.control.cooperative.CascadeController`: the wrist-sensor filter on the previous
step's weld wrench (spec §7), the arm kinematics/dynamics at ``(q_M, u_A)``
(:mod:`nsmb.robots.kernels`), the commanded task of §9.2 (:class:`~nsmb.cooperative.task.
FixedGraspTask`), the object impedance filter (3.124), the ZYX maps (3.113)–(3.117) and the
per-arm cascade :func:`nsmb.control.cascade_kernels.cascade_step` ((3.42), (3.49), (3.61)). The
Python path stays as the readable twin; the tests run both and compare the trajectories.
(numba's cache does not follow callees across files: an edit of
:mod:`nsmb.control.cascade_kernels` or :mod:`nsmb.robots.kernels` needs an edit here too, or the
cached :func:`engine_cascade_step` keeps the old machine code.)
"""

from __future__ import annotations

import numpy as np
from numba import njit

from nsmb.control.cascade_kernels import cascade_step
from nsmb.robots.kernels import (
    serial_fk,
    serial_mass_bias,
    serial_point_jacobian,
    serial_point_jdot_qdot,
)

# FixedGraspTask packed as TASK = [z0x, z0y, z0z, z1, v1, theta1, t_free, x_env_z, s_env,
#                                  f_contact, f_squeeze, t_squeeze]


@njit(cache=True)
def smoothstep5(s):
    """σ5(s) = 10s³ − 15s⁴ + 6s⁵ on [0, 1] (clamped) and its first two derivatives."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4,
            60 * s - 180 * s**2 + 120 * s**3)


@njit(cache=True)
def commanded(task, t, x, xd, xdd):
    """Twin of :meth:`nsmb.cooperative.task.FixedGraspTask.commanded` into ``x, xd, xdd``."""
    for i in range(6):
        x[i] = 0.0
        xd[i] = 0.0
        xdd[i] = 0.0
    x[0] = task[0]
    x[1] = task[1]
    x[2] = task[2]
    T = task[6]
    if t < T:
        s = max(t, 0.0) / T
        z0, z1, v1 = task[2], task[3], task[4]
        h00, h01, h11 = 2 * s**3 - 3 * s**2 + 1, -2 * s**3 + 3 * s**2, s**3 - s**2
        d00, d01, d11 = 6 * s**2 - 6 * s, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
        e00, e01, e11 = 12 * s - 6, -12 * s + 6, 6 * s - 2
        x[2] = h00 * z0 + h01 * z1 + h11 * T * v1
        xd[2] = (d00 * z0 + d01 * z1 + d11 * T * v1) / T
        xdd[2] = (e00 * z0 + e01 * z1 + e11 * T * v1) / T**2
        sig, dsig, ddsig = smoothstep5(s)
        x[4] = task[5] * sig
        xd[4] = task[5] * dsig / T
        xdd[4] = task[5] * ddsig / T**2
    else:
        x[2] = task[7] - task[9] / task[8]
        x[4] = task[5]


@njit(cache=True)
def euler_zyx(a, b, c, R):
    """``R = R_z(a) R_y(b) R_x(c)`` (spec §2) into ``R``."""
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    R[0, 0] = ca * cb
    R[0, 1] = ca * sb * sc - sa * cc
    R[0, 2] = ca * sb * cc + sa * sc
    R[1, 0] = sa * cb
    R[1, 1] = sa * sb * sc + ca * cc
    R[1, 2] = sa * sb * cc - ca * sc
    R[2, 0] = -sb
    R[2, 1] = cb * sc
    R[2, 2] = cb * cc


@njit(cache=True)
def zyx_rates(phi, phid, phidd, w, wd):
    """``ω = T(φ) φ̇``, ``ω̇ = T φ̈ + Ṫ φ̇`` (3.113)–(3.117) for ZYX angles."""
    a, b = phi[0], phi[1]
    ad, bd = phid[0], phid[1]
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    T = np.array([[0.0, -sa, ca * cb], [0.0, ca, sa * cb], [1.0, 0.0, -sb]])
    Td = np.array([[0.0, -ca * ad, -sa * cb * ad - ca * sb * bd],
                   [0.0, -sa * ad, ca * cb * ad - sa * sb * bd],
                   [0.0, 0.0, -cb * bd]])
    for i in range(3):
        v = 0.0
        vd = 0.0
        for j in range(3):
            v += T[i, j] * phid[j]
            vd += T[i, j] * phidd[j] + Td[i, j] * phid[j]
        w[i] = v
        wd[i] = vd


@njit(cache=True)
def engine_cascade_step(
    k, t, h, qM, uA, LB, hs, beta, blowup, sign,
    dh, links, arm, base, tool, mod, gravity, T_buf,
    task, p_local, R_oi, Dinv, Bm, Sm, Kp, Kv, D_o_inv, B_o_diff, S_o_diff,
    x_od, xd_od, chi_r, R_r, v_r, w_r,
    chis, Rs, Js, Jdqds, Ms, bs, qds, tau_a, u_a, h_Iid, m_err, i_err, tau,
    rec_every, REC_hs, REC_hIid, REC_xoc, REC_xdoc, REC_xod, REC_R1r, REC_R1d,
):  # fmt: skip
    """One controller evaluation at ``(t_M, q_M, u_A)`` for n arms; returns the largest
    |component| of the weld wrench fed to the sensors (> ``blowup`` or non-finite: the run
    must stop; nothing else is done then). Controller states are advanced in place."""
    n = dh.shape[0]
    nj = dh.shape[1]
    big = 0.0
    if k > 0:  # wrist sensors: τ_f ḣ_s = h − h_s on the previous step's mean weld wrench
        for r in range(6 * n):
            v = LB[r] / h
            if not abs(v) <= big:
                big = abs(v)
        if not big <= blowup:
            return big
        for r in range(6 * n):
            hs[r] += beta * (LB[r] / h - hs[r])
    # arms at (q_M, u_A): grasp frame, J, J̇q̇, M, b (as nsmb.cooperative.arm_adapters)
    r_t = np.empty(3)
    for i in range(n):
        qi = qM[nj * i:nj * (i + 1)].copy()
        ui = uA[nj * i:nj * (i + 1)].copy()
        T = T_buf[i]
        serial_fk(dh[i], mod[i] != 0, base[i], qi, T)
        Te = T[nj] @ tool[i]
        for a in range(3):
            chis[i, a] = Te[a, 3]
            r_t[a] = tool[i, a, 3]
            for b in range(3):
                Rs[i, a, b] = Te[a, b]
        serial_point_jacobian(dh[i], mod[i] != 0, base[i], qi, nj - 1, r_t, Js[i])
        serial_point_jdot_qdot(dh[i], mod[i] != 0, base[i], links[i], qi, ui, nj - 1, r_t,
                               Jdqds[i])
        serial_mass_bias(dh[i], mod[i] != 0, base[i], links[i], arm[i], gravity, qi, ui, Ms[i],
                         bs[i])
        for a in range(nj):
            qds[i, a] = ui[a]
    # outer loop: object impedance filter (3.124), difference gains held constant
    x_oc = np.empty(6)
    xd_oc = np.empty(6)
    xdd_oc = np.empty(6)
    commanded(task, t, x_oc, xd_oc, xdd_oc)
    xdd_od = xdd_oc + D_o_inv @ (B_o_diff @ (xd_oc - xd_od) + S_o_diff @ (x_oc - x_od))
    R_od = np.empty((3, 3))
    euler_zyx(x_od[3], x_od[4], x_od[5], R_od)
    w_od = np.empty(3)
    wd_od = np.empty(3)
    zyx_rates(x_od[3:], xd_od[3:], xdd_od[3:], w_od, wd_od)
    xv = np.empty(6)
    for a in range(3):
        xv[a] = x_od[a]
        xv[3 + a] = xd_od[a]
    f_Id = task[10] * smoothstep5(t / task[11])[0]
    cascade_step(xv, w_od, xdd_od[:3].copy(), wd_od, R_od, p_local, R_oi, hs, f_Id, sign, Dinv,
                 Bm, Sm, chi_r, R_r, v_r, w_r, chis, Rs, Js, Jdqds, Ms, bs, qds, Kp, Kv, h,
                 tau_a, u_a, h_Iid, m_err, i_err)
    for i in range(n):
        for a in range(nj):
            tau[nj * i + a] = tau_a[i, a]
    j = k // rec_every
    rec = k % rec_every == 0 and j < REC_hs.shape[0]
    if rec:
        for r in range(6 * n):
            REC_hs[j, r] = hs[r]
            REC_hIid[j, r] = h_Iid[r]
        for a in range(6):
            REC_xoc[j, a] = x_oc[a]
            REC_xdoc[j, a] = xd_oc[a]
            REC_xod[j, a] = x_od[a]
    # advance the object filter (semi-implicit Euler, as CascadeController)
    for a in range(6):
        xd_od[a] += h * xdd_od[a]
        x_od[a] += h * xd_od[a]
    if rec:  # Lemma 3.5's W needs R_1d, R_1r (after the advance, as the Python twin)
        euler_zyx(x_od[3], x_od[4], x_od[5], R_od)
        R1d = R_od @ R_oi[0]
        for a in range(3):
            for b in range(3):
                REC_R1r[j, a, b] = R_r[0, a, b]
                REC_R1d[j, a, b] = R1d[a, b]
    return big
