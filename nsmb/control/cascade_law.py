"""The cascade controller as a compiled law of the spatial engine's loop (no Python per step).

The engine (:func:`nsmb.engine.run_steps`) imports this kernel, as the planar engine
imports its laws' kernels from :mod:`nsmb.control` (:mod:`nsmb.actuation`); the fixed-grasp
study packs its data (:class:`nsmb.studies.fixed_grasp.engine_closure.CompiledCascade`).

:func:`cascade_law` does inside :func:`nsmb.engine.run_steps` what
:class:`nsmb.studies.fixed_grasp.engine_closure.EngineCascade` does with Python glue around
:class:`nsmb.control.cooperative.CascadeController`: the wrist-sensor filter on the previous
step's weld wrench (time constant 1 ms), the commanded task of the Sec. 3.4.1 scene
(:class:`~nsmb.studies.fixed_grasp.task.
FixedGraspTask`), the object impedance filter (3.124), the ZYX maps (3.113)–(3.117) and the
per-arm cascade :func:`nsmb.control.cascade_kernels.cascade_step` ((3.42), (3.49), (3.61)). The
arms' grasp-frame poses, Jacobians ``J_i``, ``M_i(q)`` and ``b_i(q, q̇)`` at ``(q_M, u_A)`` are
the engine's own (its frames and :func:`nsmb.spatial.kinematics.chain_dynamics` of the step),
so only ``J̇_i q̇_i`` is computed here. Its data are one :class:`CascadeLaw` (arrays, advanced
in place). The Python path stays as the readable twin; the tests run both and compare the
trajectories. (numba's cache does not follow callees across files: an edit of
:mod:`nsmb.control.cascade_kernels` or :mod:`nsmb.robots.kernels` needs an edit here and in
:mod:`nsmb.spatial.step`, or the cached loop keeps the old machine code.)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from nsmb.control.cascade_kernels import cascade_step
from nsmb.robots.kernels import serial_point_jdot_qdot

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
    """Twin of :meth:`nsmb.studies.fixed_grasp.task.FixedGraspTask.commanded` into ``x, xd,
    xdd``."""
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
    """``R = R_z(a) R_y(b) R_x(c)`` (ZYX Euler angles, this project's choice for (3.113)) into
    ``R``."""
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
    # T = [[0, −sa, ca cb], [0, ca, sa cb], [1, 0, −sb]] and its rate
    w[0] = -sa * phid[1] + ca * cb * phid[2]
    w[1] = ca * phid[1] + sa * cb * phid[2]
    w[2] = phid[0] - sb * phid[2]
    wd[0] = (-sa * phidd[1] + ca * cb * phidd[2] - ca * ad * phid[1]
             + (-sa * cb * ad - ca * sb * bd) * phid[2])
    wd[1] = (ca * phidd[1] + sa * cb * phidd[2] - sa * ad * phid[1]
             + (ca * cb * ad - sa * sb * bd) * phid[2])
    wd[2] = phidd[0] - sb * phidd[2] - cb * bd * phid[2]


class CascadeLaw(NamedTuple):
    """Data of :func:`cascade_law` for ``n`` arms of ``nj`` joints (all float64 unless said).

    Fixed: ``par = [h, β_f = h/τ_f, blowup, sign]``; ``ip = [record_every]`` (int64);
    ``fr``, ``uo``, ``boff``, ``moff`` (int64, ``(n,)``): each arm's grasp frame in the
    engine's frame list, its first velocity index, its offset in the engine's per-chain
    ``b``/``τ_f`` buffers and in its ``M_c`` buffer; the arms' packed chains for ``J̇ q̇``
    (``joints`` (n, nj, JOINT_WIDTH) of :mod:`nsmb.robots.kernels`, ``links``, ``base``,
    ``r_t`` the tool point in the last link);
    ``task`` (the §9.2 task packed as in :func:`commanded`) and the controller's gains
    (:class:`~nsmb.control.cooperative.CascadeController`: ``p_local``, ``R_oi``, ``Dinv``,
    ``Bm``, ``Sm``, ``Kp``, ``Kv``, ``D_o_inv``, ``B_o_diff``, ``S_o_diff``).
    State, advanced in place: ``x_od``, ``xd_od`` (object filter), ``chi_r``, ``R_r``, ``v_r``,
    ``w_r`` (the arms' references), ``h_s`` (wrist sensors). Scratch: the per-arm inputs of
    :func:`~nsmb.control.cascade_kernels.cascade_step` and its outputs, ``v6`` (6 × 6), ``m33``.
    Records every ``record_every`` steps (row ``k // record_every``): ``rec_hs``,
    ``rec_hIid``, ``rec_xoc``, ``rec_xdoc``, ``rec_xod``, ``rec_R1r``, ``rec_R1d``.
    ``out = [largest |weld wrench| of the last call, steps evaluated]``.
    """

    par: np.ndarray
    ip: np.ndarray
    fr: np.ndarray
    uo: np.ndarray
    boff: np.ndarray
    moff: np.ndarray
    joints: np.ndarray
    links: np.ndarray
    base: np.ndarray
    r_t: np.ndarray
    task: np.ndarray
    p_local: np.ndarray
    R_oi: np.ndarray
    Dinv: np.ndarray
    Bm: np.ndarray
    Sm: np.ndarray
    Kp: np.ndarray
    Kv: np.ndarray
    D_o_inv: np.ndarray
    B_o_diff: np.ndarray
    S_o_diff: np.ndarray
    x_od: np.ndarray
    xd_od: np.ndarray
    chi_r: np.ndarray
    R_r: np.ndarray
    v_r: np.ndarray
    w_r: np.ndarray
    h_s: np.ndarray
    chis: np.ndarray
    Rs: np.ndarray
    Js: np.ndarray
    Jdqds: np.ndarray
    Ms: np.ndarray
    bs: np.ndarray
    qds: np.ndarray
    qis: np.ndarray
    tau_a: np.ndarray
    u_a: np.ndarray
    h_Iid: np.ndarray
    m_err: np.ndarray
    i_err: np.ndarray
    v6: np.ndarray
    m33: np.ndarray
    rec_hs: np.ndarray
    rec_hIid: np.ndarray
    rec_xoc: np.ndarray
    rec_xdoc: np.ndarray
    rec_xod: np.ndarray
    rec_R1r: np.ndarray
    rec_R1d: np.ndarray
    out: np.ndarray


@njit(cache=True)
def cascade_law(k, t, qM, uA, LB, FP, FR, FJ, Mbuf, bbuf, tau, d):
    """One evaluation of the cascade at ``(t_M, q_M, u_A)`` for step ``k`` into ``tau``.

    ``LB`` is the previous step's weld impulses (6 per arm, on the object; ``h = Λ_B/h``),
    ``FP``/``FR``/``FJ`` the engine's frames at ``q_M`` and ``Mbuf``/``bbuf`` its chains' ``M_c``,
    ``b_c`` there; ``d`` a :class:`CascadeLaw`. Returns the largest |component| of the weld
    wrench fed to the sensors; above ``blowup`` (or non-finite) the run must stop and nothing
    else is done. Controller states are advanced in place.
    """
    h, beta, blowup, sign = d.par[0], d.par[1], d.par[2], d.par[3]
    n = d.joints.shape[0]
    nj = d.joints.shape[1]
    hs = d.h_s
    big = 0.0
    if k > 0:  # wrist sensors: τ_f ḣ_s = h − h_s on the previous step's mean weld wrench
        for r in range(6 * n):
            v = LB[r] / h
            if not abs(v) <= big:
                big = abs(v)
        d.out[0] = big
        if not big <= blowup:
            return big
        for r in range(6 * n):
            hs[r] += beta * (LB[r] / h - hs[r])
    # arms at (q_M, u_A): the engine's grasp frames, J_i, M_i, b_i; J̇_i q̇_i here
    for i in range(n):
        f = d.fr[i]
        uo = d.uo[i]
        qi = d.qis[i]
        for a in range(nj):
            qi[a] = qM[uo + a]
            d.qds[i, a] = uA[uo + a]
        for a in range(3):
            d.chis[i, a] = FP[f, a]
            for b in range(3):
                d.Rs[i, a, b] = FR[f, a, b]
        for r in range(6):
            for a in range(nj):
                d.Js[i, r, a] = FJ[f, r, uo + a]
        Mi = Mbuf[d.moff[i]:d.moff[i] + nj * nj].reshape(nj, nj)
        for a in range(nj):
            d.bs[i, a] = bbuf[d.boff[i] + a]
            for b in range(nj):
                d.Ms[i, a, b] = Mi[a, b]
        serial_point_jdot_qdot(d.joints[i], d.base[i], d.links[i], qi, d.qds[i], nj - 1,
                               d.r_t[i], d.Jdqds[i])
    # outer loop: object impedance filter (3.124), difference gains held constant
    x_oc, xd_oc, xdd_oc, xdd_od, dv, dx = d.v6[0], d.v6[1], d.v6[2], d.v6[3], d.v6[4], d.v6[5]
    commanded(d.task, t, x_oc, xd_oc, xdd_oc)
    for a in range(6):
        v = 0.0
        for b in range(6):
            v += d.B_o_diff[a, b] * (xd_oc[b] - d.xd_od[b]) + d.S_o_diff[a, b] * (x_oc[b]
                                                                                 - d.x_od[b])
        dv[a] = v
    for a in range(6):
        v = 0.0
        for b in range(6):
            v += d.D_o_inv[a, b] * dv[b]
        xdd_od[a] = xdd_oc[a] + v
    R_od = d.m33[0]
    euler_zyx(d.x_od[3], d.x_od[4], d.x_od[5], R_od)
    w_od, wd_od = dv[:3], dv[3:]
    zyx_rates(d.x_od[3:], d.xd_od[3:], xdd_od[3:], w_od, wd_od)
    for a in range(3):
        dx[a] = d.x_od[a]
        dx[3 + a] = d.xd_od[a]
    f_Id = d.task[10] * smoothstep5(t / d.task[11])[0]
    cascade_step(dx, w_od, xdd_od[:3], wd_od, R_od, d.p_local, d.R_oi, hs, f_Id, sign, d.Dinv,
                 d.Bm, d.Sm, d.chi_r, d.R_r, d.v_r, d.w_r, d.chis, d.Rs, d.Js, d.Jdqds, d.Ms,
                 d.bs, d.qds, d.Kp, d.Kv, h, d.tau_a, d.u_a, d.h_Iid, d.m_err, d.i_err)
    for i in range(n):
        for a in range(nj):
            tau[d.uo[i] + a] = d.tau_a[i, a]
    every = d.ip[0]
    j = k // every
    rec = k % every == 0 and j < d.rec_hs.shape[0]
    if rec:
        for r in range(6 * n):
            d.rec_hs[j, r] = hs[r]
            d.rec_hIid[j, r] = d.h_Iid[r]
        for a in range(6):
            d.rec_xoc[j, a] = x_oc[a]
            d.rec_xdoc[j, a] = xd_oc[a]
            d.rec_xod[j, a] = d.x_od[a]
    # advance the object filter (semi-implicit Euler, as CascadeController)
    for a in range(6):
        d.xd_od[a] += h * xdd_od[a]
        d.x_od[a] += h * d.xd_od[a]
    if rec:  # Lemma 3.5's W needs R_1d, R_1r (after the advance, as the Python twin)
        euler_zyx(d.x_od[3], d.x_od[4], d.x_od[5], R_od)
        for a in range(3):
            for b in range(3):
                d.rec_R1r[j, a, b] = d.R_r[0, a, b]
                d.rec_R1d[j, a, b] = (R_od[a, 0] * d.R_oi[0, 0, b] + R_od[a, 1] * d.R_oi[0, 1, b]
                                      + R_od[a, 2] * d.R_oi[0, 2, b])
    d.out[1] = k + 1
    return big
