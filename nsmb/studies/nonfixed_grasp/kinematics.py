"""Closed-form dynamics and contact kinematics of the non-fixed grasp (RR arms, circular
fingertips, the disk).

Plain numpy, written from the closed-form formulas, independent of the engine and the robot
library: it is the reference the tests hold the engine's model against (A11), and it
serves post-processing (energies, contact-frame quantities) of saved trajectories.

``q = [θ11, θ12, x_o, y_o, φ_o, θ31, θ32]``. Contact ``k = 0`` is fingertip 1 / disk,
``k = 1`` fingertip 3 / disk; relative velocities are disk point minus finger point
(thesis (3.27)), the normal points from the finger into the disk.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from nsmb.studies.nonfixed_grasp.params import ARM_JOINTS, GraspParams

_Arr = NDArray[np.float64]


def _rot90(v: _Arr) -> _Arr:
    return np.array([-v[1], v[0]])


def arm_points(p: GraspParams, q: _Arr, arm: int) -> tuple[_Arr, _Arr]:
    """Elbow and fingertip-centre positions of manipulator ``arm`` (0 → 1, 1 → 3)."""
    i, j = ARM_JOINTS[arm]
    base = p.base1 if arm == 0 else p.base3
    t1, t12 = q[i], q[i] + q[j]
    elbow = base + p.l1 * np.array([math.cos(t1), math.sin(t1)])
    tip = elbow + p.l2 * np.array([math.cos(t12), math.sin(t12)])
    return elbow, tip


def fingertip_jacobian(p: GraspParams, q: _Arr, arm: int) -> _Arr:
    """``J_f,i`` of §8.3 (2×2): fingertip-centre velocity per joint rate."""
    i, j = ARM_JOINTS[arm]
    t1, t12 = q[i], q[i] + q[j]
    s1, c1, s12, c12 = math.sin(t1), math.cos(t1), math.sin(t12), math.cos(t12)
    return np.array([
        [-p.l1 * s1 - p.l2 * s12, -p.l2 * s12],
        [p.l1 * c1 + p.l2 * c12, p.l2 * c12],
    ])


def arm_mass(p: GraspParams, th2: float) -> _Arr:
    """RR inertia matrix ``M_arm(θ2)`` of §8.3."""
    c2 = math.cos(th2)
    m11 = (p.m1 * p.lc1**2 + p.I1
           + p.m2 * (p.l1**2 + p.lc2**2 + 2.0 * p.l1 * p.lc2 * c2) + p.I2)
    m12 = p.m2 * (p.lc2**2 + p.l1 * p.lc2 * c2) + p.I2
    m22 = p.m2 * p.lc2**2 + p.I2
    return np.array([[m11, m12], [m12, m22]])


def arm_coriolis(p: GraspParams, th: _Arr, dth: _Arr) -> _Arr:
    """Coriolis/centrifugal vector ``C(θ, θ̇)θ̇`` of §8.3."""
    kappa = -p.m2 * p.l1 * p.lc2 * math.sin(th[1])
    return np.array([
        kappa * (2.0 * dth[0] * dth[1] + dth[1] ** 2),
        -kappa * dth[0] ** 2,
    ])


def arm_gravity(p: GraspParams, th: _Arr) -> _Arr:
    """Gravity torque ``g_i(θ)`` of one arm alone (§8.3); (3.136) adds it back."""
    c1, c12 = math.cos(th[0]), math.cos(th[0] + th[1])
    g2 = p.m2 * p.lc2 * p.g * c12
    return np.array([(p.m1 * p.lc1 + p.m2 * p.l1) * p.g * c1 + g2, g2])


def mass_matrix(p: GraspParams, q: _Arr) -> _Arr:
    """``M(q) = blkdiag(M_arm(θ1), M_o, M_arm(θ3))`` (7×7), (3.33)."""
    M = np.zeros((7, 7))
    M[0:2, 0:2] = arm_mass(p, q[1])
    M[2, 2] = M[3, 3] = p.m_o
    M[4, 4] = p.J_o
    M[5:7, 5:7] = arm_mass(p, q[6])
    return M


def smooth_forces(p: GraspParams, q: _Arr, u: _Arr, tau: _Arr) -> _Arr:
    """``h(q, u, t)`` of §8.3 for generalized actuation ``tau`` (7,), zero on the disk."""
    h = np.array(tau, dtype=float, copy=True)
    for arm in (0, 1):
        idx = list(ARM_JOINTS[arm])
        h[idx] -= arm_coriolis(p, q[idx], u[idx]) + arm_gravity(p, q[idx])
    h[3] -= p.m_o * p.g
    return h


def contact_frames(p: GraspParams, q: _Arr) -> tuple[_Arr, _Arr, _Arr]:
    """Gaps ``g_N`` (2,), normals ``n`` (2×2, one row per contact) and tangents ``t`` (2×2)."""
    c_o = q[2:4]
    gN = np.empty(2)
    n = np.empty((2, 2))
    t = np.empty((2, 2))
    for k in (0, 1):
        _, tip = arm_points(p, q, k)
        d = c_o - tip
        dist = math.hypot(d[0], d[1])
        gN[k] = dist - p.R - p.r_f
        n[k] = d / dist
        t[k] = _rot90(n[k])
    return gN, n, t


def contact_jacobians(p: GraspParams, q: _Arr) -> tuple[_Arr, _Arr]:
    """Force directions ``W_N``, ``W_T`` (7×2 each) of §8.4, ``γ = Wᵀu`` (D.23)."""
    _, n, t = contact_frames(p, q)
    WN = np.zeros((7, 2))
    WT = np.zeros((7, 2))
    for k in (0, 1):
        idx = list(ARM_JOINTS[k])
        J = fingertip_jacobian(p, q, k)
        WN[2:4, k] = n[k]
        WN[idx, k] = -J.T @ n[k]
        WT[2:4, k] = t[k]
        WT[4, k] = -p.R
        WT[idx, k] = -J.T @ t[k] - p.r_f
    return WN, WT


def material_contact_points(p: GraspParams, q: _Arr) -> list[tuple[_Arr, float, _Arr, float]]:
    """Contact points as material points of their bodies, for finite-difference checks.

    Returns, per contact, ``(r_finger, a_finger, r_disk, a_disk)``: the contact point's offset
    from the fingertip centre and from the disk centre, each with the body angle it is frozen
    in (link-2 absolute angle, disk angle ``φ_o``).
    """
    _, n, _ = contact_frames(p, q)
    out = []
    for k in (0, 1):
        i, j = ARM_JOINTS[k]
        out.append((p.r_f * n[k], q[i] + q[j], -p.R * n[k], q[4]))
    return out


def material_point_positions(
    p: GraspParams, q: _Arr, frozen: list[tuple[_Arr, float, _Arr, float]]
) -> list[tuple[_Arr, _Arr]]:
    """World positions at ``q`` of the points frozen by :func:`material_contact_points`."""
    out = []
    for k in (0, 1):
        i, j = ARM_JOINTS[k]
        r_f, a_f, r_d, a_d = frozen[k]
        _, tip = arm_points(p, q, k)
        da, db = q[i] + q[j] - a_f, q[4] - a_d
        rf = np.array([[math.cos(da), -math.sin(da)], [math.sin(da), math.cos(da)]]) @ r_f
        rd = np.array([[math.cos(db), -math.sin(db)], [math.sin(db), math.cos(db)]]) @ r_d
        out.append((tip + rf, q[2:4] + rd))
    return out


def delassus(p: GraspParams, q: _Arr) -> _Arr:
    """``G = Wᵀ M⁻¹ W`` with ``W = [W_N W_T]``, order ``N1, N2, T1, T2`` (§5.2)."""
    WN, WT = contact_jacobians(p, q)
    W = np.hstack([WN, WT])
    return W.T @ np.linalg.solve(mass_matrix(p, q), W)


def kinetic_energy(p: GraspParams, q: _Arr, u: _Arr) -> float:
    """``T = ½ uᵀ M(q) u``."""
    return 0.5 * float(u @ mass_matrix(p, q) @ u)


def contact_kinematics_batch(p: GraspParams, Q: _Arr) -> tuple[_Arr, _Arr, _Arr]:
    """Vectorized gaps and force directions for many configurations (post-processing).

    Parameters
    ----------
    Q : ndarray, shape (n, 7)

    Returns
    -------
    gN : ndarray (n, 2)
    WN, WT : ndarray (n, 7, 2)
        Same as :func:`contact_jacobians` per row.
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    n = Q.shape[0]
    gN = np.empty((n, 2))
    WN = np.zeros((n, 7, 2))
    WT = np.zeros((n, 7, 2))
    for k in (0, 1):
        i, j = ARM_JOINTS[k]
        base = p.base1 if k == 0 else p.base3
        t1, t12 = Q[:, i], Q[:, i] + Q[:, j]
        s1, c1, s12, c12 = np.sin(t1), np.cos(t1), np.sin(t12), np.cos(t12)
        tip_x = base[0] + p.l1 * c1 + p.l2 * c12
        tip_y = base[1] + p.l1 * s1 + p.l2 * s12
        dx, dy = Q[:, 2] - tip_x, Q[:, 3] - tip_y
        dist = np.hypot(dx, dy)
        gN[:, k] = dist - p.R - p.r_f
        nx, ny = dx / dist, dy / dist
        tx, ty = -ny, nx
        # J_f columns: d tip / d θ1 and d tip / d θ2
        J1x, J1y = -p.l1 * s1 - p.l2 * s12, p.l1 * c1 + p.l2 * c12
        J2x, J2y = -p.l2 * s12, p.l2 * c12
        WN[:, 2, k], WN[:, 3, k] = nx, ny
        WN[:, i, k] = -(J1x * nx + J1y * ny)
        WN[:, j, k] = -(J2x * nx + J2y * ny)
        WT[:, 2, k], WT[:, 3, k], WT[:, 4, k] = tx, ty, -p.R
        WT[:, i, k] = -(J1x * tx + J1y * ty) - p.r_f
        WT[:, j, k] = -(J2x * tx + J2y * ty) - p.r_f
    return gN, WN, WT
