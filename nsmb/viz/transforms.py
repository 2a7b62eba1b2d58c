"""SE(2)/SE(3) helpers for the replay, always on float64 arrays.

meshcat 0.3.2's ``meshcat.transformations`` calls ``numpy.array(..., copy=False)``
and raises under numpy 2 for anything that is not already a float64 ndarray,
so the replay never calls it: every pose,
quaternion and arrow frame is built here.

Conventions: homogeneous 4×4 matrices ``T = [[R, p], [0, 1]]``; planar poses
``(x, y, φ)`` live in the world x–y plane with φ counter-clockwise about +z;
quaternions are ``(w, x, y, z)`` with ``w ≥ 0``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]


def se2(x: float, y: float, phi: float) -> F64:
    """Homogeneous 3×3 matrix of the planar pose ``(x, y, φ)``."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]], dtype=np.float64)


def se2_to_se3(T2: ArrayLike) -> F64:
    """Embed a planar 3×3 pose into SE(3) (rotation about +z, z = 0)."""
    T2 = np.asarray(T2, dtype=np.float64)
    if T2.shape != (3, 3):
        raise ValueError(f"T2 must be 3x3, got shape {T2.shape}")
    T = np.eye(4)
    T[:2, :2] = T2[:2, :2]
    T[:2, 3] = T2[:2, 2]
    return T


def planar_pose(x: float, y: float, phi: float) -> F64:
    """SE(3) matrix of the planar pose ``(x, y, φ)`` (shortcut for ``se2_to_se3(se2(...))``)."""
    c, s = np.cos(phi), np.sin(phi)
    T = np.eye(4)
    T[0, 0], T[0, 1], T[1, 0], T[1, 1] = c, -s, s, c
    T[0, 3], T[1, 3] = x, y
    return T


def translation(p: ArrayLike) -> F64:
    """Pure translation by ``p`` (length 2 or 3)."""
    p = np.asarray(p, dtype=np.float64).ravel()
    if p.size not in (2, 3):
        raise ValueError(f"p must have 2 or 3 entries, got {p.size}")
    T = np.eye(4)
    T[: p.size, 3] = p
    return T


def rot_x(a: float) -> F64:
    """Rotation by ``a`` rad about +x."""
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def rot_y(a: float) -> F64:
    """Rotation by ``a`` rad about +y."""
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[0, 0], T[0, 2], T[2, 0], T[2, 2] = c, s, -s, c
    return T


def rot_z(a: float) -> F64:
    """Rotation by ``a`` rad about +z."""
    return planar_pose(0.0, 0.0, a)


def from_rp(R: ArrayLike, p: ArrayLike) -> F64:
    """Homogeneous matrix from a 3×3 rotation and a translation."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=np.float64)
    T[:3, 3] = np.asarray(p, dtype=np.float64)
    return T


def quat_to_matrix(quat: ArrayLike) -> F64:
    """3×3 rotation of the (normalised) quaternion ``(w, x, y, z)``."""
    w, x, y, z = np.asarray(quat, dtype=np.float64) / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_from_matrix(T: ArrayLike) -> F64:
    """Unit quaternion ``(w, x, y, z)``, ``w ≥ 0``, of the rotation block of ``T``.

    Shepperd's method: branch on the largest of the trace and the diagonal so the
    square root is taken of a number ≥ 1/4 (no loss of precision near 180°).
    """
    R = np.asarray(T, dtype=np.float64)[:3, :3]
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    k = int(np.argmax([tr, R[0, 0], R[1, 1], R[2, 2]]))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif k == 1:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif k == 2:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    q = np.asarray(q, dtype=np.float64)
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def align_z(direction: ArrayLike) -> F64:
    """A rotation (3×3) taking +z onto the unit vector along ``direction``.

    Used for arrows, whose meshes point along +z. A zero direction gives the identity.
    """
    d = np.asarray(direction, dtype=np.float64)
    n = np.linalg.norm(d)
    if n == 0.0:
        return np.eye(3)
    d = d / n
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, d)
    c = float(d[2])
    s = np.linalg.norm(v)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K * ((1.0 - c) / (s * s))


def transform_points(T: ArrayLike, pts: ArrayLike) -> F64:
    """Apply the 4×4 ``T`` to an (n, 3) array of points."""
    T = np.asarray(T, dtype=np.float64)
    pts = np.asarray(pts, dtype=np.float64)
    return pts @ T[:3, :3].T + T[:3, 3]
