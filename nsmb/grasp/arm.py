"""What the fixed-grasp controller and simulator need from a 6-DOF arm (thesis (3.1)–(3.5)).

Any arm model plugs in through :class:`ArmModel`; :mod:`nsmb.studies.fixed_grasp.arm_adapters`
wraps the robot models of ``nsmb.robots``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass
class ArmEval:
    """One evaluation of an arm at (q, q̇), all in world coordinates.

    Attributes
    ----------
    chi, R : ndarray
        Grasp-frame origin (3,) and orientation (3×3).
    J : ndarray (6×n)
        Geometric Jacobian, ``[χ̇; ω] = J q̇`` (3.1).
    Jdqd : ndarray (6,)
        J̇ q̇.
    M : ndarray (n×n)
        Joint-space mass matrix.
    b : ndarray (n,)
        ``C(q, q̇) q̇ + g(q)``, so that ``M q̈ + b = τ − Jᵀ h`` (3.3).
    """

    chi: Array
    R: Array
    J: Array
    Jdqd: Array
    M: Array
    b: Array


@runtime_checkable
class ArmModel(Protocol):
    """A serial arm whose grasp frame is the last frame."""

    n_joints: int

    def evaluate(self, q: Array, u: Array) -> ArmEval:
        """Kinematics and dynamics at (q, q̇)."""
        ...
