"""Contact kinematics: frames, points, gaps ``g_N`` and force directions ``W_N``, ``W_T``.

Compiled (numba) kernels over the flat arrays of :class:`nsmb.model.FlatModel`, used by the
hot loop of :mod:`nsmb.stepping`. All write into caller-provided arrays.

Conventions (spec nonsmooth-contact §2, §8.4): for a contact between feature ``a`` (a circle
of radius ``r_a`` centred at a point of a body) and ``b`` (a half-plane, or a circle of radius
``r_b``), the normal ``n`` points from ``b`` into ``a``, the tangent is ``t = R90 n``,
``g_N = n·(p_a - p_b) - r_a - r_b`` (half-plane: distance to its boundary minus ``r_a``), and
``gamma_N = W_N^T u``, ``gamma_T = W_T^T u`` are the velocities of the contact point of ``a``
relative to that of ``b`` (D.23):

    w_N = (J_a - J_b)^T n,    w_T = (J_a - J_b)^T t - r_a J_{omega,a} - r_b J_{omega,b}.

Frames: a rigid body's frame is its centre-of-mass frame ``(x, y, phi)``; chain link ``i``
has its origin at joint ``i`` and angle ``phi_i = q_1 + ... + q_i`` (x along the link).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def compute_frames(fm, q, pose, J):
    """Poses ``(x, y, phi)`` and Jacobians ``d(x, y, phi)/du`` of every frame at ``q``.

    Parameters
    ----------
    fm : FlatModel
    q : (n_u,) array
    pose : (n_frames, 3) array, out
    J : (n_frames, 3, n_u) array, out (fully overwritten)
    """
    nf = fm.fr_kind.shape[0]
    for f in range(J.shape[0]):
        for i in range(3):
            for k in range(J.shape[2]):
                J[f, i, k] = 0.0
    for f in range(nf):
        kind = fm.fr_kind[f]
        if kind == 0:
            off = fm.rb_off[fm.fr_owner[f]]
            pose[f, 0] = q[off]
            pose[f, 1] = q[off + 1]
            pose[f, 2] = q[off + 2]
            J[f, 0, off] = 1.0
            J[f, 1, off + 1] = 1.0
            J[f, 2, off + 2] = 1.0
        else:
            c = fm.fr_owner[f]
            link = fm.fr_link[f]
            off = fm.ch_off[c]
            # origin of link `link` = base + sum_{j<link} l_j e(phi_j)
            x = fm.ch_base[c, 0]
            y = fm.ch_base[c, 1]
            phi = 0.0
            for j in range(link):
                phi += q[off + j]
                x += fm.ch_len[c, j] * math.cos(phi)
                y += fm.ch_len[c, j] * math.sin(phi)
            phi += q[off + link]
            pose[f, 0] = x
            pose[f, 1] = y
            pose[f, 2] = phi
            # d origin / d q_j = R90 (origin - p_j) for j < link, p_j = joint j position
            px = fm.ch_base[c, 0]
            py = fm.ch_base[c, 1]
            ph = 0.0
            for j in range(link + 1):
                if j < link:
                    J[f, 0, off + j] = -(y - py)
                    J[f, 1, off + j] = x - px
                    ph += q[off + j]
                    px += fm.ch_len[c, j] * math.cos(ph)
                    py += fm.ch_len[c, j] * math.sin(ph)
                J[f, 2, off + j] = 1.0


@njit(cache=True)
def point_kinematics(fm, p, pose, J, pos, Jp, Jw):
    """Position of point ``p`` and its Jacobians: ``Jp`` (2, n_u) and angular ``Jw`` (n_u,).

    Returns the point's radius. World points (frame -1) have zero Jacobians.
    """
    f = fm.pt_frame[p]
    lx = fm.pt_local[p, 0]
    ly = fm.pt_local[p, 1]
    if f < 0:
        pos[0] = lx
        pos[1] = ly
        for k in range(Jw.shape[0]):
            Jp[0, k] = 0.0
            Jp[1, k] = 0.0
            Jw[k] = 0.0
        return fm.pt_radius[p]
    ca = math.cos(pose[f, 2])
    sa = math.sin(pose[f, 2])
    rx = ca * lx - sa * ly
    ry = sa * lx + ca * ly
    pos[0] = pose[f, 0] + rx
    pos[1] = pose[f, 1] + ry
    n_u = Jw.shape[0]
    for k in range(n_u):
        jphi = J[f, 2, k]
        Jp[0, k] = J[f, 0, k] - ry * jphi
        Jp[1, k] = J[f, 1, k] + rx * jphi
        Jw[k] = jphi
    return fm.pt_radius[p]


@njit(cache=True)
def pair_kinematics(fm, kind, a, b, pose, J, wN, wT, s):
    """Gap of one contact pair; writes ``w_N``, ``w_T`` (n_u,).

    ``kind`` 0: point ``a`` vs half-plane ``b``; 1: point ``a`` vs point ``b``.
    ``s`` is scratch: ``s.pa, s.pb`` (2,), ``s.Ja, s.Jb`` (2, n_u), ``s.wa, s.wb`` (n_u,).
    Returns ``g_N``.
    """
    ra = point_kinematics(fm, a, pose, J, s.pa, s.Ja, s.wa)
    n_u = wN.shape[0]
    if kind == 0:
        nx = fm.hp_normal[b, 0]
        ny = fm.hp_normal[b, 1]
        g = nx * (s.pa[0] - fm.hp_point[b, 0]) + ny * (s.pa[1] - fm.hp_point[b, 1]) - ra
        tx = -ny
        ty = nx
        for k in range(n_u):
            wN[k] = s.Ja[0, k] * nx + s.Ja[1, k] * ny
            wT[k] = s.Ja[0, k] * tx + s.Ja[1, k] * ty - ra * s.wa[k]
        return g
    rb = point_kinematics(fm, b, pose, J, s.pb, s.Jb, s.wb)
    dx = s.pa[0] - s.pb[0]
    dy = s.pa[1] - s.pb[1]
    d = math.sqrt(dx * dx + dy * dy)
    if d > 0.0:
        nx = dx / d
        ny = dy / d
    else:
        nx = 0.0
        ny = 1.0
    tx = -ny
    ty = nx
    for k in range(n_u):
        jx = s.Ja[0, k] - s.Jb[0, k]
        jy = s.Ja[1, k] - s.Jb[1, k]
        wN[k] = jx * nx + jy * ny
        wT[k] = jx * tx + jy * ty - ra * s.wa[k] - rb * s.wb[k]
    return d - ra - rb


@njit(cache=True)
def all_contacts(fm, pose, J, gaps, WN, WT, s):
    """Gaps and force directions of every unilateral contact (rows of ``WN``, ``WT``)."""
    for i in range(fm.ct_kind.shape[0]):
        gaps[i] = pair_kinematics(fm, fm.ct_kind[i], fm.ct_a[i], fm.ct_b[i], pose, J,
                                  WN[i], WT[i], s)


@njit(cache=True)
def bilateral_kinematics(fm, pose, J, gB, WB, s):
    """Constraint violations ``g_B`` and rows ``W_B^T`` of the pins and weld angles.

    Row order: for each pin ``(x, y)`` of ``p_a - p_b``, then one row ``phi_a - phi_b - angle``
    per weld. ``gB`` (n_bil,), ``WB`` (n_bil, n_u).
    """
    r = 0
    n_u = WB.shape[1]
    for i in range(fm.pin_a.shape[0]):
        point_kinematics(fm, fm.pin_a[i], pose, J, s.pa, s.Ja, s.wa)
        point_kinematics(fm, fm.pin_b[i], pose, J, s.pb, s.Jb, s.wb)
        gB[r] = s.pa[0] - s.pb[0]
        gB[r + 1] = s.pa[1] - s.pb[1]
        for k in range(n_u):
            WB[r, k] = s.Ja[0, k] - s.Jb[0, k]
            WB[r + 1, k] = s.Ja[1, k] - s.Jb[1, k]
        r += 2
    for i in range(fm.ang_a.shape[0]):
        fa = fm.ang_a[i]
        fb = fm.ang_b[i]
        pa = pose[fa, 2] if fa >= 0 else 0.0
        pb = pose[fb, 2] if fb >= 0 else 0.0
        gB[r] = pa - pb - fm.ang_val[i]
        for k in range(n_u):
            ja = J[fa, 2, k] if fa >= 0 else 0.0
            jb = J[fb, 2, k] if fb >= 0 else 0.0
            WB[r, k] = ja - jb
        r += 1


def point_positions(fm, q: np.ndarray) -> np.ndarray:
    """World positions of all feature points at ``q`` (plain numpy; for plots/replay)."""
    from nsmb.stepping import make_work

    w = make_work(fm)
    compute_frames(fm, np.ascontiguousarray(q, dtype=float), w.pose, w.J)
    out = np.zeros((fm.pt_frame.shape[0], 2))
    for p in range(out.shape[0]):
        point_kinematics(fm, p, w.pose, w.J, out[p], w.s.Ja, w.s.wa)
    return out
