"""Planar n-link revolute chains: kinematics and dynamics kernels (the arms of
thesis §3.4.2).

Conventions (the robots contract, docs/robots.md): joint angles are *relative*; link 1's
absolute angle ``phi_1 = q_1`` is measured counter-clockwise from ``+x`` at the base,
``phi_k = q_1 + ... + q_k``; ``y`` points up and gravity acts along ``-y``. Links are
numbered from ``0`` in the kernels (``link = 0`` is the link next to the base). Each link
``k`` has length ``l_k``, mass ``m_k``, centre of mass at distance ``c_k`` along the link
(the link's local ``x`` axis points from its joint to its tip) and centroidal inertia
``I_k`` about ``z``.

The kernels are numba ``@njit(cache=True)`` functions writing into ``out`` arrays; they
evaluate ``M(q)`` and ``b(q, u) = C(q, u) u + g(q)`` of ``M u' + b = tau`` (thesis
(3.39) with ``h = tau - b``), by projecting the Newton–Euler equations of each link on its
Jacobian (Kane's form), which for a planar chain is exact with no gyroscopic term.
For the RR arm they reduce to the closed forms of §8.3.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from nsmb.robots._checks import as_vector, state_vector
from nsmb.robots.friction import JointFriction

__all__ = [
    "PlanarChain",
    "planar_rr",
    "planar_fk",
    "planar_point_position",
    "planar_point_jacobian",
    "planar_point_jdot_qdot",
    "planar_mass_matrix",
    "planar_bias",
    "planar_gravity",
]


# ----------------------------------------------------------------------------- kernels
@njit(cache=True)
def planar_fk(lengths, base, q, out_pts):
    """Joint positions and tip of a planar chain.

    Parameters
    ----------
    lengths : ndarray (n,)
    base : ndarray (2,)
        Position of joint 1.
    q : ndarray (n,)
        Relative joint angles.
    out_pts : ndarray (n + 1, 2)
        Written: row ``k`` is joint ``k``'s position (row 0 = base), row ``n`` the tip.
    """
    n = lengths.shape[0]
    x = base[0]
    y = base[1]
    phi = 0.0
    out_pts[0, 0] = x
    out_pts[0, 1] = y
    for k in range(n):
        phi += q[k]
        x += lengths[k] * np.cos(phi)
        y += lengths[k] * np.sin(phi)
        out_pts[k + 1, 0] = x
        out_pts[k + 1, 1] = y


@njit(cache=True)
def planar_point_position(lengths, base, q, link, r_local, out_p):
    """Position of the point ``r_local`` (link frame, ``x`` along the link) fixed to ``link``."""
    x = base[0]
    y = base[1]
    phi = 0.0
    for k in range(link):
        phi += q[k]
        x += lengths[k] * np.cos(phi)
        y += lengths[k] * np.sin(phi)
    phi += q[link]
    c = np.cos(phi)
    s = np.sin(phi)
    out_p[0] = x + c * r_local[0] - s * r_local[1]
    out_p[1] = y + s * r_local[0] + c * r_local[1]


@njit(cache=True)
def planar_point_jacobian(lengths, base, q, link, r_local, out_J):
    """Translational Jacobian ``dp/dq`` (2 x n) of a point fixed to ``link``.

    Column ``j <= link`` is ``e_z x (p - o_j)`` with ``o_j`` the position of joint ``j``;
    columns of joints beyond ``link`` are zero. For the RR tip this is ``J_f`` of §8.3.
    ``base`` only shifts positions and does not change the result; it is accepted so the
    signature matches the other kernels.
    """
    n = lengths.shape[0]
    p = np.empty(2)
    planar_point_position(lengths, base, q, link, r_local, p)
    ox = base[0]
    oy = base[1]
    phi = 0.0
    for j in range(n):
        if j <= link:
            out_J[0, j] = -(p[1] - oy)
            out_J[1, j] = p[0] - ox
            phi += q[j]
            ox += lengths[j] * np.cos(phi)
            oy += lengths[j] * np.sin(phi)
        else:
            out_J[0, j] = 0.0
            out_J[1, j] = 0.0


@njit(cache=True)
def planar_point_jdot_qdot(lengths, q, u, link, r_local, out_a):
    """``J'(q, u) u`` of a point fixed to ``link`` (its acceleration when ``u' = 0``).

    ``a = -sum_{i < link} l_i w_i^2 e(phi_i) - w_link^2 R(phi_link) r_local`` with
    ``w_i = u_1 + ... + u_i`` the absolute angular velocity of link ``i``.
    """
    ax = 0.0
    ay = 0.0
    phi = 0.0
    w = 0.0
    for k in range(link):
        phi += q[k]
        w += u[k]
        ax -= lengths[k] * w * w * np.cos(phi)
        ay -= lengths[k] * w * w * np.sin(phi)
    phi += q[link]
    w += u[link]
    c = np.cos(phi)
    s = np.sin(phi)
    ax -= w * w * (c * r_local[0] - s * r_local[1])
    ay -= w * w * (s * r_local[0] + c * r_local[1])
    out_a[0] = ax
    out_a[1] = ay


@njit(cache=True)
def _chain_state(lengths, com, q, u):
    """One pass along the chain, relative to the base: per link ``k`` its CoM position
    ``rel[k]``, the CoM acceleration at ``u' = 0`` ``acc[k]``, and joint ``k``'s position
    ``o[k]``. Returns ``(rel, acc, o)`` (new arrays)."""
    n = lengths.shape[0]
    rel = np.empty((n, 2))
    acc = np.empty((n, 2))
    o = np.empty((n, 2))
    x = 0.0
    y = 0.0
    ax = 0.0
    ay = 0.0
    phi = 0.0
    w = 0.0
    for k in range(n):
        o[k, 0] = x
        o[k, 1] = y
        phi += q[k]
        w += u[k]
        c = np.cos(phi)
        s = np.sin(phi)
        rel[k, 0] = x + com[k] * c
        rel[k, 1] = y + com[k] * s
        acc[k, 0] = ax - com[k] * w * w * c
        acc[k, 1] = ay - com[k] * w * w * s
        x += lengths[k] * c
        y += lengths[k] * s
        ax -= lengths[k] * w * w * c
        ay -= lengths[k] * w * w * s
    return rel, acc, o


@njit(cache=True)
def planar_mass_matrix(lengths, com, masses, inertias, q, out_M):
    """Mass matrix ``M(q)`` (n x n) of a planar chain (§8.3 closed forms for n = 2).

    ``M_jl = sum_{k >= max(j, l)} m_k (c_k - o_j) . (c_k - o_l) + I_k``.
    """
    n = lengths.shape[0]
    rel, acc, o = _chain_state(lengths, com, q, np.zeros(n))
    for j in range(n):
        for ll in range(j, n):
            s = 0.0
            for k in range(ll, n):
                dxj = rel[k, 0] - o[j, 0]
                dyj = rel[k, 1] - o[j, 1]
                dxl = rel[k, 0] - o[ll, 0]
                dyl = rel[k, 1] - o[ll, 1]
                s += masses[k] * (dxj * dxl + dyj * dyl) + inertias[k]
            out_M[j, ll] = s
            out_M[ll, j] = s


@njit(cache=True)
def planar_bias(lengths, com, masses, inertias, g, q, u, out_b):
    """Bias ``b = C(q, u) u + g(q)`` so that ``M u' + b = tau`` (gravity ``g`` along ``-y``).

    ``b_j = sum_{k >= j} m_k (e_z x (c_k - o_j)) . (a_k + g e_y)`` with ``a_k`` the CoM
    acceleration at ``u' = 0``; the rotational terms vanish in the plane. For the RR arm
    this is ``[kappa (2 u1 u2 + u2^2), -kappa u1^2] + g(q)`` with ``kappa = -m2 l1 lc2 s2``.
    ``inertias`` does not enter; it is accepted so all dynamics kernels share a signature.
    """
    n = lengths.shape[0]
    rel, acc, o = _chain_state(lengths, com, q, u)
    for j in range(n):
        s = 0.0
        for k in range(j, n):
            jx = -(rel[k, 1] - o[j, 1])
            jy = rel[k, 0] - o[j, 0]
            s += masses[k] * (jx * acc[k, 0] + jy * (acc[k, 1] + g))
        out_b[j] = s


@njit(cache=True)
def planar_gravity(lengths, com, masses, g, q, out_g):
    """Gravity torque ``g(q)`` alone (the compensation term of (3.136))."""
    n = lengths.shape[0]
    rel, acc, o = _chain_state(lengths, com, q, np.zeros(n))
    for j in range(n):
        s = 0.0
        for k in range(j, n):
            s += masses[k] * g * (rel[k, 0] - o[j, 0])
        out_g[j] = s


# ----------------------------------------------------------------------------- model
@dataclass(frozen=True, eq=False)
class PlanarChain:
    """A planar revolute chain (immutable, picklable); arrays are read-only float64.

    Parameters
    ----------
    lengths : array_like (n,)
        Link lengths (m), ``> 0``.
    com : array_like (n,)
        Distance of each link's centre of mass from its joint, along the link (m).
    masses : array_like (n,)
        Link masses (kg), ``>= 0``.
    inertias : array_like (n,)
        Centroidal moments of inertia about ``z`` (kg m²), ``>= 0``.
    base : array_like (2,)
        Position of joint 1 in the world (m).
    gravity : float
        Magnitude of gravity along ``-y`` (m/s²).
    friction : JointFriction, optional
        Joint friction; ``None`` = frictionless.
    name : str
        Label.
    """

    lengths: NDArray[np.float64]
    com: NDArray[np.float64]
    masses: NDArray[np.float64]
    inertias: NDArray[np.float64]
    base: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    gravity: float = 9.81
    friction: JointFriction | None = None
    name: str = "planar"

    def __post_init__(self) -> None:
        lengths = as_vector("lengths", self.lengths, positive=True)
        n = lengths.shape[0]
        if n < 1:
            raise ValueError("lengths must have at least one link")
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "com", as_vector("com", self.com, n))
        object.__setattr__(self, "masses", as_vector("masses", self.masses, n, nonneg=True))
        object.__setattr__(self, "inertias",
                           as_vector("inertias", self.inertias, n, nonneg=True))
        object.__setattr__(self, "base", as_vector("base", self.base, 2))
        if not np.isfinite(self.gravity):
            raise ValueError(f"gravity must be finite, got {self.gravity!r}")
        object.__setattr__(self, "gravity", float(self.gravity))
        if self.friction is not None:
            if not isinstance(self.friction, JointFriction):
                raise ValueError(f"friction must be a JointFriction or None, got "
                                 f"{type(self.friction).__name__}")
            if self.friction.n != n:
                raise ValueError(f"friction has {self.friction.n} joints, chain has {n}")

    # --------------------------------------------------------------- convenience API
    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.lengths.shape[0])

    def _q(self, q: ArrayLike, name: str = "q") -> NDArray[np.float64]:
        return state_vector(name, q, self.n)

    def _link(self, link: int | None) -> int:
        if link is None:
            return self.n - 1
        if not (isinstance(link, int | np.integer) and 0 <= link < self.n):
            raise ValueError(f"link must be an integer in [0, {self.n - 1}], got {link!r}")
        return int(link)

    def _r(self, r_local: ArrayLike | None, link: int) -> NDArray[np.float64]:
        if r_local is None:
            return np.array([self.lengths[link], 0.0])
        return state_vector("r_local", r_local, 2)

    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        """Joint positions and tip, ``(n + 1, 2)``."""
        out = np.empty((self.n + 1, 2))
        planar_fk(self.lengths, self.base, self._q(q), out)
        return out

    def point(self, q: ArrayLike, link: int | None = None,
              r_local: ArrayLike | None = None) -> NDArray[np.float64]:
        """World position of a point on ``link`` (default: the tip of the last link)."""
        k = self._link(link)
        out = np.empty(2)
        planar_point_position(self.lengths, self.base, self._q(q), k, self._r(r_local, k), out)
        return out

    def jacobian(self, q: ArrayLike, link: int | None = None,
                 r_local: ArrayLike | None = None) -> NDArray[np.float64]:
        """Point Jacobian (2 x n), default the tip (``J_f`` of §8.3)."""
        k = self._link(link)
        out = np.empty((2, self.n))
        planar_point_jacobian(self.lengths, self.base, self._q(q), k, self._r(r_local, k), out)
        return out

    def jdot_qdot(self, q: ArrayLike, u: ArrayLike, link: int | None = None,
                  r_local: ArrayLike | None = None) -> NDArray[np.float64]:
        """``J'(q, u) u`` of a point (default the tip)."""
        k = self._link(link)
        out = np.empty(2)
        planar_point_jdot_qdot(self.lengths, self._q(q), self._q(u, "u"), k,
                               self._r(r_local, k), out)
        return out

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """``M(q)``."""
        out = np.empty((self.n, self.n))
        planar_mass_matrix(self.lengths, self.com, self.masses, self.inertias, self._q(q), out)
        return out

    def bias(self, q: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
        """``C(q, u) u + g(q)`` (friction excluded; see :meth:`friction_torque`)."""
        out = np.empty(self.n)
        planar_bias(self.lengths, self.com, self.masses, self.inertias, self.gravity,
                    self._q(q), self._q(u, "u"), out)
        return out

    def gravity_torque(self, q: ArrayLike) -> NDArray[np.float64]:
        """``g(q)``."""
        out = np.empty(self.n)
        planar_gravity(self.lengths, self.com, self.masses, self.gravity, self._q(q), out)
        return out

    def friction_torque(self, u: ArrayLike) -> NDArray[np.float64]:
        """``tau_f(u)`` (zeros if frictionless)."""
        u = self._q(u, "u")
        if self.friction is None:
            return np.zeros(self.n)
        return self.friction.torque(u)

    def forward_dynamics(self, q: ArrayLike, u: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
        """``u' = M^{-1} (tau - b - tau_f)``."""
        tau = state_vector("tau", tau, self.n)
        rhs = tau - self.bias(q, u) - self.friction_torque(u)
        return np.linalg.solve(self.mass_matrix(q), rhs)

    def energy(self, q: ArrayLike, u: ArrayLike) -> float:
        """Kinetic plus potential energy (potential zero at ``y = base_y``)."""
        q = self._q(q)
        u = self._q(u, "u")
        rel, _, _ = _chain_state(self.lengths, self.com, q, u)
        kin = 0.5 * u @ self.mass_matrix(q) @ u
        return float(kin + self.gravity * np.sum(self.masses * rel[:, 1]))


def planar_rr(l1: float = 0.3, l2: float = 0.3, m1: float = 1.0, m2: float = 1.0, *,
              lc1: float | None = None, lc2: float | None = None,
              I1: float | None = None, I2: float | None = None,
              base: ArrayLike = (0.0, 0.0), gravity: float = 9.81,
              friction: JointFriction | None = None, name: str = "planar_rr") -> PlanarChain:
    """Planar RR arm (the non-fixed grasp's arms with the defaults below).

    Defaults: 0.3 m links, 1 kg each, centre of mass at mid-link, slender-rod inertia
    ``I_k = m_k l_k² / 12`` (0.0075 kg m²), base at the origin.
    """
    lc1 = 0.5 * l1 if lc1 is None else lc1
    lc2 = 0.5 * l2 if lc2 is None else lc2
    I1 = m1 * l1 * l1 / 12.0 if I1 is None else I1
    I2 = m2 * l2 * l2 / 12.0 if I2 is None else I2
    return PlanarChain(lengths=np.array([l1, l2], dtype=float), com=np.array([lc1, lc2]),
                       masses=np.array([m1, m2]), inertias=np.array([I1, I2]),
                       base=np.asarray(base, dtype=float), gravity=gravity, friction=friction,
                       name=name)
