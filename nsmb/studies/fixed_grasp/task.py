"""Commanded task of thesis §3.4.1 (this project's choice; the thesis gives no
profiles): object motion, squeeze profile, force command.

0 ≤ t ≤ T_free: z_oc cubic Hermite from z0 (rest) to z1 with end velocity v1 (< 0, contact at a
nonzero speed), ϑ_oc quintic 0 → ϑ1 (zero end rates, rotation about y_w); afterwards the
contact force f_c is encoded as a commanded penetration z_oc = x_env,z + f_c,z / s_env (§8.4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def smoothstep5(s: float) -> tuple[float, float, float]:
    """σ5(s) = 10s³ − 15s⁴ + 6s⁵ on [0, 1] (clamped) and its first two derivatives in s."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (
        10 * s**3 - 15 * s**4 + 6 * s**5,
        30 * s**2 - 60 * s**3 + 30 * s**4,
        60 * s - 180 * s**2 + 120 * s**3,
    )


@dataclass(frozen=True)
class FixedGraspTask:
    """Commanded object trajectory x_oc = [χ_oc; φ_oc] (ZYX) and desired squeeze f_Id(t)."""

    chi0: tuple[float, float, float] = (0.35, 0.0, 0.55)
    z1: float = 0.50
    v1: float = -0.02
    theta1: float = np.deg2rad(30.0)
    t_free: float = 0.5
    x_env_z: float = 0.5
    s_env: float = 1e4
    f_contact: float = 5.0
    f_squeeze: float = 5.0
    t_squeeze: float = 0.1

    def __post_init__(self) -> None:
        if not self.t_free > 0:
            raise ValueError(f"t_free must be > 0, got {self.t_free}")
        if not self.t_squeeze > 0:
            raise ValueError(f"t_squeeze must be > 0, got {self.t_squeeze}")

    def commanded(self, t: float) -> tuple[Array, Array, Array]:
        """x_oc, ẋ_oc, ẍ_oc (6,) each: position, ZYX angles and their rates."""
        x = np.array([*self.chi0, 0.0, 0.0, 0.0])
        xd = np.zeros(6)
        xdd = np.zeros(6)
        T = self.t_free
        if t < T:
            s = max(t, 0.0) / T
            z0 = self.chi0[2]
            # cubic Hermite with v0 = 0
            h00, h01, h11 = 2 * s**3 - 3 * s**2 + 1, -2 * s**3 + 3 * s**2, s**3 - s**2
            d00, d01, d11 = 6 * s**2 - 6 * s, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
            e00, e01, e11 = 12 * s - 6, -12 * s + 6, 6 * s - 2
            x[2] = h00 * z0 + h01 * self.z1 + h11 * T * self.v1
            xd[2] = (d00 * z0 + d01 * self.z1 + d11 * T * self.v1) / T
            xdd[2] = (e00 * z0 + e01 * self.z1 + e11 * T * self.v1) / T**2
            sig, dsig, ddsig = smoothstep5(s)
            x[4], xd[4], xdd[4] = (
                self.theta1 * sig,
                self.theta1 * dsig / T,
                self.theta1 * ddsig / T**2,
            )
        else:
            x[2] = self.x_env_z - self.f_contact / self.s_env
            x[4] = self.theta1
        return x, xd, xdd

    def squeeze(self, t: float) -> float:
        """Desired internal (compression) force f_Id(t) = f · σ5(min(t / t_squeeze, 1)) (N)."""
        return self.f_squeeze * smoothstep5(t / self.t_squeeze)[0]
