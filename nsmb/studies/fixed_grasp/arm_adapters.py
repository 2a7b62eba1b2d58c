"""Adapter: a :class:`nsmb.robots.serial.SerialChain` as a fixed-grasp :class:`ArmModel`.

Calls the numba kernels of ``nsmb.robots.kernels`` directly into preallocated arrays (one
``evaluate`` per arm per step in the hot loop). The grasp frame is the tool frame of the last link.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nsmb.grasp.arm import ArmEval
from nsmb.robots.kernels import (
    serial_fk,
    serial_mass_bias,
    serial_point_jacobian,
    serial_point_jdot_qdot,
)
from nsmb.robots.serial import SerialChain

Array = NDArray[np.float64]


class SerialChainArm:
    """Fixed-grasp view of a robots-room serial chain (frictionless, as in thesis (3.3))."""

    def __init__(self, chain: SerialChain) -> None:
        self.chain = chain
        self.n_joints = chain.n
        self._link = chain.n - 1
        self._r = np.ascontiguousarray(chain.tool[:3, 3], dtype=float)
        self._tool = np.asarray(chain.tool, dtype=float)
        self._T = np.empty((chain.n + 1, 4, 4))
        # writable copies of the chain's frozen arrays: a read-only array is another numba type,
        # so the kernels would compile a second time for these calls
        self._joints, self._base, self._links = (np.array(a, dtype=float)
                                                 for a in (chain.joints, chain.base,
                                                           chain.links))
        self._armature = np.array(chain.armature, dtype=float)
        self._gravity = np.array(chain.gravity, dtype=float)

    def evaluate(self, q: Array, u: Array) -> ArmEval:
        n = self.n_joints
        q = np.array(q, dtype=np.float64)  # writable copies (one numba type for the kernels)
        u = np.array(u, dtype=np.float64)
        if q.shape != (n,) or u.shape != (n,):
            raise ValueError(f"q and u must have shape ({n},), got {q.shape}, {u.shape}")
        J, a, M, b = np.empty((6, n)), np.empty(6), np.empty((n, n)), np.empty(n)
        jt, base, links = self._joints, self._base, self._links
        serial_fk(jt, base, q, self._T)
        Te = self._T[-1] @ self._tool
        serial_point_jacobian(jt, base, q, self._link, self._r, J)
        serial_point_jdot_qdot(jt, base, links, q, u, self._link, self._r, a)
        serial_mass_bias(jt, base, links, self._armature, self._gravity, q, u, M, b)
        return ArmEval(chi=Te[:3, 3].copy(), R=Te[:3, :3].copy(), J=J, Jdqd=a, M=M, b=b)


def robots_arm_pair() -> tuple[SerialChainArm, SerialChainArm]:
    """The §9.2 pair from ``nsmb.robots.models.coop_arm_pair``."""
    from nsmb.robots.models import coop_arm_pair

    a1, a2 = coop_arm_pair()
    return SerialChainArm(a1), SerialChainArm(a2)
