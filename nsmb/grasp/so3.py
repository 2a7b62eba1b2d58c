"""Rotation helpers of thesis ch. 3: skew matrix, angle/axis errors and their Jacobians.

Conventions: ``skew(x) @ y = x × y``; orientation errors use
the angle/axis approximation ``ξ = ½ Σ_c c_act × c_tgt`` over the columns ``c ∈ {n, s, a}``
(thesis (3.44), (3.62)); minimal object coordinates are ZYX Euler angles
``φ = [φ, ϑ, ψ]``, ``R = R_z(φ) R_y(ϑ) R_x(ψ)``, ``ω = T(φ) φ̇`` (thesis (3.113)–(3.117)).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def cross(a: Array, b: Array) -> Array:
    """a × b for 3-vectors (a lean replacement for ``np.cross`` in per-step code)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def skew(x: Array) -> Array:
    """Skew-symmetric matrix Λ(x) with Λ(x) y = x × y (thesis notation Λ)."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def rot_error(R_act: Array, R_tgt: Array) -> Array:
    """Angle/axis orientation error ξ = ½ Σ_c c_act × c_tgt (thesis (3.44), (3.62)).

    Equals ``r sin θ`` for the rotation ``R_tgt R_actᵀ`` of angle θ about the world axis r
    (Lemma E.1, (E.5)–(E.6)).
    """
    return 0.5 * (
        cross(R_act[:, 0], R_tgt[:, 0])
        + cross(R_act[:, 1], R_tgt[:, 1])
        + cross(R_act[:, 2], R_tgt[:, 2])
    )


def L_matrix(R_tgt: Array, R_act: Array) -> Array:
    """L = −½ Σ_c Λ(c_tgt) Λ(c_act), so that ξ̇ = Lᵀ ω_tgt − L ω_act (thesis (3.47), (3.65))."""
    out = np.zeros((3, 3))
    for k in range(3):
        out -= 0.5 * skew(R_tgt[:, k]) @ skew(R_act[:, k])
    return out


def L_dot(R_tgt: Array, w_tgt: Array, R_act: Array, w_act: Array) -> Array:
    """Time derivative of :func:`L_matrix` for spatial angular velocities (the thesis refers
    to its ref. [90])."""
    out = np.zeros((3, 3))
    for k in range(3):
        ct, ca = R_tgt[:, k], R_act[:, k]
        out -= 0.5 * (skew(cross(w_tgt, ct)) @ skew(ca) + skew(ct) @ skew(cross(w_act, ca)))
    return out


def exp_so3(w: Array) -> Array:
    """Rotation matrix exp(Λ(w)) (Rodrigues)."""
    th = float(np.linalg.norm(w))
    K = skew(w)
    if th < 1e-12:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + (np.sin(th) / th) * K + ((1.0 - np.cos(th)) / th**2) * K @ K


def orthonormalize(R: Array) -> Array:
    """Nearest rotation matrix (polar decomposition by SVD)."""
    U, _, Vt = np.linalg.svd(R)
    Rn = U @ Vt
    if np.linalg.det(Rn) < 0:
        U[:, -1] *= -1
        Rn = U @ Vt
    return Rn


def polar_step(R: Array) -> Array:
    """One Newton step of the polar decomposition, R ← ½(R + R⁻ᵀ): re-orthonormalizes a nearly
    orthogonal matrix with quadratic convergence (cheap per-step drift removal)."""
    return 0.5 * (R + np.linalg.inv(R).T)


def euler_zyx(phi: Array) -> Array:
    """R = R_z(φ) R_y(ϑ) R_x(ψ) for ``phi = [φ, ϑ, ψ]`` (ZYX: the thesis says only
    "for example Euler angles")."""
    a, b, c = phi
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    Rz = np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cc, -sc], [0.0, sc, cc]])
    return Rz @ Ry @ Rx


def euler_zyx_from_R(R: Array) -> Array:
    """Inverse of :func:`euler_zyx` away from ϑ = ±π/2."""
    return np.array(
        [
            np.arctan2(R[1, 0], R[0, 0]),
            -np.arcsin(np.clip(R[2, 0], -1, 1)),
            np.arctan2(R[2, 1], R[2, 2]),
        ]
    )


def T_zyx(phi: Array) -> Array:
    """T(φ) with ω = T(φ) φ̇ for ZYX angles (thesis (3.113))."""
    a, b = phi[0], phi[1]
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    return np.array([[0.0, -sa, ca * cb], [0.0, ca, sa * cb], [1.0, 0.0, -sb]])


def T_zyx_dot(phi: Array, phi_dot: Array) -> Array:
    """Time derivative Ṫ(φ, φ̇) of :func:`T_zyx`."""
    a, b = phi[0], phi[1]
    ad, bd = phi_dot[0], phi_dot[1]
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    return np.array(
        [
            [0.0, -ca * ad, -sa * cb * ad - ca * sb * bd],
            [0.0, -sa * ad, ca * cb * ad - sa * sb * bd],
            [0.0, 0.0, -cb * bd],
        ]
    )
