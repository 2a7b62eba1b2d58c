"""Unit quaternions and the orientation-error kinematics of thesis ch. 2.

Conventions (thesis (2.16)–(2.31)): a unit quaternion is
``q = [eta, eps]`` with ``eta = cos(gamma/2)`` and ``eps = beta sin(gamma/2)`` (2.16);
``R(q)`` is the Rodrigues formula (2.22) (an active rotation, ``R(q) = R(-q)``);
angular velocities are base-frame (spatial), ``q_dot = 1/2 T(q) omega`` (2.18)
``= 1/2 [0; omega] ⊗ q``.

The controller's orientation error is the base-frame quaternion
``q_de = q_d ⊗ q_e*`` (the quaternion of ``R_d R_e^T``), whose rates are
(2.29)–(2.31). All functions take and return float64 ndarrays and allocate their
result; they are small and called once per controller evaluation.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

__all__ = [
    "skew",
    "quat_mul",
    "quat_conj",
    "quat_error",
    "quat_normalize",
    "rot_from_quat",
    "quat_from_rot",
    "quat_from_rot_into",
    "quat_align",
    "quat_rate",
    "T_mat",
    "E_mat",
    "E_inv_T",
    "error_rates",
    "error_accel",
    "sig",
]


def _vec(x: ArrayLike, n: int, name: str) -> Array:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a}")
    return a


def sig(x: ArrayLike, alpha: float) -> Array | float:
    r"""Signed power ``sig(x)^alpha = |x|^alpha sgn(x)`` (2.48), componentwise (``Sig``).

    Continuous for ``alpha > 0``, odd, exactly 0 at 0 (``sgn(0) = 0``), never NaN for
    finite input: it never raises a negative number to a fractional power and never
    divides by ``|x|``.

    Parameters
    ----------
    x : float or array_like
        Argument.
    alpha : float
        Exponent, ``alpha > 0``.
    """
    if not alpha > 0.0:
        raise ValueError(f"alpha must be > 0, got {alpha}")
    a = np.asarray(x, dtype=np.float64)
    out = np.sign(a) * np.abs(a) ** alpha
    if out.ndim == 0:
        return float(out)
    return out


def skew(x: ArrayLike) -> Array:
    """Skew-symmetric matrix ``S(x)`` with ``S(x) y = x × y`` (thesis §2.2, (2.12))."""
    x = np.asarray(x, dtype=np.float64)
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def quat_mul(q1: ArrayLike, q2: ArrayLike) -> Array:
    """Quaternion product ``q1 ⊗ q2 = [e1 e2 - ε1·ε2; e1 ε2 + e2 ε1 + ε1 × ε2]`` (as in (2.18),
    (2.25)–(2.26))."""
    q1 = np.asarray(q1, dtype=np.float64)
    q2 = np.asarray(q2, dtype=np.float64)
    e1, v1 = q1[0], q1[1:]
    e2, v2 = q2[0], q2[1:]
    out = np.empty(4)
    out[0] = e1 * e2 - v1 @ v2
    out[1:] = e1 * v2 + e2 * v1 + np.cross(v1, v2)
    return out


def quat_conj(q: ArrayLike) -> Array:
    """Conjugate ``q* = [eta, -eps]``."""
    q = np.asarray(q, dtype=np.float64)
    return np.concatenate(([q[0]], -q[1:]))


def quat_normalize(q: ArrayLike) -> Array:
    """``q / ||q||``; raises ``ValueError`` for a zero or non-finite quaternion."""
    q = _vec(q, 4, "q")
    n = np.linalg.norm(q)
    if n == 0.0:
        raise ValueError("q must be nonzero, got the zero quaternion")
    return q / n


def quat_error(q_d: ArrayLike, q_e: ArrayLike) -> Array:
    """Base-frame orientation error ``q_de = q_d ⊗ q_e*`` (the quaternion of ``R_d R_e^T``,
    Prop. 2.14).

    Its scalar part equals (2.25), ``eta_de = eta_e eta_d + eps_e·eps_d``; its vector
    part is ``eps_de = R_e eps^e_de = eta_e eps_d - eta_d eps_e + S(eps_e) eps_d``,
    the vector that Prop. 2.14 drives to zero.
    """
    return quat_mul(q_d, quat_conj(q_e))


def rot_from_quat(q: ArrayLike) -> Array:
    """Rotation matrix from a unit quaternion, Rodrigues (2.22).

    ``R = (eta^2 - eps·eps) I + 2 eps eps^T + 2 eta S(eps)``.
    """
    q = np.asarray(q, dtype=np.float64)
    eta, eps = q[0], q[1:]
    return (eta * eta - eps @ eps) * np.eye(3) + 2.0 * np.outer(eps, eps) + 2.0 * eta * skew(eps)


def quat_from_rot(R: ArrayLike, prev: ArrayLike | None = None) -> Array:
    """Unit quaternion of a rotation matrix (Shepperd's method), inverse of (2.22).

    Parameters
    ----------
    R : (3, 3) array_like
        Rotation matrix.
    prev : (4,) array_like, optional
        A previous sample; the sign of the result is chosen so that ``q·prev >= 0``
        (the sign branch stays continuous from sample to sample). Without it ``eta >= 0``.
    """
    R = np.asarray(R, dtype=np.float64)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ValueError(f"R must be a finite 3x3 matrix, got shape {R.shape}")
    # writable C float64 arrays: the same specialization as the compiled loop's call
    p = np.array([1.0, 0.0, 0.0, 0.0] if prev is None else _vec(prev, 4, "prev"), order="C")
    out = np.empty(4)
    quat_from_rot_into(np.array(R, dtype=np.float64, order="C"), p, out)
    return out


@njit(cache=True)
def quat_from_rot_into(R, prev, out):
    """Shepperd's method into ``out`` (4,), sign chosen so that ``out·prev >= 0`` (numba).

    The kernel behind :func:`quat_from_rot`, shared with the compiled FT-HIC law
    :func:`nsmb.control.fthic_law.fthic_law`; ``R`` is not checked here.
    """
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    k = 0
    best = tr
    for i in range(3):
        if R[i, i] > best:
            best = R[i, i]
            k = i + 1
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        out[0] = 0.25 * s
        out[1] = (R[2, 1] - R[1, 2]) / s
        out[2] = (R[0, 2] - R[2, 0]) / s
        out[3] = (R[1, 0] - R[0, 1]) / s
    elif k == 1:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        out[0] = (R[2, 1] - R[1, 2]) / s
        out[1] = 0.25 * s
        out[2] = (R[0, 1] + R[1, 0]) / s
        out[3] = (R[0, 2] + R[2, 0]) / s
    elif k == 2:
        s = 2.0 * np.sqrt(1.0 - R[0, 0] + R[1, 1] - R[2, 2])
        out[0] = (R[0, 2] - R[2, 0]) / s
        out[1] = (R[0, 1] + R[1, 0]) / s
        out[2] = 0.25 * s
        out[3] = (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 - R[0, 0] - R[1, 1] + R[2, 2])
        out[0] = (R[1, 0] - R[0, 1]) / s
        out[1] = (R[0, 2] + R[2, 0]) / s
        out[2] = (R[1, 2] + R[2, 1]) / s
        out[3] = 0.25 * s
    nrm = np.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2 + out[3] ** 2)
    dot = 0.0
    for i in range(4):
        out[i] /= nrm
        dot += out[i] * prev[i]
    if dot < 0.0:
        for i in range(4):
            out[i] = -out[i]



def quat_align(q: ArrayLike, prev: ArrayLike) -> Array:
    """``q`` or ``-q``, whichever has ``q·prev >= 0`` (same rotation, continuous sign)."""
    q = np.asarray(q, dtype=np.float64)
    return -q if q @ np.asarray(prev, dtype=np.float64) < 0.0 else q.copy()


def T_mat(q: ArrayLike) -> Array:
    """``T(q) = [-eps^T; eta I - S(eps)]`` (4×3), so ``q_dot = 1/2 T(q) omega`` (2.18)."""
    q = np.asarray(q, dtype=np.float64)
    return np.vstack((-q[1:][None, :], E_mat(q[0], q[1:])))


def quat_rate(q: ArrayLike, omega: ArrayLike) -> Array:
    """Quaternion kinematics (2.18): ``q_dot = 1/2 T(q) omega`` with spatial ``omega``."""
    return 0.5 * T_mat(q) @ np.asarray(omega, dtype=np.float64)


def E_mat(eta: float, eps: ArrayLike) -> Array:
    """``E(eta, eps) = eta I - S(eps)`` (2.18); ``E^T E = I - eps eps^T`` (2.19)."""
    return eta * np.eye(3) - skew(eps)


def E_inv_T(eta: float, eps: ArrayLike) -> Array:
    """Inverse transpose ``E^{-T} = eta I - S(eps) + eps eps^T / eta`` (2.96).

    Valid for a unit quaternion with ``eta != 0``; raises ``ValueError`` at ``eta = 0``
    (the controller guards this case itself: ``|eta_de| < 0.05`` is replaced by ``±0.05``).
    """
    if eta == 0.0:
        raise ValueError("eta must be nonzero for E^{-T} (2.96), got 0")
    eps = np.asarray(eps, dtype=np.float64)
    return eta * np.eye(3) - skew(eps) + np.outer(eps, eps) / eta


def error_rates(q_de: ArrayLike, omega_d: ArrayLike, omega_e: ArrayLike) -> tuple[float, Array]:
    """Rates of ``q_de = q_d ⊗ q_e*``, (2.29)–(2.30).

    Returns
    -------
    eta_dot : float
        ``-1/2 eps_de^T (omega_d - omega_e)`` (2.29).
    eps_dot : (3,) ndarray
        ``1/2 E omega_d - 1/2 E^T omega_e`` with ``E = E(eta_de, eps_de)`` (2.30).
    """
    q_de = np.asarray(q_de, dtype=np.float64)
    omega_d = np.asarray(omega_d, dtype=np.float64)
    omega_e = np.asarray(omega_e, dtype=np.float64)
    eta, eps = q_de[0], q_de[1:]
    E = E_mat(eta, eps)
    eta_dot = -0.5 * eps @ (omega_d - omega_e)
    eps_dot = 0.5 * E @ omega_d - 0.5 * E.T @ omega_e
    return float(eta_dot), eps_dot


def error_accel(
    q_de: ArrayLike,
    omega_d: ArrayLike,
    omega_d_dot: ArrayLike,
    omega_e: ArrayLike,
    omega_e_dot: ArrayLike,
) -> Array:
    """Second derivative of ``eps_de``, (2.31).

    ``eps_ddot = 1/2 (E_dot omega_d + E omega_d_dot - E_dot^T omega_e - E^T omega_e_dot)``,
    ``E_dot = eta_dot I - S(eps_dot)``.
    """
    q_de = np.asarray(q_de, dtype=np.float64)
    eta_dot, eps_dot = error_rates(q_de, omega_d, omega_e)
    E = E_mat(q_de[0], q_de[1:])
    Ed = E_mat(eta_dot, eps_dot)
    return 0.5 * (
        Ed @ np.asarray(omega_d, dtype=np.float64)
        + E @ np.asarray(omega_d_dot, dtype=np.float64)
        - Ed.T @ np.asarray(omega_e, dtype=np.float64)
        - E.T @ np.asarray(omega_e_dot, dtype=np.float64)
    )
