"""Numba kernels for spatial serial chains of revolute and prismatic joints (thesis (2.14),
(2.15), (2.32)).

Everything is computed in the world frame (the frame the chain's ``base`` transform maps
into). Model data are packed into a few arrays (built by :class:`nsmb.robots.SerialChain`):

* ``joints`` (n, :data:`JOINT_WIDTH`): one row per joint ``i`` describing, in
  canonical form, how link ``i``'s frame ``U_i`` follows from its parent's ``U_{i-1}``
  (``U_{-1}`` = the base frame)::

      U_i = U_{i-1} · X_i · M(q_i + offset_i) · F_i

  ``X_i`` (columns ``0:12``, a 3 x 4 row-major rigid transform) places the joint frame in
  the parent link's frame; ``M`` is a rotation about (revolute) or a translation along
  (prismatic) that joint frame's ``z`` axis; ``F_i`` (columns ``12:24``) places link
  ``i``'s frame in the joint's moving frame. A joint about/along an arbitrary unit axis
  ``a`` is brought to this form by ``X_i ← X_i R_a``, ``F_i ← R_aᵀ F_i`` with ``R_a ẑ = a``
  (:func:`nsmb.robots.serial.pack_joints`). Column ``24`` is the type (:data:`REVOLUTE`
  or :data:`PRISMATIC`), ``25`` the offset, ``26``/``27`` flag ``X_i``/``F_i`` = identity
  (the products are skipped; standard DH has ``X_i = 1``, modified DH ``F_i = 1``, so both
  need one 4 x 4 product per joint). Columns ``28:35`` give the joint axis for the Jacobians:
  ``28`` the frame it is expressed in (``0`` = the parent link's ``U_{i-1}``, ``1`` = the
  link's own ``U_i``; a prismatic joint's point must be fixed in ``U_i``), ``29:32`` the
  unit axis and ``32:35`` a point on it, both in that frame; ``35`` flags the common case
  "that frame's ``z`` axis through its origin" (read directly, no products).
* ``links`` (n, 13): ``[m, c_x, c_y, c_z, I_xx, I_xy, I_xz, I_yx, ..., I_zz]`` — mass, centre
  of mass in the link frame, centroidal inertia tensor in the link frame (row-major).
* ``armature`` (n,): rotor inertia reflected to the joint (``J_m G^2``), added to ``M``'s
  diagonal and to ``tau`` as ``armature * qdd`` (Corke's convention).
* ``base`` (4, 4), ``gravity`` (3,).

Frames are numbered ``0..n`` (``0`` = base); links and joints are numbered ``0..n-1`` in
the code (link ``k`` is attached to frame ``k + 1``). The kernels allocate only small
scratch arrays inside compiled code.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Width of a packed joint row (see the module docstring).
JOINT_WIDTH = 36
#: Joint type codes of column 24.
REVOLUTE = 0.0
PRISMATIC = 1.0


@njit(cache=True)
def _joint_transform(joints, i, th, A):
    """``A = X · M(th) · F`` (3 x 4 of a 4 x 4 rigid transform) for packed joint row ``i``."""
    c = np.cos(th)
    s = np.sin(th)
    revolute = joints[i, 24] == REVOLUTE
    if joints[i, 26] != 0.0:
        # X = 1: A = M F, by rows of F (rows 0, 1 mix for a rotation; row 2 moves for a slide)
        if revolute:
            for col in range(4):
                f0 = joints[i, 12 + col]
                f1 = joints[i, 16 + col]
                A[0, col] = c * f0 - s * f1
                A[1, col] = s * f0 + c * f1
                A[2, col] = joints[i, 20 + col]
        else:
            for col in range(4):
                A[0, col] = joints[i, 12 + col]
                A[1, col] = joints[i, 16 + col]
                A[2, col] = joints[i, 20 + col]
            A[2, 3] += th
    elif joints[i, 27] != 0.0:
        # F = 1: A = X M, by columns of X
        if revolute:
            for r in range(3):
                x0 = joints[i, 4 * r]
                x1 = joints[i, 4 * r + 1]
                A[r, 0] = c * x0 + s * x1
                A[r, 1] = -s * x0 + c * x1
                A[r, 2] = joints[i, 4 * r + 2]
                A[r, 3] = joints[i, 4 * r + 3]
        else:
            for r in range(3):
                A[r, 0] = joints[i, 4 * r]
                A[r, 1] = joints[i, 4 * r + 1]
                A[r, 2] = joints[i, 4 * r + 2]
                A[r, 3] = joints[i, 4 * r + 3] + joints[i, 4 * r + 2] * th
    else:
        B = np.empty((3, 4))
        for col in range(4):
            f0 = joints[i, 12 + col]
            f1 = joints[i, 16 + col]
            if revolute:
                B[0, col] = c * f0 - s * f1
                B[1, col] = s * f0 + c * f1
            else:
                B[0, col] = f0
                B[1, col] = f1
            B[2, col] = joints[i, 20 + col]
        if not revolute:
            B[2, 3] += th
        for r in range(3):
            for col in range(4):
                A[r, col] = (joints[i, 4 * r] * B[0, col] + joints[i, 4 * r + 1] * B[1, col]
                             + joints[i, 4 * r + 2] * B[2, col])
            A[r, 3] += joints[i, 4 * r + 3]


@njit(cache=True)
def serial_fk(joints, base, q, out_T):
    """All link frames ``out_T`` (n + 1, 4, 4) in the world; ``out_T[0] = base``."""
    n = joints.shape[0]
    out_T[0, :, :] = base
    A = np.zeros((4, 4))
    A[3, 3] = 1.0
    for i in range(n):
        _joint_transform(joints, i, q[i] + joints[i, 25], A)
        P = out_T[i]
        for r in range(3):
            for c in range(4):
                s = 0.0
                for k in range(4):
                    s += P[r, k] * A[k, c]
                out_T[i + 1, r, c] = s
        out_T[i + 1, 3, 0] = 0.0
        out_T[i + 1, 3, 1] = 0.0
        out_T[i + 1, 3, 2] = 0.0
        out_T[i + 1, 3, 3] = 1.0


@njit(cache=True)
def joint_axis(joints, T, i):
    """World axis ``(z0, z1, z2)`` and a point ``(o0, o1, o2)`` on joint ``i``'s axis.

    ``T`` are the chain's frames (:func:`serial_fk`); the point is fixed in link ``i`` (for a
    revolute joint also in its parent). Returns the six floats (no allocation).
    """
    f = i + 1 if joints[i, 28] != 0.0 else i
    R = T[f]
    if joints[i, 35] != 0.0:
        return R[0, 2], R[1, 2], R[2, 2], R[0, 3], R[1, 3], R[2, 3]
    a0 = joints[i, 29]
    a1 = joints[i, 30]
    a2 = joints[i, 31]
    p0 = joints[i, 32]
    p1 = joints[i, 33]
    p2 = joints[i, 34]
    z0 = R[0, 0] * a0 + R[0, 1] * a1 + R[0, 2] * a2
    z1 = R[1, 0] * a0 + R[1, 1] * a1 + R[1, 2] * a2
    z2 = R[2, 0] * a0 + R[2, 1] * a1 + R[2, 2] * a2
    o0 = R[0, 3] + R[0, 0] * p0 + R[0, 1] * p1 + R[0, 2] * p2
    o1 = R[1, 3] + R[1, 0] * p0 + R[1, 1] * p1 + R[1, 2] * p2
    o2 = R[2, 3] + R[2, 0] * p0 + R[2, 1] * p1 + R[2, 2] * p2
    return z0, z1, z2, o0, o1, o2


@njit(cache=True)
def _geometry(joints, base, links, q, T, z, o, c, Iw):
    """Frames, joint axes ``z`` and axis points ``o``, world CoMs ``c`` and inertias ``Iw``."""
    n = joints.shape[0]
    serial_fk(joints, base, q, T)
    for i in range(n):
        if joints[i, 35] != 0.0:  # the z axis of frame f through its origin
            f = i + 1 if joints[i, 28] != 0.0 else i
            for r in range(3):
                z[i, r] = T[f, r, 2]
                o[i, r] = T[f, r, 3]
        else:
            z[i, 0], z[i, 1], z[i, 2], o[i, 0], o[i, 1], o[i, 2] = joint_axis(joints, T, i)
        R = T[i + 1]
        for r in range(3):
            c[i, r] = (R[r, 3] + R[r, 0] * links[i, 1] + R[r, 1] * links[i, 2]
                       + R[r, 2] * links[i, 3])
        # Iw = (R I) R^T
        for r in range(3):
            a0 = R[r, 0] * links[i, 4] + R[r, 1] * links[i, 7] + R[r, 2] * links[i, 10]
            a1 = R[r, 0] * links[i, 5] + R[r, 1] * links[i, 8] + R[r, 2] * links[i, 11]
            a2 = R[r, 0] * links[i, 6] + R[r, 1] * links[i, 9] + R[r, 2] * links[i, 12]
            for s in range(3):
                Iw[i, r, s] = a0 * R[s, 0] + a1 * R[s, 1] + a2 * R[s, 2]


@njit(cache=True)
def _kinematics(joints, base, links, q):
    """:func:`_geometry` into new arrays: ``(T, z, o, c, Iw)`` (the pass every dynamics
    kernel starts with)."""
    n = joints.shape[0]
    T = np.empty((n + 1, 4, 4))
    z = np.empty((n, 3))
    o = np.empty((n, 3))
    c = np.empty((n, 3))
    Iw = np.empty((n, 3, 3))
    _geometry(joints, base, links, q, T, z, o, c, Iw)
    return T, z, o, c, Iw


@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def _forward_pass(n_links, joints, z, o, qd, qdd, w, wd, ao):
    """Angular velocity/acceleration of each link and acceleration of its axis point o_i."""
    w0 = 0.0
    w1 = 0.0
    w2 = 0.0
    wd0 = 0.0
    wd1 = 0.0
    wd2 = 0.0
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    for i in range(n_links):
        if i > 0:
            # the point of link i-1 at o_i: a = a_o(i-1) + wd x r + w x (w x r)
            r0 = o[i, 0] - o[i - 1, 0]
            r1 = o[i, 1] - o[i - 1, 1]
            r2 = o[i, 2] - o[i - 1, 2]
            t0, t1, t2 = _cross(wd0, wd1, wd2, r0, r1, r2)
            u0, u1, u2 = _cross(w0, w1, w2, r0, r1, r2)
            v0, v1, v2 = _cross(w0, w1, w2, u0, u1, u2)
            a0 += t0 + v0
            a1 += t1 + v1
            a2 += t2 + v2
        zq0 = z[i, 0] * qd[i]
        zq1 = z[i, 1] * qd[i]
        zq2 = z[i, 2] * qd[i]
        if joints[i, 24] == REVOLUTE:
            x0, x1, x2 = _cross(w0, w1, w2, zq0, zq1, zq2)
            wd0 += z[i, 0] * qdd[i] + x0
            wd1 += z[i, 1] * qdd[i] + x1
            wd2 += z[i, 2] * qdd[i] + x2
            w0 += zq0
            w1 += zq1
            w2 += zq2
        else:
            # o_i slides along z in link i-1: relative + Coriolis acceleration
            x0, x1, x2 = _cross(w0, w1, w2, zq0, zq1, zq2)
            a0 += z[i, 0] * qdd[i] + 2.0 * x0
            a1 += z[i, 1] * qdd[i] + 2.0 * x1
            a2 += z[i, 2] * qdd[i] + 2.0 * x2
        w[i, 0] = w0
        w[i, 1] = w1
        w[i, 2] = w2
        wd[i, 0] = wd0
        wd[i, 1] = wd1
        wd[i, 2] = wd2
        ao[i, 0] = a0
        ao[i, 1] = a1
        ao[i, 2] = a2


@njit(cache=True)
def _rnea_geom(joints, z, o, c, Iw, links, armature, gravity, qd, qdd, out_tau):
    """Recursive Newton–Euler on precomputed geometry (world frame, moments about o_i)."""
    n = z.shape[0]
    w = np.empty((n, 3))
    wd = np.empty((n, 3))
    ao = np.empty((n, 3))
    _forward_pass(n, joints, z, o, qd, qdd, w, wd, ao)
    F0 = 0.0
    F1 = 0.0
    F2 = 0.0
    N0 = 0.0
    N1 = 0.0
    N2 = 0.0
    for i in range(n - 1, -1, -1):
        m = links[i, 0]
        # moment of the outboard force about o_i: N += (o_{i+1} - o_i) x F_{i+1}
        if i < n - 1:
            r0 = o[i + 1, 0] - o[i, 0]
            r1 = o[i + 1, 1] - o[i, 1]
            r2 = o[i + 1, 2] - o[i, 2]
            t0, t1, t2 = _cross(r0, r1, r2, F0, F1, F2)
            N0 += t0
            N1 += t1
            N2 += t2
        # CoM acceleration
        r0 = c[i, 0] - o[i, 0]
        r1 = c[i, 1] - o[i, 1]
        r2 = c[i, 2] - o[i, 2]
        t0, t1, t2 = _cross(wd[i, 0], wd[i, 1], wd[i, 2], r0, r1, r2)
        u0, u1, u2 = _cross(w[i, 0], w[i, 1], w[i, 2], r0, r1, r2)
        v0, v1, v2 = _cross(w[i, 0], w[i, 1], w[i, 2], u0, u1, u2)
        f0 = m * (ao[i, 0] + t0 + v0 - gravity[0])
        f1 = m * (ao[i, 1] + t1 + v1 - gravity[1])
        f2 = m * (ao[i, 2] + t2 + v2 - gravity[2])
        F0 += f0
        F1 += f1
        F2 += f2
        t0, t1, t2 = _cross(r0, r1, r2, f0, f1, f2)
        # Euler: Iw wd + w x (Iw w)
        I = Iw[i]
        e0 = I[0, 0] * wd[i, 0] + I[0, 1] * wd[i, 1] + I[0, 2] * wd[i, 2]
        e1 = I[1, 0] * wd[i, 0] + I[1, 1] * wd[i, 1] + I[1, 2] * wd[i, 2]
        e2 = I[2, 0] * wd[i, 0] + I[2, 1] * wd[i, 1] + I[2, 2] * wd[i, 2]
        h0 = I[0, 0] * w[i, 0] + I[0, 1] * w[i, 1] + I[0, 2] * w[i, 2]
        h1 = I[1, 0] * w[i, 0] + I[1, 1] * w[i, 1] + I[1, 2] * w[i, 2]
        h2 = I[2, 0] * w[i, 0] + I[2, 1] * w[i, 1] + I[2, 2] * w[i, 2]
        g0, g1, g2 = _cross(w[i, 0], w[i, 1], w[i, 2], h0, h1, h2)
        N0 += t0 + e0 + g0
        N1 += t1 + e1 + g1
        N2 += t2 + e2 + g2
        if joints[i, 24] == REVOLUTE:
            out_tau[i] = z[i, 0] * N0 + z[i, 1] * N1 + z[i, 2] * N2 + armature[i] * qdd[i]
        else:
            out_tau[i] = z[i, 0] * F0 + z[i, 1] * F1 + z[i, 2] * F2 + armature[i] * qdd[i]


@njit(cache=True)
def _crba_geom(joints, z, o, c, Iw, links, armature, out_M):
    """Composite-rigid-body mass matrix, spatial inertias about the world origin."""
    n = z.shape[0]
    IC = np.zeros((6, 6))
    S = np.empty((n, 6))
    for i in range(n):
        if joints[i, 24] == REVOLUTE:
            S[i, 0] = z[i, 0]
            S[i, 1] = z[i, 1]
            S[i, 2] = z[i, 2]
            # linear part at the origin: o x z
            x0, x1, x2 = _cross(o[i, 0], o[i, 1], o[i, 2], z[i, 0], z[i, 1], z[i, 2])
            S[i, 3] = x0
            S[i, 4] = x1
            S[i, 5] = x2
        else:
            S[i, 0] = 0.0
            S[i, 1] = 0.0
            S[i, 2] = 0.0
            S[i, 3] = z[i, 0]
            S[i, 4] = z[i, 1]
            S[i, 5] = z[i, 2]
    F = np.empty(6)
    for j in range(n - 1, -1, -1):
        m = links[j, 0]
        cx = c[j, 0]
        cy = c[j, 1]
        cz = c[j, 2]
        # rotational block about the origin: Iw + m (|c|^2 1 - c c^T)
        cc = cx * cx + cy * cy + cz * cz
        for r in range(3):
            for s in range(3):
                IC[r, s] += Iw[j, r, s] - m * c[j, r] * c[j, s]
            IC[r, r] += m * cc
        # coupling m S(c) (top-right) and m S(c)^T (bottom-left); mass block m 1
        IC[0, 4] += -m * cz
        IC[0, 5] += m * cy
        IC[1, 3] += m * cz
        IC[1, 5] += -m * cx
        IC[2, 3] += -m * cy
        IC[2, 4] += m * cx
        IC[4, 0] += -m * cz
        IC[5, 0] += m * cy
        IC[3, 1] += m * cz
        IC[5, 1] += -m * cx
        IC[3, 2] += -m * cy
        IC[4, 2] += m * cx
        IC[3, 3] += m
        IC[4, 4] += m
        IC[5, 5] += m
        for r in range(6):
            acc = 0.0
            for s in range(6):
                acc += IC[r, s] * S[j, s]
            F[r] = acc
        for i in range(j + 1):
            acc = 0.0
            for r in range(6):
                acc += S[i, r] * F[r]
            out_M[i, j] = acc
            out_M[j, i] = acc
        out_M[j, j] += armature[j]


@njit(cache=True)
def serial_rnea(joints, base, links, armature, gravity, q, qd, qdd, out_tau):
    """Inverse dynamics ``tau = M qdd + C qd + g`` (RNEA; friction excluded)."""
    T, z, o, c, Iw = _kinematics(joints, base, links, q)
    _rnea_geom(joints, z, o, c, Iw, links, armature, gravity, qd, qdd, out_tau)


@njit(cache=True)
def serial_crba(joints, base, links, armature, q, out_M):
    """Mass matrix ``M(q)`` by the composite-rigid-body algorithm (armature included)."""
    T, z, o, c, Iw = _kinematics(joints, base, links, q)
    _crba_geom(joints, z, o, c, Iw, links, armature, out_M)


@njit(cache=True)
def serial_mass_bias(joints, base, links, armature, gravity, q, qd, out_M, out_b):
    """``M(q)`` and ``b = C(q, qd) qd + g(q)`` sharing one kinematics pass (engine hot path)."""
    n = joints.shape[0]
    T, z, o, c, Iw = _kinematics(joints, base, links, q)
    zero = np.zeros(n)
    _crba_geom(joints, z, o, c, Iw, links, armature, out_M)
    _rnea_geom(joints, z, o, c, Iw, links, armature, gravity, qd, zero, out_b)


@njit(cache=True)
def _point_world(T, link, r_local, p):
    R = T[link + 1]
    for r in range(3):
        p[r] = R[r, 3] + R[r, 0] * r_local[0] + R[r, 1] * r_local[1] + R[r, 2] * r_local[2]


@njit(cache=True)
def serial_point_jacobian(joints, base, q, link, r_local, out_J):
    """Geometric Jacobian (6 x n), rows ``[v_p; omega]`` in the world frame ((2.14)).

    ``p`` is the point ``r_local`` (frame of link ``link``) fixed to that link; columns of
    joints beyond ``link`` are zero. A revolute column is ``[z x (p - o); z]``, a prismatic
    one ``[z; 0]``.
    """
    n = joints.shape[0]
    T = np.empty((n + 1, 4, 4))
    serial_fk(joints, base, q, T)
    p = np.empty(3)
    _point_world(T, link, r_local, p)
    for j in range(n):
        if j <= link:
            z0, z1, z2, o0, o1, o2 = joint_axis(joints, T, j)
            if joints[j, 24] == REVOLUTE:
                x0, x1, x2 = _cross(z0, z1, z2, p[0] - o0, p[1] - o1, p[2] - o2)
                out_J[0, j] = x0
                out_J[1, j] = x1
                out_J[2, j] = x2
                out_J[3, j] = z0
                out_J[4, j] = z1
                out_J[5, j] = z2
            else:
                out_J[0, j] = z0
                out_J[1, j] = z1
                out_J[2, j] = z2
                out_J[3, j] = 0.0
                out_J[4, j] = 0.0
                out_J[5, j] = 0.0
        else:
            for r in range(6):
                out_J[r, j] = 0.0


@njit(cache=True)
def serial_point_jdot_qdot(joints, base, links, q, qd, link, r_local, out_a):
    """``J'(q, qd) qd`` (6,) of a point fixed to ``link``, i.e. its acceleration at ``qdd = 0``.

    Rows ``[a_p; omega_dot]`` in the world frame, the drift term of (2.15) / (3.2).
    """
    n = joints.shape[0]
    T, z, o, c, Iw = _kinematics(joints, base, links, q)
    w = np.empty((n, 3))
    wd = np.empty((n, 3))
    ao = np.empty((n, 3))
    zero = np.zeros(n)
    _forward_pass(link + 1, joints, z, o, qd, zero, w, wd, ao)
    p = np.empty(3)
    _point_world(T, link, r_local, p)
    r0 = p[0] - o[link, 0]
    r1 = p[1] - o[link, 1]
    r2 = p[2] - o[link, 2]
    t0, t1, t2 = _cross(wd[link, 0], wd[link, 1], wd[link, 2], r0, r1, r2)
    u0, u1, u2 = _cross(w[link, 0], w[link, 1], w[link, 2], r0, r1, r2)
    v0, v1, v2 = _cross(w[link, 0], w[link, 1], w[link, 2], u0, u1, u2)
    out_a[0] = ao[link, 0] + t0 + v0
    out_a[1] = ao[link, 1] + t1 + v1
    out_a[2] = ao[link, 2] + t2 + v2
    out_a[3] = wd[link, 0]
    out_a[4] = wd[link, 1]
    out_a[5] = wd[link, 2]


@njit(cache=True)
def serial_com_positions(joints, base, links, q, out_c):
    """World positions (n, 3) of the link centres of mass (for the potential energy)."""
    n = joints.shape[0]
    T = np.empty((n + 1, 4, 4))
    z = np.empty((n, 3))
    o = np.empty((n, 3))
    Iw = np.empty((n, 3, 3))
    _geometry(joints, base, links, q, T, z, o, out_c, Iw)
