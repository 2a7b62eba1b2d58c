"""Compiled kinematics and smooth forces of a :class:`nsmb.spatial.SpatialModel` (numba).

* unit quaternions ``[w, x, y, z]``: rotation matrix, and the right update
  ``quat ← quat ⊗ Exp(dt Ω)`` with the body angular velocity ``Ω`` (exact on SO(3) for
  constant ``Ω`` over the sub-step);
* frame poses and geometric Jacobians ``[v_o; ω] = J u`` (world frame, thesis (3.1)) of every
  frame the model uses, from one forward-kinematics pass per chain
  (:func:`nsmb.robots.kernels.serial_fk`);
* the smooth part of the dynamics ``M(q) u̇ = h(q, u) + τ``: chain ``M`` and
  ``b = C u + g`` by :func:`nsmb.robots.kernels.serial_mass_bias` (CRBA + RNEA), joint
  friction (thesis Sec. 2.7), free-body Newton–Euler ``diag(m I, I_b)``,
  ``h = [m g; −Ω × I_b Ω]``, and the Kelvin–Voigt sphere–plane forces (3.119).

All kernels write into preallocated arrays (the per-run work of :mod:`nsmb.spatial.step`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from nsmb.model import INACTIVE_GAP
from nsmb.robots.friction import joint_friction_kernel
from nsmb.robots.kernels import (
    JOINT_WIDTH,
    PRISMATIC,
    joint_axis,
    serial_fk,
    serial_mass_bias,
)
from nsmb.spatial.model import FRAME_CHAIN, FRAME_WORLD


@njit(cache=True)
def quat_to_rot(q, o, R):
    """Rotation matrix of the unit quaternion ``q[o:o+4] = [w, x, y, z]`` into ``R`` (3×3)."""
    w = q[o]
    x = q[o + 1]
    y = q[o + 2]
    z = q[o + 3]
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[2, 1] = 2.0 * (y * z + w * x)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True)
def quat_step(q, o, w0, w1, w2, dt, out, oo):
    """``out[oo:oo+4] = q[o:o+4] ⊗ Exp(dt Ω)``, ``Ω`` in body axes; renormalized.

    ``Exp(φ) = [cos(|φ|/2), sin(|φ|/2) φ/|φ|]`` (series below 1e-8 rad), so a constant body
    rate is integrated exactly; ``out`` may alias ``q``.
    """
    p0 = dt * w0
    p1 = dt * w1
    p2 = dt * w2
    th = np.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
    if th < 1e-8:
        c = 1.0 - th * th / 8.0
        s = 0.5 - th * th / 48.0
    else:
        c = np.cos(0.5 * th)
        s = np.sin(0.5 * th) / th
    b0 = c
    b1 = s * p0
    b2 = s * p1
    b3 = s * p2
    a0 = q[o]
    a1 = q[o + 1]
    a2 = q[o + 2]
    a3 = q[o + 3]
    r0 = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
    r1 = a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2
    r2 = a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1
    r3 = a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0
    nn = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2 + r3 * r3)
    out[oo] = r0 / nn
    out[oo + 1] = r1 / nn
    out[oo + 2] = r2 / nn
    out[oo + 3] = r3 / nn


@njit(cache=True)
def advance(fl, q_from, u, dt, q_to):
    """Position update ``q_to = q_from ⊕ dt u``: joints and body positions linearly, body
    quaternions by :func:`quat_step` (``q_to`` may alias ``q_from``)."""
    nch = fl.ch_n.shape[0]
    for c in range(nch):
        qo = fl.ch_qo[c]
        uo = fl.ch_uo[c]
        for j in range(fl.ch_n[c]):
            q_to[qo + j] = q_from[qo + j] + dt * u[uo + j]
    for b in range(fl.bd_qo.shape[0]):
        qo = fl.bd_qo[b]
        uo = fl.bd_uo[b]
        for k in range(3):
            q_to[qo + k] = q_from[qo + k] + dt * u[uo + k]
        quat_step(q_from, qo + 3, u[uo + 3], u[uo + 4], u[uo + 5], dt, q_to, qo + 3)


@njit(cache=True)
def chain_fk(fl, q, Tbuf, qbuf):
    """Forward kinematics of every chain into ``Tbuf`` (Σ(n+1)·16,): chain ``c``'s frames
    ``(n+1, 4, 4)`` start at ``(ch_off[c] + c) * 16``."""
    for c in range(fl.ch_n.shape[0]):
        n = fl.ch_n[c]
        o = fl.ch_off[c]
        qo = fl.ch_qo[c]
        qc = qbuf[o:o + n]
        for j in range(n):
            qc[j] = q[qo + j]
        jt = fl.ch_joints[JOINT_WIDTH * o:JOINT_WIDTH * (o + n)].reshape(n, JOINT_WIDTH)
        T = Tbuf[16 * (o + c):16 * (o + c + n + 1)].reshape(n + 1, 4, 4)
        serial_fk(jt, fl.ch_base[c], qc, T)


@njit(cache=True)
def frames_at(fl, q, Tbuf, FP, FR, FJ, with_jac):
    """Pose ``(FP[f], FR[f])`` and, if ``with_jac``, Jacobian ``FJ[f]`` (6 × n_u, rows
    ``[v_o; ω]``, world) of every model frame; chain FK must already be in ``Tbuf``."""
    nf = fl.fr_kind.shape[0]
    Rb = np.empty((3, 3))
    for f in range(nf):
        kind = fl.fr_kind[f]
        lp = fl.fr_pos[f]
        lr = fl.fr_rot[f]
        if with_jac:
            for r in range(6):
                for j in range(FJ.shape[2]):
                    FJ[f, r, j] = 0.0
        if kind == FRAME_WORLD:
            for r in range(3):
                FP[f, r] = lp[r]
                for s in range(3):
                    FR[f, r, s] = lr[r, s]
        elif kind == FRAME_CHAIN:
            c = fl.fr_idx[f]
            n = fl.ch_n[c]
            o = fl.ch_off[c]
            T = Tbuf[16 * (o + c):16 * (o + c + n + 1)].reshape(n + 1, 4, 4)
            link = fl.fr_link[f]
            A = T[link + 1]
            for r in range(3):
                FP[f, r] = A[r, 3] + A[r, 0] * lp[0] + A[r, 1] * lp[1] + A[r, 2] * lp[2]
                for s in range(3):
                    FR[f, r, s] = A[r, 0] * lr[0, s] + A[r, 1] * lr[1, s] + A[r, 2] * lr[2, s]
            if with_jac:
                uo = fl.ch_uo[c]
                jt = fl.ch_joints[JOINT_WIDTH * o:JOINT_WIDTH * (o + n)].reshape(n, JOINT_WIDTH)
                for j in range(link + 1):
                    z0, z1, z2, o0, o1, o2 = joint_axis(jt, T, j)
                    if jt[j, 24] == PRISMATIC:
                        FJ[f, 0, uo + j] = z0
                        FJ[f, 1, uo + j] = z1
                        FJ[f, 2, uo + j] = z2
                        continue
                    d0 = FP[f, 0] - o0
                    d1 = FP[f, 1] - o1
                    d2 = FP[f, 2] - o2
                    FJ[f, 0, uo + j] = z1 * d2 - z2 * d1
                    FJ[f, 1, uo + j] = z2 * d0 - z0 * d2
                    FJ[f, 2, uo + j] = z0 * d1 - z1 * d0
                    FJ[f, 3, uo + j] = z0
                    FJ[f, 4, uo + j] = z1
                    FJ[f, 5, uo + j] = z2
        else:
            b = fl.fr_idx[f]
            qo = fl.bd_qo[b]
            quat_to_rot(q, qo + 3, Rb)
            for r in range(3):
                FP[f, r] = q[qo + r] + Rb[r, 0] * lp[0] + Rb[r, 1] * lp[1] + Rb[r, 2] * lp[2]
                for s in range(3):
                    FR[f, r, s] = Rb[r, 0] * lr[0, s] + Rb[r, 1] * lr[1, s] + Rb[r, 2] * lr[2, s]
            if with_jac:
                uo = fl.bd_uo[b]
                for r in range(3):
                    FJ[f, r, uo + r] = 1.0
                    # v_o = v + R(Ω × r) = v − R Λ(r) Ω ;  ω = R Ω
                    a0 = Rb[r, 2] * lp[1] - Rb[r, 1] * lp[2]
                    a1 = Rb[r, 0] * lp[2] - Rb[r, 2] * lp[0]
                    a2 = Rb[r, 1] * lp[0] - Rb[r, 0] * lp[1]
                    FJ[f, r, uo + 3] = a0
                    FJ[f, r, uo + 4] = a1
                    FJ[f, r, uo + 5] = a2
                    for s in range(3):
                        FJ[f, 3 + r, uo + 3 + s] = Rb[r, s]


@njit(cache=True)
def chain_dynamics(fl, q, u, qbuf, ubuf, Mbuf, bbuf, fbuf):
    """Per chain ``c``: ``M_c(q)`` into ``Mbuf`` (blocks of ``n_c²`` in chain order),
    ``b_c = C u + g`` and, with joint friction, ``τ_f(u)`` into ``bbuf`` / ``fbuf`` (offset
    ``ch_off[c]``): the chain part of :func:`smooth_dynamics`, which a compiled control law
    reads before the actuation enters ``h``."""
    g = fl.gravity
    moff = 0
    for c in range(fl.ch_n.shape[0]):
        n = fl.ch_n[c]
        o = fl.ch_off[c]
        qo = fl.ch_qo[c]
        uo = fl.ch_uo[c]
        qc = qbuf[o:o + n]
        uc = ubuf[o:o + n]
        for j in range(n):
            qc[j] = q[qo + j]
            uc[j] = u[uo + j]
        jt = fl.ch_joints[JOINT_WIDTH * o:JOINT_WIDTH * (o + n)].reshape(n, JOINT_WIDTH)
        links = fl.ch_links[13 * o:13 * (o + n)].reshape(n, 13)
        arm = fl.ch_arm[o:o + n]
        Mc = Mbuf[moff:moff + n * n].reshape(n, n)
        serial_mass_bias(jt, fl.ch_base[c], links, arm, g, qc, uc, Mc, bbuf[o:o + n])
        moff += n * n
        if fl.ch_fsm[c, 0] > 0.0:
            fr = fl.ch_fric[o:o + n]
            joint_friction_kernel(fr[:, 0].copy(), fr[:, 1].copy(), fr[:, 2].copy(),
                                  fl.ch_fsm[c, 1], fl.ch_fsm[c, 2] > 0.0, uc, fbuf[o:o + n])


@njit(cache=True)
def smooth_dynamics(fl, u, tau, FP, FJ, M, hv, kv_f, Mbuf, bbuf, fbuf):
    """``M(q)`` and ``h = τ − b(q, u) − τ_f(u) + h_body + h_KV`` (so ``M u̇ = h + W Λ``).

    Frames (with Jacobians) at ``q`` must be in ``FP``/``FJ`` and the chains' ``M_c``,
    ``b_c``, ``τ_f`` in ``Mbuf``/``bbuf``/``fbuf`` (:func:`chain_dynamics` at the same
    ``(q, u)``). ``kv_f`` gets each Kelvin–Voigt normal force on the sphere (N, ``>= 0``
    pressing; 0 when separated).
    """
    nu = M.shape[0]
    for i in range(nu):
        hv[i] = tau[i]
        for j in range(nu):
            M[i, j] = 0.0
    g = fl.gravity
    moff = 0
    for c in range(fl.ch_n.shape[0]):
        n, o, uo = fl.ch_n[c], fl.ch_off[c], fl.ch_uo[c]
        fric = fl.ch_fsm[c, 0] > 0.0
        for i in range(n):
            hv[uo + i] -= bbuf[o + i]
            if fric:
                hv[uo + i] -= fbuf[o + i]
            for j in range(n):
                M[uo + i, uo + j] = Mbuf[moff + n * i + j]
        moff += n * n
    for b in range(fl.bd_uo.shape[0]):
        uo = fl.bd_uo[b]
        m = fl.bd_mass[b]
        Ib = fl.bd_I[b]
        for k in range(3):
            M[uo + k, uo + k] = m
            hv[uo + k] += m * g[k]
            for s in range(3):
                M[uo + 3 + k, uo + 3 + s] = Ib[k, s]
        w0 = u[uo + 3]
        w1 = u[uo + 4]
        w2 = u[uo + 5]
        L0 = Ib[0, 0] * w0 + Ib[0, 1] * w1 + Ib[0, 2] * w2
        L1 = Ib[1, 0] * w0 + Ib[1, 1] * w1 + Ib[1, 2] * w2
        L2 = Ib[2, 0] * w0 + Ib[2, 1] * w1 + Ib[2, 2] * w2
        hv[uo + 3] -= w1 * L2 - w2 * L1
        hv[uo + 4] -= w2 * L0 - w0 * L2
        hv[uo + 5] -= w0 * L1 - w1 * L0
    for i in range(fl.kv_fr.shape[0]):
        f = fl.kv_fr[i]
        nrm = fl.kv_n[i]
        gap = -fl.kv_r[i]
        for r in range(3):
            gap += nrm[r] * (FP[f, r] - fl.kv_p0[i, r])
        force = 0.0
        if gap <= 0.0:
            gd = 0.0
            for j in range(nu):
                gd += (nrm[0] * FJ[f, 0, j] + nrm[1] * FJ[f, 1, j] + nrm[2] * FJ[f, 2, j]) * u[j]
            force = -fl.kv_k[i] * gap - fl.kv_d[i] * gd
            if fl.kv_clamp[i] != 0 and force < 0.0:
                force = 0.0
            for j in range(nu):
                hv[j] += force * (nrm[0] * FJ[f, 0, j] + nrm[1] * FJ[f, 1, j]
                                  + nrm[2] * FJ[f, 2, j])
        kv_f[i] = force


@njit(cache=True)
def weld_rows(fl, FP, FR, FJ, gB, WB, with_rows):
    """Position errors ``gB`` (6 per weld: ``o_b − o_a``, ``½ Σ c_a × c_b``) and, if
    ``with_rows``, the rows ``WB`` (6 per weld × n_u) ``= J_b − J_a``."""
    nu = FJ.shape[2]
    for w in range(fl.wd_a.shape[0]):
        a = fl.wd_a[w]
        b = fl.wd_b[w]
        for r in range(3):
            gB[6 * w + r] = FP[b, r] - FP[a, r]
        e0 = 0.0
        e1 = 0.0
        e2 = 0.0
        for k in range(3):
            x0 = FR[a, 0, k]
            x1 = FR[a, 1, k]
            x2 = FR[a, 2, k]
            y0 = FR[b, 0, k]
            y1 = FR[b, 1, k]
            y2 = FR[b, 2, k]
            e0 += 0.5 * (x1 * y2 - x2 * y1)
            e1 += 0.5 * (x2 * y0 - x0 * y2)
            e2 += 0.5 * (x0 * y1 - x1 * y0)
        gB[6 * w + 3] = e0
        gB[6 * w + 4] = e1
        gB[6 * w + 5] = e2
        if with_rows:
            for r in range(6):
                for j in range(nu):
                    WB[6 * w + r, j] = FJ[b, r, j] - FJ[a, r, j]


@njit(cache=True, inline="always")
def _tangent(n0, n1, n2):
    """``t_1 = (e × n)/|e × n|`` with ``e`` the axis least aligned with ``n``
    (:meth:`nsmb.spatial.model.PointContact.tangents`)."""
    a0, a1, a2 = abs(n0), abs(n1), abs(n2)
    if a0 <= a1 and a0 <= a2:  # e = x
        t0, t1, t2 = 0.0, -n2, n1
    elif a1 <= a2:  # e = y
        t0, t1, t2 = n2, 0.0, -n0
    else:  # e = z
        t0, t1, t2 = -n1, n0, 0.0
    nt = np.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    return t0 / nt, t1 / nt, t2 / nt


@njit(cache=True)
def contact_rows(fl, FP, FR, FJ, gaps, WN, WT1, WT2):
    """Gaps and rows ``[n; t_1; t_2]·(J_P − J_Q)`` of every sphere–plane point contact, with
    the contact point ``P = c − r n`` on the sphere (``v_P = v_c + ω × (−r n)``) and ``Q``
    the plane's material point at ``P``: fixed for a world plane (``J_Q = 0``), on the
    plane's frame ``p`` otherwise (``v_Q = v_p + ω_p × (P − o_p)``; ``n``, ``t_1``, ``t_2``
    and the plane's point rotated and moved with it)."""
    nu = FJ.shape[2]
    for i in range(fl.ct_fr.shape[0]):
        f = fl.ct_fr[i]
        pf = fl.ct_pf[i]
        n0, n1, n2 = fl.ct_n[i, 0], fl.ct_n[i, 1], fl.ct_n[i, 2]
        s0, s1, s2 = fl.ct_t1[i, 0], fl.ct_t1[i, 1], fl.ct_t1[i, 2]
        b0, b1, b2 = fl.ct_t2[i, 0], fl.ct_t2[i, 1], fl.ct_t2[i, 2]
        p0, p1, p2 = fl.ct_p0[i, 0], fl.ct_p0[i, 1], fl.ct_p0[i, 2]
        if pf >= 0 and fl.ct_pair[i] == 0:  # the plane's axes and point in the world
            R = FR[pf]
            n0, n1, n2 = (R[0, 0] * n0 + R[0, 1] * n1 + R[0, 2] * n2,
                          R[1, 0] * n0 + R[1, 1] * n1 + R[1, 2] * n2,
                          R[2, 0] * n0 + R[2, 1] * n1 + R[2, 2] * n2)
            s0, s1, s2 = (R[0, 0] * s0 + R[0, 1] * s1 + R[0, 2] * s2,
                          R[1, 0] * s0 + R[1, 1] * s1 + R[1, 2] * s2,
                          R[2, 0] * s0 + R[2, 1] * s1 + R[2, 2] * s2)
            b0, b1, b2 = (R[0, 0] * b0 + R[0, 1] * b1 + R[0, 2] * b2,
                          R[1, 0] * b0 + R[1, 1] * b1 + R[1, 2] * b2,
                          R[2, 0] * b0 + R[2, 1] * b1 + R[2, 2] * b2)
            p0, p1, p2 = (FP[pf, 0] + R[0, 0] * p0 + R[0, 1] * p1 + R[0, 2] * p2,
                          FP[pf, 1] + R[1, 0] * p0 + R[1, 1] * p1 + R[1, 2] * p2,
                          FP[pf, 2] + R[2, 0] * p0 + R[2, 1] * p1 + R[2, 2] * p2)
        r = fl.ct_r[i]
        pair = fl.ct_pair[i] == 1
        if pair:  # sphere–sphere: n from b's centre to a's, tangents from n
            x0 = FP[f, 0] - FP[pf, 0]
            x1 = FP[f, 1] - FP[pf, 1]
            x2 = FP[f, 2] - FP[pf, 2]
            dist = np.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
            if dist > 0.0:
                n0, n1, n2 = x0 / dist, x1 / dist, x2 / dist
            else:  # coincident centres: any direction is as good
                n0, n1, n2 = 0.0, 0.0, 1.0
            s0, s1, s2 = _tangent(n0, n1, n2)
            b0 = n1 * s2 - n2 * s1
            b1 = n2 * s0 - n0 * s2
            b2 = n0 * s1 - n1 * s0
            gap = dist - r - fl.ct_r2[i]
            p0, p1, p2 = (FP[pf, 0] + fl.ct_r2[i] * n0, FP[pf, 1] + fl.ct_r2[i] * n1,
                          FP[pf, 2] + fl.ct_r2[i] * n2)  # Q, b's contact point
        else:
            gap = -r
            gap += n0 * (FP[f, 0] - p0)
            gap += n1 * (FP[f, 1] - p1)
            gap += n2 * (FP[f, 2] - p2)
        fc = fl.ct_face[i]
        if fc[0] < np.inf or fc[1] < np.inf or fc[2] < np.inf:  # a bounded face
            c0, c1, c2 = FP[f, 0] - p0, FP[f, 1] - p1, FP[f, 2] - p2
            if pf >= 0:  # in the plane frame's axes: Rᵀ (c − p_0)
                R = FR[pf]
                c0, c1, c2 = (R[0, 0] * c0 + R[1, 0] * c1 + R[2, 0] * c2,
                              R[0, 1] * c0 + R[1, 1] * c1 + R[2, 1] * c2,
                              R[0, 2] * c0 + R[1, 2] * c1 + R[2, 2] * c2)
            if abs(c0) > fc[0] or abs(c1) > fc[1] or abs(c2) > fc[2]:
                gap = INACTIVE_GAP
        gaps[i] = gap
        d0 = -r * n0
        d1 = -r * n1
        d2 = -r * n2
        for j in range(nu):
            w0 = FJ[f, 3, j]
            w1 = FJ[f, 4, j]
            w2 = FJ[f, 5, j]
            v0 = FJ[f, 0, j] + w1 * d2 - w2 * d1
            v1 = FJ[f, 1, j] + w2 * d0 - w0 * d2
            v2 = FJ[f, 2, j] + w0 * d1 - w1 * d0
            if pf >= 0:  # minus the velocity of b's point: v_p + ω_p × (X − o_p)
                if pair:  # X = Q = c_b + r_b n
                    e0 = p0 - FP[pf, 0]
                    e1 = p1 - FP[pf, 1]
                    e2 = p2 - FP[pf, 2]
                else:  # X = the plane's material point under P
                    e0 = FP[f, 0] + d0 - FP[pf, 0]
                    e1 = FP[f, 1] + d1 - FP[pf, 1]
                    e2 = FP[f, 2] + d2 - FP[pf, 2]
                a0 = FJ[pf, 3, j]
                a1 = FJ[pf, 4, j]
                a2 = FJ[pf, 5, j]
                v0 -= FJ[pf, 0, j] + a1 * e2 - a2 * e1
                v1 -= FJ[pf, 1, j] + a2 * e0 - a0 * e2
                v2 -= FJ[pf, 2, j] + a0 * e1 - a1 * e0
            WN[i, j] = n0 * v0 + n1 * v1 + n2 * v2
            WT1[i, j] = s0 * v0 + s1 * v1 + s2 * v2
            WT2[i, j] = b0 * v0 + b1 * v1 + b2 * v2

