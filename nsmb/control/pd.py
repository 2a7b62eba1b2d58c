"""PD control with gravity compensation, thesis (3.136).

    τ_i = K_p,i (q_ref,i − q_i) + K_d,i (q̇_ref,i − q̇_i) + g_i(q_i),   i ∈ {1, 3}

applied to every actuated joint of a model whose generalized coordinates also contain
unactuated ones (the disk of the non-fixed grasp). ``g_i`` is the gravity torque of
manipulator ``i`` alone, supplied by the caller (robot model or closed form), so the
arm's own weight is cancelled and the contact forces are what the PD law balances.

The reference is piecewise constant in time: a base value plus steps that switch on at
given times (the "step reference on the second link of the first manipulator" of §3.4.2).
The engine calls the controller once per step at the midpoint ``t_M`` (zero-order hold,
spec §11 #13), so a step at ``t_s`` acts from the first step with ``t_M ≥ t_s``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.control.base import Sensors

_Arr = NDArray[np.float64]


@dataclass(frozen=True)
class StepReference:
    """Piecewise-constant joint reference ``q_ref(t) = q0 + Σ_{t ≥ t_s} Δ``, ``q̇_ref = 0``.

    Parameters
    ----------
    q0 : array_like, shape (n_j,)
        Reference before any step (rad).
    steps : sequence of (t_s, j, delta)
        At ``t ≥ t_s`` the reference of actuated joint number ``j`` (position in ``q0``)
        is shifted by ``delta`` (rad).
    """

    q0: tuple[float, ...]
    steps: tuple[tuple[float, int, float], ...] = ()

    def __post_init__(self) -> None:
        q0 = tuple(float(x) for x in np.asarray(self.q0, dtype=float).ravel())
        if not all(np.isfinite(q0)):
            raise ValueError(f"StepReference.q0 must be finite, got {q0!r}")
        steps = []
        for item in self.steps:
            t_s, j, delta = item
            if not (0 <= int(j) < len(q0)):
                raise ValueError(f"StepReference step joint {j!r} is outside 0..{len(q0) - 1}")
            if not (np.isfinite(t_s) and np.isfinite(delta)):
                raise ValueError(f"StepReference step {item!r} must be finite")
            steps.append((float(t_s), int(j), float(delta)))
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "steps", tuple(steps))

    def __call__(self, t: float) -> tuple[_Arr, _Arr]:
        """``(q_ref(t), q̇_ref(t))``."""
        q = np.array(self.q0)
        for t_s, j, delta in self.steps:
            if t >= t_s:
                q[j] += delta
        return q, np.zeros_like(q)

    def sample(self, t: ArrayLike) -> _Arr:
        """``q_ref`` at many times, shape ``(len(t), n_j)`` (for figures)."""
        t = np.asarray(t, dtype=float)
        out = np.tile(np.array(self.q0), (t.size, 1))
        for t_s, j, delta in self.steps:
            out[t >= t_s, j] += delta
        return out


def _gain_matrix(name: str, K: ArrayLike, n: int) -> _Arr:
    K = np.asarray(K, dtype=float)
    if K.ndim == 0:
        K = K * np.eye(n)
    elif K.ndim == 1:
        if K.shape != (n,):
            raise ValueError(f"{name} diagonal must have length {n}, got shape {K.shape}")
        K = np.diag(K)
    if K.shape != (n, n):
        raise ValueError(
            f"{name} must be a scalar, a length-{n} diagonal or {n}x{n}, got {K.shape}"
        )
    if not np.all(np.isfinite(K)):
        raise ValueError(f"{name} must be finite")
    if np.min(np.linalg.eigvalsh(0.5 * (K + K.T))) < 0.0:
        raise ValueError(f"{name} must be positive semidefinite")
    return K


class PDGravityController:
    """PD + gravity compensation (3.136) on the actuated joints of a larger model.

    Parameters
    ----------
    n_u : int
        Number of generalized velocities of the driven model (length of ``τ``).
    joints : sequence of int
        Indices in ``q``/``u`` of the actuated joints, in the order of the reference.
    Kp, Kd : float, (n_j,) or (n_j, n_j)
        Proportional and derivative gains (N m/rad, N m s/rad); block-diagonal per arm for
        (3.136), but any PSD matrix is accepted.
    reference : callable ``t -> (q_ref, q̇_ref)``
        Joint reference over ``joints``, e.g. a :class:`StepReference`.
    gravity : callable ``q -> g`` or None
        Gravity torques over ``joints`` for the full coordinate vector ``q``; ``None``
        turns the compensation off (plain PD).

    Notes
    -----
    ``sensors`` is not used: (3.136) feeds back joint positions and velocities only.
    """

    def __init__(
        self,
        n_u: int,
        joints: Sequence[int],
        Kp: ArrayLike,
        Kd: ArrayLike,
        reference: Callable[[float], tuple[_Arr, _Arr]],
        gravity: Callable[[_Arr], _Arr] | None = None,
    ) -> None:
        self.n_u = int(n_u)
        self.joints = np.asarray(joints, dtype=np.int64)
        if self.joints.ndim != 1 or self.joints.size == 0:
            raise ValueError(f"joints must be a non-empty 1-D index list, got {joints!r}")
        if np.any(self.joints < 0) or np.any(self.joints >= self.n_u):
            raise ValueError(f"joints {joints!r} out of range for n_u={self.n_u}")
        if np.unique(self.joints).size != self.joints.size:
            raise ValueError(f"joints {joints!r} contain duplicates")
        n = self.joints.size
        self.Kp = _gain_matrix("Kp", Kp, n)
        self.Kd = _gain_matrix("Kd", Kd, n)
        self.reference = reference
        self.gravity = gravity
        q_ref, dq_ref = reference(0.0)
        if np.shape(q_ref) != (n,) or np.shape(dq_ref) != (n,):
            raise ValueError(
                f"reference must return two arrays of length {n}, got "
                f"{np.shape(q_ref)} and {np.shape(dq_ref)}"
            )

    def reset(self) -> None:
        """Stateless controller: nothing to clear."""

    def __call__(self, t: float, q: _Arr, u: _Arr, sensors: Sensors | None = None) -> _Arr:
        """Generalized actuation ``τ`` (length ``n_u``, zero on unactuated coordinates)."""
        q_ref, dq_ref = self.reference(t)
        qj = q[self.joints]
        uj = u[self.joints]
        tau_j = self.Kp @ (q_ref - qj) + self.Kd @ (dq_ref - uj)
        if self.gravity is not None:
            tau_j = tau_j + self.gravity(q)
        tau = np.zeros(self.n_u)
        tau[self.joints] = tau_j
        return tau
