"""Static joint-friction map of the thesis (Sec. 2.7) with a smooth Coulomb option.

(2.32) carries a joint friction vector ``tau_f(theta_dot)``; Sec. 2.7 models each joint as

    tau_f,i = tau_cou1,i * sgn(theta_dot_i) + tau_cou2,i + tau_visc,i * theta_dot_i

(viscous plus asymmetric Coulomb). Chapter 4 uses the smooth form ``tanh(alpha * v)``
for the signum ((4.52)-(4.53)); :class:`JointFriction` offers both (``smoothing`` = alpha,
``0`` = exact signum) and Corke's variant in which the asymmetric offset vanishes at rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from nsmb.robots._checks import as_vector


@njit(cache=True)
def joint_friction_kernel(viscous, coulomb, offset, smoothing, offset_at_rest, u, out):
    """Write ``tau_f(u)`` into ``out`` (Sec. 2.7; smooth signum of (4.52) if ``smoothing > 0``).

    Parameters
    ----------
    viscous, coulomb, offset : ndarray (n,)
        ``tau_visc``, ``tau_cou1`` (symmetric Coulomb level) and ``tau_cou2`` (asymmetric offset).
    smoothing : float
        ``alpha`` of ``tanh(alpha u)``; ``0`` uses the exact signum (``sgn(0) = 0``).
    offset_at_rest : bool
        ``True`` (thesis form): the offset ``tau_cou2`` acts also at ``u = 0``. ``False``
        (Corke): it is scaled like the Coulomb term, so it vanishes at rest.
    u : ndarray (n,)
        Joint velocities.
    out : ndarray (n,)
        Output.
    """
    for i in range(u.shape[0]):
        v = u[i]
        if smoothing > 0.0:
            s = np.tanh(smoothing * v)
        else:
            s = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        off = offset[i] if offset_at_rest else offset[i] * abs(s)
        out[i] = coulomb[i] * s + off + viscous[i] * v


@dataclass(frozen=True, eq=False)
class JointFriction:
    """Per-joint viscous + (asymmetric) Coulomb friction, joint side (Sec. 2.7).

    Parameters
    ----------
    viscous : array_like (n,)
        ``tau_visc`` (N m s/rad), ``>= 0``.
    coulomb : array_like (n,)
        ``tau_cou1`` (N m), ``>= 0``.
    offset : array_like (n,), optional
        ``tau_cou2`` (N m), the asymmetric part; zeros by default.
    smoothing : float
        ``alpha`` (s/rad) of the smooth signum ``tanh(alpha v)``; ``0`` = exact signum.
    offset_at_rest : bool
        Thesis form (``True``) or Corke's zero-at-rest variant (``False``).
    """

    viscous: NDArray[np.float64]
    coulomb: NDArray[np.float64]
    offset: NDArray[np.float64] | None = None
    smoothing: float = 0.0
    offset_at_rest: bool = True

    def __post_init__(self) -> None:
        visc = as_vector("viscous", self.viscous, nonneg=True)
        n = visc.shape[0]
        object.__setattr__(self, "viscous", visc)
        object.__setattr__(self, "coulomb", as_vector("coulomb", self.coulomb, n, nonneg=True))
        off = np.zeros(n) if self.offset is None else self.offset
        object.__setattr__(self, "offset", as_vector("offset", off, n))
        if not (np.isfinite(self.smoothing) and self.smoothing >= 0.0):
            raise ValueError(f"smoothing must be finite and >= 0, got {self.smoothing!r}")
        object.__setattr__(self, "smoothing", float(self.smoothing))
        object.__setattr__(self, "offset_at_rest", bool(self.offset_at_rest))

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.viscous.shape[0])

    def torque(self, u: ArrayLike, out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Friction torque ``tau_f(u)`` (it enters (2.32) on the left: ``M u' + ... + tau_f``)."""
        u = np.ascontiguousarray(u, dtype=np.float64)
        if u.shape != (self.n,):
            raise ValueError(f"u must have shape ({self.n},), got {u.shape}")
        if out is None:
            out = np.empty(self.n)
        joint_friction_kernel(self.viscous, self.coulomb, self.offset, self.smoothing,
                              self.offset_at_rest, u, out)
        return out

    @classmethod
    def zeros(cls, n: int) -> JointFriction:
        """Frictionless joints."""
        return cls(np.zeros(n), np.zeros(n))
