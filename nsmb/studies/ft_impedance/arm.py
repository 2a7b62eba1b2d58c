"""The plant of the ch. 2 studies and the controller's model of it.

* :class:`CompliantWall`: the compliant unilateral wall (2.33)–(2.35), read with the sign
  that fits ``f_d,n = −10`` N and (2.58)–(2.59) (literally, (2.34) is the reaction on the
  end-effector): the sensor reports the wrench the end-effector exerts on the surface,
  ``F_e = [k_e min(h, 0) n; 0]`` with ``h = n·p_e + a4`` (a Kelvin–Voigt surface with
  damping ``b = 0`` by default), and the robot feels ``−F_e`` in (2.32):
  ``M(θ) θ̈ + C θ̇ + τ_f(θ̇) + g = τ − Jᵀ F_e``;
* :class:`SerialArmModel`: the controller's model (``M̂, Ĉ, ĝ, τ̂_f``) of a serial chain;
* :func:`perturbed_chain`: the seeded "50 %" uncertainty of that model.

The closed loop runs on the engine (:mod:`nsmb.studies.ft_impedance.engine`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from nsmb.robots import SerialChain
from nsmb.robots.dynamics import fk, jacobian, jdot_qdot, mass_bias

Array = NDArray[np.float64]

__all__ = ["CompliantWall", "SerialArmModel", "perturbed_chain"]


@dataclass(frozen=True)
class CompliantWall:
    """Unilateral compliant plane ``h = n·p + a4`` (2.33), force (2.34) as the force on the surface,
    ``k_e min(h, 0) n``.

    Parameters
    ----------
    normal : (3,) array_like
        Outward unit normal ``n`` (free space is ``h > 0``).
    a4 : float
        Plane offset: the surface is ``n·p = −a4`` (thesis (2.107): ``y = −0.6`` m).
    k_e : float
        Stiffness (N/m), ``> 0``.
    damping : float
        Kelvin–Voigt damper (N s/m), ``>= 0``; 0 is the thesis model. The force never pulls.
    """

    normal: tuple = (0.0, 1.0, 0.0)
    a4: float = 0.6
    k_e: float = 1e5
    damping: float = 0.0
    n_vec: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=np.float64)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or abs(np.linalg.norm(n) - 1) > 1e-12:
            raise ValueError(f"normal must be a unit 3-vector, got {self.normal}")
        if not (np.isfinite(self.k_e) and self.k_e > 0):
            raise ValueError(f"k_e must be finite and > 0, got {self.k_e}")
        if not (np.isfinite(self.damping) and self.damping >= 0):
            raise ValueError(f"damping must be finite and >= 0, got {self.damping}")
        if not np.isfinite(self.a4):
            raise ValueError(f"a4 must be finite, got {self.a4}")
        object.__setattr__(self, "n_vec", n)

    def gap(self, p: Array) -> float:
        """``h = φ(p) = n·p + a4`` (positive in free space)."""
        return float(self.n_vec @ p + self.a4)

    def wrench(self, p: Array, p_dot: Array) -> Array:
        """``F_e`` (6,): the wrench on the surface, ``[k_e min(h,0) n + damper; 0]``."""
        out = np.zeros(6)
        h = self.gap(p)
        if h < 0.0:
            f = min(self.k_e * h + self.damping * float(self.n_vec @ p_dot), 0.0)
            out[:3] = f * self.n_vec
        return out


class SerialArmModel:
    """:class:`nsmb.control.ft_impedance.ArmModel` for a :class:`SerialChain`.

    The end-effector point is the tool frame (frame 6 origin for the Puma, no tool offset: the
    thesis
    does not give one).

    Parameters
    ----------
    chain : SerialChain
        The model the controller believes (perturbed or exact).
    compensate_friction : bool
        Include the chain's joint friction ``τ̂_f``; the thesis's uncertain studies don't.
    """

    def __init__(self, chain: SerialChain, compensate_friction: bool = False) -> None:
        self.chain = chain
        self.n = chain.n
        self.compensate_friction = bool(compensate_friction) and chain.friction is not None
        self._zeros = np.zeros(chain.n)

    def dynamics(self, q: Array, u: Array) -> tuple[Array, Array]:
        """``(M̂, Ĉθ̇ + ĝ)``."""
        return mass_bias(self.chain, q, u)

    def kinematics(self, q: Array, u: Array) -> tuple[Array, Array, Array, Array]:
        """``(p_e, R_e, J, J̇θ̇)`` in the base frame."""
        T = fk(self.chain, q)[-1] @ self.chain.tool
        return (T[:3, 3].copy(), T[:3, :3].copy(), jacobian(self.chain, q),
                jdot_qdot(self.chain, q, u))

    def friction(self, u: Array) -> Array:
        """``τ̂_f(θ̇)`` or zeros."""
        if self.compensate_friction:
            return self.chain.friction.torque(u)
        return self._zeros


def perturbed_chain(chain: SerialChain, level: float, seed: int) -> SerialChain:
    """The controller's model with ``50 %``-type uncertainty (independent factors
    ``U[0.5, 1.5]`` per mass, centre-of-mass component and inertia; the thesis does not define it).

    Each link's mass, each component of its centre of mass and its inertia tensor are
    multiplied by independent factors ``s ~ U[1 − level, 1 + level]`` from
    ``numpy.random.default_rng(seed)``. Armature and kinematics are unchanged.
    """
    if not (np.isfinite(level) and 0.0 <= level < 1.0):
        raise ValueError(f"level must be in [0, 1), got {level}")
    if level == 0.0:
        return chain
    rng = np.random.default_rng(seed)
    n = chain.n
    s_m = rng.uniform(1 - level, 1 + level, n)
    s_c = rng.uniform(1 - level, 1 + level, (n, 3))
    s_i = rng.uniform(1 - level, 1 + level, n)
    return chain.replace(masses=chain.masses * s_m, com=chain.com * s_c,
                         inertia=chain.inertia * s_i[:, None, None],
                         name=f"{chain.name}-perturbed{level:g}-seed{seed}")
