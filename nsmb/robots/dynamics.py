"""Textbook algorithms on a :class:`SerialChain` as free functions (thesis (2.14)–(2.43), (3.133)).

All quantities are in the world frame (with the default identity ``base`` the world frame
is the robot's base frame, as in the thesis). Jacobians stack ``[v_p; omega]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.robots._checks import state_vector
from nsmb.robots.kernels import (
    serial_com_positions,
    serial_crba,
    serial_fk,
    serial_mass_bias,
    serial_point_jacobian,
    serial_point_jdot_qdot,
    serial_rnea,
)
from nsmb.robots.serial import SerialChain

__all__ = [
    "fk",
    "ee_pose",
    "jacobian",
    "jdot_qdot",
    "rnea",
    "crba",
    "bias",
    "coriolis",
    "gravity_torque",
    "friction_torque",
    "mass_bias",
    "forward_dynamics",
    "operational_space_inertia",
    "kinetic_energy",
    "potential_energy",
]

_NO_G = np.zeros(3)


def _point(model: SerialChain, link: int | None, point: ArrayLike | None) -> tuple[int, NDArray]:
    """Resolve (link, r_local): default = the tool-frame origin on the last link."""
    if link is None:
        k = model.n - 1
    elif isinstance(link, int | np.integer) and 0 <= link < model.n:
        k = int(link)
    else:
        raise ValueError(f"link must be an integer in [0, {model.n - 1}], got {link!r}")
    if point is None:
        r = model.tool[:3, 3].copy() if k == model.n - 1 else np.zeros(3)
    else:
        r = state_vector("point", point, 3)
    return k, r


def fk(model: SerialChain, q: ArrayLike) -> NDArray[np.float64]:
    """All link frames, ``(n + 1, 4, 4)``: ``[base, T_1, ..., T_n]`` in the world."""
    q = state_vector("q", q, model.n)
    out = np.empty((model.n + 1, 4, 4))
    # writable copies: the compiled engines pass writable arrays, and a read-only one is a
    # numba type of its own (serial_fk would compile twice)
    serial_fk(np.array(model.joints), np.array(model.base), q, out)
    return out


def ee_pose(model: SerialChain, q: ArrayLike) -> NDArray[np.float64]:
    """End-effector pose ``T_n @ tool`` (4 x 4): position ``p_e`` and ``R_e`` of (2.14)."""
    return fk(model, q)[-1] @ model.tool


def jacobian(model: SerialChain, q: ArrayLike, link: int | None = None,
             point: ArrayLike | None = None) -> NDArray[np.float64]:
    """Geometric Jacobian (6 x n) of a point fixed to ``link`` ((2.14), (3.1)).

    Parameters
    ----------
    model : SerialChain
    q : array_like (n,)
    link : int, optional
        Link index ``0..n-1`` (default: the last link).
    point : array_like (3,), optional
        The point in that link's frame (default: the tool origin on the last link, the
        frame origin on other links).
    """
    q = state_vector("q", q, model.n)
    k, r = _point(model, link, point)
    out = np.empty((6, model.n))
    serial_point_jacobian(model.joints, model.base, q, k, r, out)
    return out


def jdot_qdot(model: SerialChain, q: ArrayLike, qd: ArrayLike, link: int | None = None,
              point: ArrayLike | None = None) -> NDArray[np.float64]:
    """``J'(q, qd) qd`` (6,) for the same point as :func:`jacobian` ((2.15), (3.2))."""
    q = state_vector("q", q, model.n)
    qd = state_vector("qd", qd, model.n)
    k, r = _point(model, link, point)
    out = np.empty(6)
    serial_point_jdot_qdot(model.joints, model.base, model.links, q, qd, k, r, out)
    return out


def rnea(model: SerialChain, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *,
         gravity: bool = True, friction: bool = False) -> NDArray[np.float64]:
    """Inverse dynamics by recursive Newton–Euler: ``tau = M qdd + C qd [+ g] [+ tau_f]`` (2.32)."""
    n = model.n
    q = state_vector("q", q, n)
    qd = state_vector("qd", qd, n)
    qdd = state_vector("qdd", qdd, n)
    out = np.empty(n)
    serial_rnea(model.joints, model.base, model.links, model.armature,
                model.gravity if gravity else _NO_G, q, qd, qdd, out)
    if friction and model.friction is not None:
        out += model.friction.torque(qd)
    return out


def crba(model: SerialChain, q: ArrayLike) -> NDArray[np.float64]:
    """Mass matrix ``M(q)`` by the composite-rigid-body algorithm (armature on the diagonal)."""
    q = state_vector("q", q, model.n)
    out = np.empty((model.n, model.n))
    serial_crba(model.joints, model.base, model.links, model.armature, q, out)
    return out


def bias(model: SerialChain, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """``C(q, qd) qd + g(q)`` (friction excluded)."""
    n = model.n
    q = state_vector("q", q, n)
    qd = state_vector("qd", qd, n)
    out = np.empty(n)
    serial_rnea(model.joints, model.base, model.links, model.armature,
                model.gravity, q, qd, np.zeros(n), out)
    return out


def coriolis(model: SerialChain, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """Coriolis and centrifugal vector ``C(q, qd) qd``."""
    return rnea(model, q, qd, np.zeros(model.n), gravity=False)


def gravity_torque(model: SerialChain, q: ArrayLike) -> NDArray[np.float64]:
    """Gravity vector ``g(q)``."""
    z = np.zeros(model.n)
    return rnea(model, q, z, z)


def friction_torque(model: SerialChain, qd: ArrayLike) -> NDArray[np.float64]:
    """Joint friction ``tau_f(qd)`` (zeros if the model has none)."""
    qd = state_vector("qd", qd, model.n)
    if model.friction is None:
        return np.zeros(model.n)
    return model.friction.torque(qd)


def mass_bias(model: SerialChain, q: ArrayLike, qd: ArrayLike,
              out_M: NDArray[np.float64] | None = None,
              out_b: NDArray[np.float64] | None = None
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``M(q)`` and ``C qd + g`` in one kinematics pass (what the engine needs per step)."""
    n = model.n
    q = state_vector("q", q, n)
    qd = state_vector("qd", qd, n)
    if out_M is None:
        out_M = np.empty((n, n))
    if out_b is None:
        out_b = np.empty(n)
    serial_mass_bias(model.joints, model.base, model.links, model.armature,
                     model.gravity, q, qd, out_M, out_b)
    return out_M, out_b


def forward_dynamics(model: SerialChain, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, *,
                     wrench: ArrayLike | None = None, friction: bool = True
                     ) -> NDArray[np.float64]:
    """Joint accelerations of (2.32): ``M qdd = tau - C qd - g - tau_f - J^T F_e``.

    Parameters
    ----------
    wrench : array_like (6,), optional
        ``F_e = [f_e; mu_e]``, the wrench the end-effector exerts on the environment, world
        frame, moment about the tool point.
    friction : bool
        Include the model's joint friction.
    """
    tau = state_vector("tau", tau, model.n)
    M, b = mass_bias(model, q, qd)
    rhs = tau - b
    if friction and model.friction is not None:
        rhs -= model.friction.torque(state_vector("qd", qd, model.n))
    if wrench is not None:
        rhs -= jacobian(model, q).T @ state_vector("wrench", wrench, 6)
    L = np.linalg.cholesky(M)
    return np.linalg.solve(L.T, np.linalg.solve(L, rhs))


def operational_space_inertia(model: SerialChain, q: ArrayLike, link: int | None = None,
                              point: ArrayLike | None = None, *, rcond: float = 1e-12
                              ) -> NDArray[np.float64]:
    """End-effector inertia ``D = (J M^{-1} J^T)^{-1}`` (3.133).

    Raises ``ValueError`` when ``J M^{-1} J^T`` is singular (a kinematic singularity for a
    6-DOF arm, or fewer than 6 joints): its smallest/largest eigenvalue ratio below ``rcond``.
    """
    J = jacobian(model, q, link, point)
    M = crba(model, q)
    L = np.linalg.cholesky(M)
    X = np.linalg.solve(L, J.T)  # L^{-1} J^T
    A = X.T @ X                  # J M^{-1} J^T
    ev = np.linalg.eigvalsh(A)
    if ev[0] <= rcond * ev[-1]:
        raise ValueError(f"J M^-1 J^T is singular at q={np.asarray(q).tolist()} "
                         f"(eigenvalue ratio {ev[0] / ev[-1]:.3g}); no operational-space inertia")
    D = np.linalg.inv(A)
    return 0.5 * (D + D.T)


def kinetic_energy(model: SerialChain, q: ArrayLike, qd: ArrayLike) -> float:
    """``1/2 qd^T M(q) qd`` (links and rotors)."""
    qd = state_vector("qd", qd, model.n)
    return float(0.5 * qd @ crba(model, q) @ qd)


def potential_energy(model: SerialChain, q: ArrayLike) -> float:
    """Gravitational potential ``-sum_k m_k g . c_k`` (zero at the world origin)."""
    q = state_vector("q", q, model.n)
    c = np.empty((model.n, 3))
    serial_com_positions(model.joints, model.base, model.links, q, c)
    return float(-np.sum(model.masses * (c @ model.gravity)))
