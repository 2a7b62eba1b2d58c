"""Fixed-grasp kinematics and the internal/external wrench decomposition (thesis §3.2.1).

Wrench convention ((3.3), (3.9)): ``h_i = [f_i; μ_i]`` is the wrench that end-effector i
applies **to the object**, in world coordinates, moment about the origin of the grasp frame
``T_i``; the virtual stick ``p_i`` points from ``T_i`` to the object point ``O``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nsmb.grasp.so3 import cross, skew

Array = NDArray[np.float64]


def J_oi(p: Array) -> Array:
    """Grasp Jacobian J_oi = [[I, Λ(p_i)], [0, I]] mapping the object twist to ee twist i (3.7)."""
    J = np.eye(6)
    J[:3, 3:] = skew(p)
    return J


def J_oi_dot(p: Array, w_o: Array) -> Array:
    """J̇_oi = [[0, Λ(ṗ_i)], [0, 0]] with ṗ_i = ω_o × p_i (rigid grasp, the derivative of (3.7))."""
    Jd = np.zeros((6, 6))
    Jd[:3, 3:] = skew(cross(w_o, p))
    return Jd


def J_o(ps: list[Array] | Array) -> Array:
    """Stacked J_o = [J_o1; …; J_on] ∈ R^{6n×6} of (3.11); ``J_oᵀ`` is the grasp matrix (3.9)."""
    return np.vstack([J_oi(p) for p in ps])


def J_o_dot(ps: list[Array] | Array, w_o: Array) -> Array:
    """Stacked J̇_o for the rigid grasp."""
    return np.vstack([J_oi_dot(p, w_o) for p in ps])


def grasp_pinv_T(ps: list[Array] | Array) -> Array:
    """Generalized inverse (J_oᵀ)^# = (1/n)[J_o1^{-T}; …; J_on^{-T}] of (3.15).

    Satisfies ``J_oᵀ (J_oᵀ)^# = I_6``; it is not the Moore–Penrose inverse, so the projector
    ``(J_oᵀ)^# J_oᵀ`` is idempotent but not symmetric.
    """
    n = len(ps)
    blocks = []
    for p in ps:
        B = np.eye(6)
        B[3:, :3] = skew(p)
        blocks.append(B / n)
    return np.vstack(blocks)


def object_wrench(h: Array, ps: list[Array] | Array) -> Array:
    """Net wrench on the object about O, h_o = J_oᵀ h = Σ [f_i; μ_i − p_i × f_i] (3.9), (3.14)."""
    return J_o(ps).T @ h


def decompose(h: Array, ps: list[Array] | Array) -> tuple[Array, Array]:
    """Split stacked grasp wrenches into motion-inducing and internal parts (3.12)–(3.16).

    Returns
    -------
    h_M, h_I : ndarray (6n,)
        ``h_M = (J_oᵀ)^# J_oᵀ h`` and ``h_I = h − h_M``, with ``J_oᵀ h_I = 0``.
    """
    h = np.asarray(h, dtype=float)
    Jo = J_o(ps)
    if h.shape != (Jo.shape[0],):
        raise ValueError(f"h: expected shape ({Jo.shape[0]},), got {h.shape}")
    h_M = grasp_pinv_T(ps) @ (Jo.T @ h)
    return h_M, h - h_M


def squeeze_wrench(f_Id: float, ps: list[Array] | Array) -> Array:
    """Desired internal wrench for an antipodal squeeze, h_Iid = [f_Id p̂_i; 0] (this project's
    choice; the thesis gives only "5 N").

    ``p̂_i`` points from grasp i to the object centre, so ``f_Id > 0`` is compression. For two
    antipodal grasps (p̂_2 = −p̂_1) the result lies in ker J_oᵀ.
    """
    out = []
    for p in ps:
        out.append(np.concatenate([f_Id * np.asarray(p) / np.linalg.norm(p), np.zeros(3)]))
    return np.concatenate(out)


def internal_force_magnitude(h_I: Array, ps: list[Array] | Array) -> float:
    """Squeeze force of a two-arm internal wrench: mean of the components along p̂_i (N)."""
    n = len(ps)
    return float(
        sum(h_I[6 * i : 6 * i + 3] @ (ps[i] / np.linalg.norm(ps[i])) for i in range(n)) / n
    )
