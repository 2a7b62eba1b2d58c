"""The fixed grasp as data: arms + grasped object + environment, and the recorded result.

:class:`FixedGraspSystem` is the frozen description the scene builds (thesis §3.4.1: two arms,
the sphere, the Kelvin–Voigt plane (3.119), the wrist sensors' time constant);
:class:`FixedGraspResult` holds the recorded signals of a run on the engine
(:func:`nsmb.studies.fixed_grasp.engine_closure.simulate_engine`). :func:`closure_errors` is
the closure (3.10)–(3.11) as a pose error and :func:`initial_sensor_wrench` the sensors' start.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from nsmb.grasp.arm import ArmModel
from nsmb.grasp.kinematics import grasp_pinv_T
from nsmb.grasp.so3 import rot_error
from nsmb.studies.fixed_grasp.object import GRAVITY, KelvinVoigtPlane, SphereObject

Array = NDArray[np.float64]

@dataclass(frozen=True)
class FixedGraspSystem:
    """Arms + grasped object + optional compliant environment (frozen description)."""

    arms: tuple[ArmModel, ...]
    obj: SphereObject
    env: KelvinVoigtPlane | None
    q0: tuple[Array, ...]
    chi_o0: Array
    R_o0: Array
    tau_f: float = 1e-3
    gravity: Array = field(default_factory=lambda: GRAVITY.copy())

    def __post_init__(self) -> None:
        if not (np.isfinite(self.tau_f) and self.tau_f > 0):
            raise ValueError(f"tau_f must be > 0, got {self.tau_f}")
        if len(self.arms) != len(self.q0):
            raise ValueError(f"{len(self.arms)} arms but {len(self.q0)} initial configurations")

    def grasp_constants(self) -> tuple[list[Array], list[Array]]:
        """p_i^i (stick in the ee frame) and R^o_i = R_o(0)ᵀ R_i(0) from the initial pose."""
        p_loc, R_oi = [], []
        for arm, q in zip(self.arms, self.q0, strict=True):
            ev = arm.evaluate(q, np.zeros(arm.n_joints))
            p_loc.append(ev.R.T @ (self.chi_o0 - ev.chi))
            R_oi.append(self.R_o0.T @ ev.R)
        return p_loc, R_oi


@dataclass
class FixedGraspResult:
    """Recorded signals (every ``record_every`` steps, plus the initial state).

    Wrenches are stacked per arm (6 each), applied to the object, world frame. ``e_p``/``e_R`` are
    the max-norm closure errors over the arms. ``status`` is ``"ok"`` or names the failure.
    ``step_residual``, ``step_iterations``, ``step_unconverged`` (one per recorded interval:
    the worst step inside it), ``step_method`` (the method of the interval's step with the
    largest residual, in the codes of :class:`nsmb.trajectory.Trajectory`),
    ``interval_lambda_b`` (one per recorded interval: the sum of its steps' weld impulses
    on the object, N s, in the layout of ``h``) and ``contact_steps`` (every step's
    environment contact) are filled by the engine closure
    (:func:`nsmb.studies.fixed_grasp.engine_closure.simulate_engine`) and empty (``None``)
    otherwise.
    """

    t: Array
    q: Array
    u: Array
    chi_o: Array
    R_o: Array
    nu_o: Array
    h: Array
    h_s: Array
    h_I: Array
    h_Iid: Array
    h_ext: Array
    h_ext_c: Array
    sigma: Array
    x_oc: Array
    x_od: Array
    e_p: Array
    e_R: Array
    newton_euler_residual: Array
    status: str = "ok"
    steps: int = 0
    loop_wall_s: float = 0.0
    meta: dict = field(default_factory=dict)
    step_residual: Array = field(default_factory=lambda: np.zeros(0))
    step_iterations: Array = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    step_method: Array = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    step_unconverged: Array = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    #: engine closure: the weld impulses of each recorded interval, Σ over its steps
    interval_lambda_b: Array = field(default_factory=lambda: np.zeros((0, 0)))
    #: engine closure: the environment contact at every step
    #: (:mod:`nsmb.studies.fixed_grasp.contact_steps`); ``None`` otherwise
    contact_steps: dict | None = None

    def save(self, path: str) -> None:
        """Write every array and the metadata to one ``.npz``."""
        arrays = {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}
        np.savez(path, status=self.status, steps=self.steps, loop_wall_s=self.loop_wall_s, **arrays)


class Recorder:
    """Preallocated records of a :class:`FixedGraspResult` (one row per :meth:`put`)."""

    def __init__(self, n_rec: int, n_q: int, n_h: int) -> None:
        z = np.zeros
        self.d = {
            "t": z(n_rec),
            "q": z((n_rec, n_q)),
            "u": z((n_rec, n_q)),
            "chi_o": z((n_rec, 3)),
            "R_o": z((n_rec, 3, 3)),
            "nu_o": z((n_rec, 6)),
            "h": z((n_rec, n_h)),
            "h_s": z((n_rec, n_h)),
            "h_I": z((n_rec, n_h)),
            "h_Iid": z((n_rec, n_h)),
            "h_ext": z((n_rec, 6)),
            "h_ext_c": z((n_rec, 6)),
            "sigma": z(n_rec),
            "x_oc": z((n_rec, 6)),
            "x_od": z((n_rec, 6)),
            "e_p": z(n_rec),
            "e_R": z(n_rec),
            "newton_euler_residual": z(n_rec),
        }
        self.k = 0

    def put(self, **kw) -> None:
        for key, val in kw.items():
            self.d[key][self.k] = val
        self.k += 1

    def result(self, **kw) -> FixedGraspResult:
        d = {k: v[: self.k] for k, v in self.d.items()}
        return FixedGraspResult(**d, **kw)


def closure_errors(
    chis: Sequence[Array],
    Rs: Sequence[Array],
    chi_o: Array,
    R_o: Array,
    p_loc: Sequence[Array],
    R_oi: Sequence[Array],
) -> Array:
    """Stacked e = [e_p,i; e_R,i]: end-effector pose minus object-implied pose.

    ``e_p,i = χ_i + R_i p_i^i − χ_o``; ``e_R,i = ½ Σ_c c_(i,o) × c_i`` with R_(i,o) = R_o R^o_i,
    so that ė ≈ J q̇ − J_o ν_o.
    """
    e = []
    for chi, R, pl, Roi in zip(chis, Rs, p_loc, R_oi, strict=True):
        e.append(chi + R @ pl - chi_o)
        e.append(rot_error(R_o @ Roi, R))
    return np.concatenate(e)



def initial_sensor_wrench(system: FixedGraspSystem, ps: Sequence[Array]) -> Array:
    """h_s(0) = (J_oᵀ)^# [−m_o g; 0] — the static weight share."""
    return grasp_pinv_T(ps) @ np.concatenate([-system.obj.mass * system.gravity, np.zeros(3)])


