"""Grasped rigid object (thesis (3.8)–(3.9)) and the Kelvin–Voigt environment (3.119)–(3.121).

Object: Newton–Euler equations in twist coordinates ``ν_o = [χ̇_o; ω_o]`` (equivalent to
(3.8)–(3.9)),
``diag(m_o I, I_o^w) ν̇_o + [0; ω_o × I_o^w ω_o] = J_oᵀ h + [m_o g; 0] − h_ext``.
Environment: frictionless plane ``z = z_env`` touched by the sphere bottom; ``h_ext`` is the
wrench the object applies to the environment (negative z-force while pressing), (3.119).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nsmb.grasp.so3 import cross

Array = NDArray[np.float64]
GRAVITY = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class SphereObject:
    """Solid sphere (§3.4.1: r = 0.1 m, m = 0.1 kg), I_o^b = (2/5) m r² I."""

    radius: float = 0.1
    mass: float = 0.1

    def __post_init__(self) -> None:
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"radius must be > 0, got {self.radius}")
        if not (np.isfinite(self.mass) and self.mass > 0):
            raise ValueError(f"mass must be > 0, got {self.mass}")

    @property
    def inertia_body(self) -> Array:
        return 0.4 * self.mass * self.radius**2 * np.eye(3)

    def mass_matrix(self, R: Array) -> Array:
        """M_o = diag(m_o I_3, R I_o^b Rᵀ) (6×6)."""
        M = np.zeros((6, 6))
        M[:3, :3] = self.mass * np.eye(3)
        M[3:, 3:] = R @ self.inertia_body @ R.T
        return M

    def free_wrench(self, R: Array, w: Array, h_ext: Array, g: Array = GRAVITY) -> Array:
        """w_o = [m_o g; −ω × I_o^w ω] − h_ext, so that M_o ν̇_o = J_oᵀ h + w_o."""
        Iw = R @ self.inertia_body @ R.T
        return np.concatenate([self.mass * g, -cross(w, Iw @ w)]) - h_ext


@dataclass(frozen=True)
class KelvinVoigtPlane:
    """Compliant plane ``z = z_env`` below a sphere (thesis (3.119)–(3.121)).

    ``h_ext = Σ S_env (x_o − x_env) + Σ B_env ẋ_o`` with Σ = diag(0, 0, σ, 0, 0, 0), σ = 1 iff the
    sphere bottom is at or below the plane. ``clamp=True`` forbids a pulling damper (h_ext,z ≤ 0).
    """

    z_env: float = 0.4
    stiffness: float = 1e4
    damping: float = 1.0
    radius: float = 0.1
    clamp: bool = False

    def __post_init__(self) -> None:
        if not (np.isfinite(self.stiffness) and self.stiffness > 0):
            raise ValueError(f"stiffness (s_env) must be > 0, got {self.stiffness}")
        if not (np.isfinite(self.damping) and self.damping >= 0):
            raise ValueError(f"damping (b_env) must be >= 0, got {self.damping}")

    @property
    def x_env_z(self) -> float:
        """Object-centre height at first contact, x_env,z = z_env + r_o."""
        return self.z_env + self.radius

    def in_contact(self, z_o: float) -> bool:
        return z_o - self.radius <= self.z_env

    def wrench(self, z_o: float, zdot_o: float) -> Array:
        """h_ext (6,) on the environment for the actual object state (3.119)."""
        h = np.zeros(6)
        if self.in_contact(z_o):
            fz = self.stiffness * (z_o - self.x_env_z) + self.damping * zdot_o
            h[2] = min(fz, 0.0) if self.clamp else fz
        return h

    def commanded_wrench(self, z_oc: float, zdot_oc: float) -> Array:
        """h_ext,c of (3.120) from the commanded object trajectory (same model, Σ from z_oc)."""
        return self.wrench(z_oc, zdot_oc)

    def command_height(self, f_z: float) -> float:
        """Commanded centre height encoding a contact force f_z (< 0 presses) through (3.120),
        since (3.124) is homogeneous."""
        return self.x_env_z + f_z / self.stiffness
