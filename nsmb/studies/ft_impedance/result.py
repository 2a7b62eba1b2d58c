"""The recorded closed loop of the ch. 2 studies (:class:`ArmRun`), what the reports read."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

__all__ = ["ArmRun", "xi_tilde_of"]


def xi_tilde_of(xi: Array, q_de: Array) -> Array:
    """``Ξ̃ = 𝔗Ξ`` with ``𝔗 = diag(I₃, ½Eᵀ(η_de, ε_de))`` (2.74), ``Eᵀ = ηI + S(ε)``."""
    xi = np.asarray(xi, dtype=np.float64)
    eta, eps = q_de[0], np.asarray(q_de[1:], dtype=np.float64)
    out = xi.copy()
    out[3:] = 0.5 * (eta * xi[3:] + np.cross(eps, xi[3:]))
    return out


@dataclass
class ArmRun:
    """Recorded closed loop, one row per controller evaluation.

    On the engine (:mod:`nsmb.studies.ft_impedance.engine`) row ``k`` is step ``k``'s
    evaluation at ``(t_k + h/2, q_M,k, u_A,k)``; the step boundaries' states are in
    ``meta["q_steps"]``, ``meta["u_steps"]`` (``m + 1`` rows).

    Attributes
    ----------
    t : (m,) ndarray
    q, u : (m, n) ndarray
        Joint positions and velocities where the controller is evaluated.
    tau, tau_cmd : (m, n) ndarray
        Applied (saturated) and commanded torque.
    F_e : (m, 6) ndarray
        Wrench on the wall (sensor reading).
    r_e, r_d : (m, 3) ndarray
        Task position ``[φ, ψ1, ψ2]`` and its reference.
    f_n, f_d : (m,) ndarray
        Measured normal force ``f_r,n`` and reference ``f_d,n``.
    q_e, q_d, q_de : (m, 4) ndarray
        Actual (sign-continuous), desired and error quaternion.
    u_task : (m, 6) ndarray
        The controller's task acceleration ``u = [u_r; u_φ]`` of (2.56), (2.53).
    xi : (m,) ndarray
        ``‖Ξ‖`` (2.70)–(2.71), see ``xi_vec``.
    xi_vec : (m, 6) ndarray
        ``Ξ = 𝕁θ̈ + 𝕁̇θ̇ − u`` with the plant's true acceleration (2.70), task order
        ``[n, t1, t2, ω]``, from the step's mean acceleration ``(u_E − u_A)/h`` (a
        continuous-time oracle uses the pointwise ``θ̈``). It equals ``θ̈`` with smooth
        friction and, under set-valued Coulomb friction (where ``θ̈`` is a measure),
        carries the friction impulse of the step divided by ``h``.
    xi_tilde : (m, 6) ndarray
        ``Ξ̃ = 𝔗Ξ``, ``𝔗 = diag(I₃, ½Eᵀ(η_de, ε_de))`` (2.74), the perturbation of the
        error dynamics (2.72)–(2.73).
    saturated : (m,) bool ndarray
    guard_count : int
        Controller evaluations with the ``η_de`` guard active.
    friction_unconverged : int
        Steps whose per-step problem (the wall and the joint friction rows) did not reach
        its tolerance.
    wall_s : float
        Loop wall time.
    """

    t: Array
    q: Array
    u: Array
    tau: Array
    tau_cmd: Array
    F_e: Array
    r_e: Array
    r_d: Array
    f_n: Array
    f_d: Array
    q_e: Array
    q_d: Array
    q_de: Array
    u_task: Array
    xi: Array
    xi_vec: Array
    xi_tilde: Array
    saturated: NDArray[np.bool_]
    guard_count: int = 0
    friction_unconverged: int = 0
    wall_s: float = 0.0
    meta: dict = field(default_factory=dict)

    def every(self, stride: int) -> ArmRun:
        """Every ``stride``-th row (the step-boundary states of ``meta`` are kept whole)."""
        if int(stride) < 1:
            raise ValueError(f"stride must be >= 1, got {stride}")
        kw = {k: (v[::int(stride)].copy() if isinstance(v, np.ndarray) else v)
              for k, v in self.__dict__.items()}
        kw["meta"] = dict(self.meta, every=int(stride))
        return ArmRun(**kw)

    def save(self, path: str) -> None:
        """Write all arrays to ``path`` (.npz), with the step boundaries' ``q_steps``,
        ``u_steps`` when the run has them."""
        arrays = {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}
        arrays |= {k: self.meta[k] for k in ("q_steps", "u_steps") if k in self.meta}
        np.savez_compressed(path, **arrays, guard_count=self.guard_count,
                            friction_unconverged=self.friction_unconverged, wall_s=self.wall_s)
