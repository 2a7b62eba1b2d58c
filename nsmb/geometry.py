"""Contact kinematics: frames, points, gaps ``g_N`` and force directions ``W_N``, ``W_T``.

Compiled (numba) kernels over the flat arrays of :class:`nsmb.model.FlatModel`, used by the
hot loop of :mod:`nsmb.stepping`. All write into caller-provided arrays.

Conventions (thesis (3.27), outward normals after (3.17)): for a contact between feature ``a`` (a
circle of radius ``r_a`` centred at a point of a body) and ``b`` (a half-plane, or a circle of
radius ``r_b``), the normal ``n`` points from ``b`` into ``a``, the tangent is ``t = R90 n``,
``g_N = n·(p_a - p_b) - r_a - r_b`` (half-plane: distance to its boundary minus ``r_a``), and
``gamma_N = W_N^T u``, ``gamma_T = W_T^T u`` are the velocities of the contact point of ``a``
relative to that of ``b`` (D.23):

    w_N = (J_a - J_b)^T n,    w_T = (J_a - J_b)^T t - r_a J_{omega,a} - r_b J_{omega,b}.

For a point ``a`` against the edges of a body's convex polygon ``b`` (contact kind 2,
:func:`polygon_kinematics`), ``n`` is the outward normal of the chosen edge, the gap is the
signed distance to the edge's line minus ``r_a``, and ``J_b`` is taken at the material
point of ``b`` under ``a``, so the rows carry the turning of the edge with ``b``.

Kernels take explicit arrays (not the :class:`~nsmb.model.FlatModel` tuple): numba passes a
tuple argument as its flattened members, which costs ~1 µs per non-inlined call for a
40-array tuple; explicit arrays keep a call at tens of nanoseconds. ``sc`` is an (8, n)
scratch array, ``n >= max(n_u, 2)``: rows 0/1 positions of points a/b, 2–3 and 4–5 their
point Jacobians, 6/7 their angular Jacobians.

Frames: a rigid body's frame is its centre-of-mass frame ``(x, y, phi)``; chain link ``i``
has its origin at joint ``i`` and angle ``phi_i = q_1 + ... + q_i`` (x along the link).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from nsmb.model import CONE_SLACK, EDGE_MARGIN, INACTIVE_GAP


@njit(cache=True)
def compute_frames(fr_kind, fr_owner, fr_link, rb_off, ch_off, ch_base, ch_len, q, pose, J):
    """Poses ``(x, y, phi)`` and Jacobians ``d(x, y, phi)/du`` of every frame at ``q``.

    ``pose`` (n_frames, 3) and ``J`` (n_frames, 3, n_u) are overwritten.
    """
    nf = fr_kind.shape[0]
    n_u = J.shape[2]
    for f in range(nf):
        for i in range(3):
            for k in range(n_u):
                J[f, i, k] = 0.0
    for f in range(nf):
        if fr_kind[f] == 0:
            off = rb_off[fr_owner[f]]
            pose[f, 0] = q[off]
            pose[f, 1] = q[off + 1]
            pose[f, 2] = q[off + 2]
            J[f, 0, off] = 1.0
            J[f, 1, off + 1] = 1.0
            J[f, 2, off + 2] = 1.0
        else:
            c = fr_owner[f]
            link = fr_link[f]
            off = ch_off[c]
            # origin of link `link` = base + sum_{j<link} l_j e(phi_j)
            x = ch_base[c, 0]
            y = ch_base[c, 1]
            phi = 0.0
            for j in range(link):
                phi += q[off + j]
                x += ch_len[c, j] * math.cos(phi)
                y += ch_len[c, j] * math.sin(phi)
            phi += q[off + link]
            pose[f, 0] = x
            pose[f, 1] = y
            pose[f, 2] = phi
            # d origin / d q_j = R90 (origin - p_j) for j < link, p_j = joint j position
            px = ch_base[c, 0]
            py = ch_base[c, 1]
            ph = 0.0
            for j in range(link + 1):
                if j < link:
                    J[f, 0, off + j] = -(y - py)
                    J[f, 1, off + j] = x - px
                    ph += q[off + j]
                    px += ch_len[c, j] * math.cos(ph)
                    py += ch_len[c, j] * math.sin(ph)
                J[f, 2, off + j] = 1.0


@njit(cache=True)
def point_kinematics(pt_frame, pt_local, pt_radius, p, pose, J, sc, row):
    """Position of point ``p`` into ``sc[row, :2]``, its Jacobian into ``sc[row+2]``,
    ``sc[row+3]`` and the angular Jacobian into ``sc[row+6]`` (``row`` 0 or 1).

    Returns the point's radius. World points (frame -1) have zero Jacobians.
    """
    f = pt_frame[p]
    lx = pt_local[p, 0]
    ly = pt_local[p, 1]
    jr = 2 + 2 * row
    n_u = J.shape[2]
    if f < 0:
        sc[row, 0] = lx
        sc[row, 1] = ly
        for k in range(n_u):
            sc[jr, k] = 0.0
            sc[jr + 1, k] = 0.0
            sc[6 + row, k] = 0.0
        return pt_radius[p]
    ca = math.cos(pose[f, 2])
    sa = math.sin(pose[f, 2])
    rx = ca * lx - sa * ly
    ry = sa * lx + ca * ly
    sc[row, 0] = pose[f, 0] + rx
    sc[row, 1] = pose[f, 1] + ry
    for k in range(n_u):
        jphi = J[f, 2, k]
        sc[jr, k] = J[f, 0, k] - ry * jphi
        sc[jr + 1, k] = J[f, 1, k] + rx * jphi
        sc[6 + row, k] = jphi
    return pt_radius[p]



@njit(cache=True, inline="always")
def _edge_normal_world(pt_local, i, j, ca, sa):
    """World-frame outward unit normal of the polygon edge from vertex ``i`` to ``j``
    (local vertices, counter-clockwise), its body rotated by ``(cos, sin) = (ca, sa)``."""
    ex = pt_local[j, 0] - pt_local[i, 0]
    ey = pt_local[j, 1] - pt_local[i, 1]
    el = math.sqrt(ex * ex + ey * ey)
    lx = ey / el
    ly = -ex / el
    return ca * lx - sa * ly, sa * lx + ca * ly

@njit(cache=True)
def polygon_kinematics(pt_frame, pt_local, pt_radius, pg, a, b, vpg, role, pose, J, wN, wT,
                       sc):
    """Gap of point ``a`` (a polygon vertex or a circle centre) against the edges of polygon
    ``b``; writes ``w_N``, ``w_T``. Returns ``g_N``.

    The edge is the one of least penetration (largest signed distance
    ``d_j = n_j·(p_a - v_j)``, ``n_j`` its outward normal) among the edges whose pushing
    direction ``-n_j`` lies in the normal cone of the vertex ``a`` of polygon ``vpg`` (within
    :data:`CONE_SLACK`; ``vpg = -1``: a circle, every edge); its ``d_j`` must be within the
    margin ``m`` of the largest over all edges (at a corner meeting a corner, the cone test
    decides between two near-equal edges). ``g_N = d_j - r_a`` (thesis
    (3.27) with the edge as the surface of ``b``), ``n = n_j``, ``t = R90 n`` (the edge
    direction), and the rows are the relative velocity of ``a``'s contact point and the
    material point of ``b`` under it (the projection ``p_b = p_a - d_j n``), so the normal
    turns with ``b``:

        w_N = (J_a - J_{b,p_b})^T n,    w_T = (J_a - J_{b,p_b})^T t - r_a J_{omega,a}.

    The contact is inactive (``g_N =`` :data:`INACTIVE_GAP`, zero rows) when no edge passes
    these tests or the projection ``s = t·(p_a - v_j)`` leaves ``[-m, L + m]``
    (``role`` 0) or ``[m, L - m]`` (``role`` 1: a vertex of the second body of a
    polygon–polygon pair, so that two coincident corners make one contact), ``m =``
    :data:`EDGE_MARGIN` ``L``.
    """
    ra = point_kinematics(pt_frame, pt_local, pt_radius, a, pose, J, sc, 0)
    n_u = wN.shape[0]
    px = sc[0, 0]
    py = sc[0, 1]
    fb = pg[b, 0]
    s0 = pg[b, 1]
    nv = pg[b, 2]
    cb = math.cos(pose[fb, 2])
    sb = math.sin(pose[fb, 2])
    xb = pose[fb, 0]
    yb = pose[fb, 1]
    # normal cone of the vertex: outward normals of its previous and next edges (world)
    c1x = 0.0
    c1y = 0.0
    c2x = 0.0
    c2y = 0.0
    if vpg >= 0:
        va0 = pg[vpg, 1]
        nva = pg[vpg, 2]
        k = a - va0
        ip = va0 + (k - 1 + nva) % nva
        inx = va0 + (k + 1) % nva
        fa = pt_frame[a]
        ca = math.cos(pose[fa, 2])
        sa = math.sin(pose[fa, 2])
        c1x, c1y = _edge_normal_world(pt_local, ip, a, ca, sa)
        c2x, c2y = _edge_normal_world(pt_local, a, inx, ca, sa)
    best = -math.inf
    dmax = -math.inf
    nx = 0.0
    ny = 0.0
    vx = 0.0
    vy = 0.0
    elen = 0.0
    for j in range(nv):
        i0 = s0 + j
        i1 = s0 + (j + 1) % nv
        ex = pt_local[i1, 0] - pt_local[i0, 0]
        ey = pt_local[i1, 1] - pt_local[i0, 1]
        el = math.sqrt(ex * ex + ey * ey)
        lx = ey / el
        ly = -ex / el
        mx = cb * lx - sb * ly
        my = sb * lx + cb * ly
        wx = xb + cb * pt_local[i0, 0] - sb * pt_local[i0, 1]
        wy = yb + sb * pt_local[i0, 0] + cb * pt_local[i0, 1]
        d = mx * (px - wx) + my * (py - wy)
        if d > dmax:
            dmax = d
        if vpg >= 0:
            # -n inside the cone from c1 to c2 (counter-clockwise), with slack
            if (-(c1x * my - c1y * mx) < -CONE_SLACK or -(mx * c2y - my * c2x) < -CONE_SLACK
                    or -(mx * (c1x + c2x) + my * (c1y + c2y)) <= 0.0):
                continue
        if d > best:
            best = d
            nx = mx
            ny = my
            vx = wx
            vy = wy
            elen = el
    m = EDGE_MARGIN * elen
    # the chosen edge must be (within the margin) the least penetrated of all edges
    inside = best > -math.inf and best >= dmax - m
    if inside:
        s = -ny * (px - vx) + nx * (py - vy)
        if role == 0:
            inside = -m <= s <= elen + m
        else:
            inside = m <= s <= elen - m
    if not inside:
        for k in range(n_u):
            wN[k] = 0.0
            wT[k] = 0.0
        return INACTIVE_GAP
    # material point of b under a: p_b = p_a - d n, lever r = p_b - c_b
    rx = px - best * nx - xb
    ry = py - best * ny - yb
    for k in range(n_u):
        jphi = J[fb, 2, k]
        jx = sc[2, k] - (J[fb, 0, k] - ry * jphi)
        jy = sc[3, k] - (J[fb, 1, k] + rx * jphi)
        wN[k] = jx * nx + jy * ny
        wT[k] = -jx * ny + jy * nx - ra * sc[6, k]
    return best - ra


@njit(cache=True)
def pair_kinematics(pt_frame, pt_local, pt_radius, hp_point, hp_normal, pg, kind, a, b, aux,
                    pose, J, wN, wT, sc):
    """Gap of one contact pair; writes ``w_N``, ``w_T`` (n_u,). Returns ``g_N``.

    ``kind`` 0: point ``a`` vs half-plane ``b``; 1: point ``a`` vs point ``b``; 2: point
    ``a`` vs the edges of polygon ``b`` (:func:`polygon_kinematics`, ``aux`` = the row
    ``(polygon of vertex a or -1, role)`` of ``ct_pg``).
    """
    if kind == 2:
        return polygon_kinematics(pt_frame, pt_local, pt_radius, pg, a, b, aux[0], aux[1],
                                  pose, J, wN, wT, sc)
    ra = point_kinematics(pt_frame, pt_local, pt_radius, a, pose, J, sc, 0)
    n_u = wN.shape[0]
    if kind == 0:
        nx = hp_normal[b, 0]
        ny = hp_normal[b, 1]
        g = nx * (sc[0, 0] - hp_point[b, 0]) + ny * (sc[0, 1] - hp_point[b, 1]) - ra
        for k in range(n_u):
            wN[k] = sc[2, k] * nx + sc[3, k] * ny
            wT[k] = -sc[2, k] * ny + sc[3, k] * nx - ra * sc[6, k]
        return g
    rb = point_kinematics(pt_frame, pt_local, pt_radius, b, pose, J, sc, 1)
    dx = sc[0, 0] - sc[1, 0]
    dy = sc[0, 1] - sc[1, 1]
    d = math.sqrt(dx * dx + dy * dy)
    if d > 0.0:
        nx = dx / d
        ny = dy / d
    else:
        nx = 0.0
        ny = 1.0
    for k in range(n_u):
        jx = sc[2, k] - sc[4, k]
        jy = sc[3, k] - sc[5, k]
        wN[k] = jx * nx + jy * ny
        wT[k] = -jx * ny + jy * nx - ra * sc[6, k] - rb * sc[7, k]
    return d - ra - rb


@njit(cache=True)
def all_contacts(ct_kind, ct_a, ct_b, ct_pg, pt_frame, pt_local, pt_radius, hp_point,
                 hp_normal, pg, pose, J, gaps, WN, WT, sc):
    """Gaps and force directions of every unilateral contact (rows of ``WN``, ``WT``)."""
    for i in range(ct_kind.shape[0]):
        gaps[i] = pair_kinematics(pt_frame, pt_local, pt_radius, hp_point, hp_normal, pg,
                                  ct_kind[i], ct_a[i], ct_b[i], ct_pg[i], pose, J, WN[i],
                                  WT[i], sc)


@njit(cache=True)
def bilateral_kinematics(pt_frame, pt_local, pt_radius, pin_a, pin_b, ang_a, ang_b, ang_val,
                         pose, J, gB, WB, sc):
    """Constraint violations ``g_B`` and rows ``W_B^T`` of the pins and weld angles.

    Row order: for each pin ``(x, y)`` of ``p_a - p_b``, then one row ``phi_a - phi_b - angle``
    per weld. ``gB`` (n_bil,), ``WB`` (n_bil, n_u).
    """
    r = 0
    n_u = WB.shape[1]
    for i in range(pin_a.shape[0]):
        point_kinematics(pt_frame, pt_local, pt_radius, pin_a[i], pose, J, sc, 0)
        point_kinematics(pt_frame, pt_local, pt_radius, pin_b[i], pose, J, sc, 1)
        gB[r] = sc[0, 0] - sc[1, 0]
        gB[r + 1] = sc[0, 1] - sc[1, 1]
        for k in range(n_u):
            WB[r, k] = sc[2, k] - sc[4, k]
            WB[r + 1, k] = sc[3, k] - sc[5, k]
        r += 2
    for i in range(ang_a.shape[0]):
        fa = ang_a[i]
        fb = ang_b[i]
        pa = pose[fa, 2] if fa >= 0 else 0.0
        pb = pose[fb, 2] if fb >= 0 else 0.0
        gB[r] = pa - pb - ang_val[i]
        for k in range(n_u):
            ja = J[fa, 2, k] if fa >= 0 else 0.0
            jb = J[fb, 2, k] if fb >= 0 else 0.0
            WB[r, k] = ja - jb
        r += 1


@njit(cache=True)
def min_gaps_over_states(fr_kind, fr_owner, fr_link, rb_off, ch_off, ch_base, ch_len, ct_kind,
                         ct_a, ct_b, ct_pg, pt_frame, pt_local, pt_radius, hp_point, hp_normal,
                         pg, Q, out_min, out_arg):
    """Per contact, the minimum of ``g_N(q_k)`` over the rows ``q_k`` of ``Q`` and its row.

    This is the penetration of the stored states, as opposed to the midpoint gaps
    ``g_N(q_M)`` the stepper tests for activation (a contact is active when
    ``g_N(q_M) <= gap_tol``), which run ahead of the states
    by ``h/2 · γ_N`` on an impact step.
    """
    nf = fr_kind.shape[0]
    nc = ct_kind.shape[0]
    n_u = Q.shape[1]
    pose = np.zeros((nf, 3))
    J = np.zeros((nf, 3, n_u))
    WN = np.zeros((nc, n_u))
    WT = np.zeros((nc, n_u))
    sc = np.zeros((8, max(n_u, 2)))
    g = np.zeros(nc)
    for i in range(nc):
        out_min[i] = np.inf
        out_arg[i] = -1
    for k in range(Q.shape[0]):
        compute_frames(fr_kind, fr_owner, fr_link, rb_off, ch_off, ch_base, ch_len, Q[k], pose,
                       J)
        all_contacts(ct_kind, ct_a, ct_b, ct_pg, pt_frame, pt_local, pt_radius, hp_point,
                     hp_normal, pg, pose, J, g, WN, WT, sc)
        for i in range(nc):
            if g[i] < out_min[i]:
                out_min[i] = g[i]
                out_arg[i] = k


# --------------------------------------------------------------------------- Python helpers
def state_gap_minima(fm, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(min_k g_N(q_k), argmin_k)`` per contact over the states ``Q`` (n_states × n_q)."""
    nc = fm.ct_kind.shape[0]
    out_min = np.full(nc, np.inf)
    out_arg = np.full(nc, -1, dtype=np.int64)
    min_gaps_over_states(fm.fr_kind, fm.fr_owner, fm.fr_link, fm.rb_off, fm.ch_off, fm.ch_base,
                         fm.ch_len, fm.ct_kind, fm.ct_a, fm.ct_b, fm.ct_pg, fm.pt_frame,
                         fm.pt_local, fm.pt_radius, fm.hp_point, fm.hp_normal, fm.pg,
                         np.ascontiguousarray(Q, dtype=float), out_min, out_arg)
    return out_min, out_arg


def frames(fm, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(pose, J)`` of every frame at ``q`` (plain call; for tests, plots and replay)."""
    nf = fm.fr_kind.shape[0]
    pose = np.zeros((nf, 3))
    J = np.zeros((nf, 3, fm.n_u))
    compute_frames(fm.fr_kind, fm.fr_owner, fm.fr_link, fm.rb_off, fm.ch_off, fm.ch_base,
                   fm.ch_len, np.ascontiguousarray(q, dtype=float), pose, J)
    return pose, J


def scratch(n_u: int) -> np.ndarray:
    """The (8, max(n_u, 2)) scratch array of the point kernels."""
    return np.zeros((8, max(int(n_u), 2)))


def contact_kinematics(fm, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(g_N, W_N^T, W_T^T)`` of every contact at ``q`` (rows per contact)."""
    pose, J = frames(fm, q)
    nc = fm.ct_kind.shape[0]
    g = np.zeros(nc)
    WN = np.zeros((nc, fm.n_u))
    WT = np.zeros((nc, fm.n_u))
    all_contacts(fm.ct_kind, fm.ct_a, fm.ct_b, fm.ct_pg, fm.pt_frame, fm.pt_local, fm.pt_radius,
                 fm.hp_point, fm.hp_normal, fm.pg, pose, J, g, WN, WT, scratch(fm.n_u))
    return g, WN, WT


def point_positions(fm, q: np.ndarray) -> np.ndarray:
    """World positions of all feature points at ``q``."""
    pose, J = frames(fm, q)
    sc = scratch(fm.n_u)
    out = np.zeros((fm.pt_frame.shape[0], 2))
    for p in range(out.shape[0]):
        point_kinematics(fm.pt_frame, fm.pt_local, fm.pt_radius, p, pose, J, sc, 0)
        out[p] = sc[0, :2]
    return out
