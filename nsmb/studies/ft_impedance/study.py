"""Scenes ``ft-impedance-setpoint`` and ``ft-impedance-tracking`` (thesis §2.7, App. B.1).

A Puma 560 (:func:`nsmb.robots.puma560`, Corke's model: the thesis gives no robot data) pushes on
the compliant wall ``y = −0.6`` m (``k_e = 10⁵`` N/m, (2.107)) under the finite-time hybrid
impedance controller or its linear baseline (:mod:`nsmb.control.ft_impedance`).

* **setpoint** (study 1 / App. B.1): start 5 cm from the wall at
  ``p_e = (0.17, −0.55, 0.014)``, approach, contact transition, ``f_d,n = −10`` N,
  constant ``q_d``, tangential set-point ``+3`` cm in ``x`` and ``z``; 5 s.
* **tracking** (study 2): start in contact equilibrium; quintic + cosine
  tangential reference, ``f_d,n = −10(1 + 0.5 sin t)``, ``q_d`` from (2.108); 20 s.

``uncertainty = 0`` is the nominal case (exact model, frictionless plant, no saturation, App. B.1);
``uncertainty = 0.5`` perturbs the controller's masses, centres of mass and inertias by seeded
``U[0.5, 1.5]`` factors, adds the thesis-form joint friction to the plant (not compensated) and
saturates the torques (the thesis's "50 % uncertainty" read as multiplicative ``U[0.5, 1.5]``
factors with a fixed seed; App. B.1 runs without saturation).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from nsmb.control.ft_impedance import HybridImpedanceController, ImpedanceGains, TaskFrame
from nsmb.outdir import write_json
from nsmb.quaternion import quat_normalize, rot_from_quat
from nsmb.references import Study2Reference
from nsmb.robots import SerialChain, puma560
from nsmb.robots.dynamics import fk, jacobian
from nsmb.studies.ft_impedance.arm import CompliantWall, SerialArmModel, perturbed_chain
from nsmb.studies.ft_impedance.engine import simulate_arm_engine
from nsmb.studies.ft_impedance.result import ArmRun

Array = NDArray[np.float64]

__all__ = ["FTImpedanceConfig", "RefSample", "build", "run", "ik_pose", "SCENES"]

Q_E0 = np.array([-0.5, 0.5, 0.5, 0.5])
Q_D_STUDY1 = quat_normalize([-0.0970, 0.8789, -0.2313, -0.4058])
P_E0_STUDY1 = np.array([0.17, -0.55, 0.014])


@dataclass(frozen=True)
class FTImpedanceConfig:
    """Every setting of the two scenes (``--set key=value``), with their defaults.

    Attributes
    ----------
    study : {"setpoint", "tracking"}
    controller : {"finite-time", "linear"}
    uncertainty : float
        Perturbation level of the controller model (0 = nominal, 0.5 = thesis).
    seed : int
        Seed of the perturbation draw.
    friction, saturation : {"auto", "on", "off"}
        Plant joint friction / torque saturation; ``auto`` = on iff ``uncertainty > 0``.
    h : float
        Step of the engine's midpoint step (s), with the controller held over each step
        (zero-order hold); the thesis uses 5e-4.
    t_final : float
        Horizon (s); 0 = the study default (5 s setpoint, 20 s tracking).
    k_e, a4 : float
        Wall stiffness (N/m) and offset (m): unknown to the controller.
    alpha1 : float
        FT exponent (ignored by the linear controller).
    force_term : {"single", "double"}
        Linear baseline force term: ``K_f e_f`` ((2.47), the default: the thesis sets
        "the exponential powers in the feedback terms of (2.47) and (2.53) to α1 = 1") or
        ``2 K_f e_f`` ((2.56) at α1 = 1). The finite-time law always uses (2.56).
    every : int
        Keep every ``every``-th row of the result (``nsmb run`` needs 1).
    loop : {"engine", "spatial"}
        Where the controller runs on the engine's spatial Moreau step
        (:mod:`nsmb.studies.ft_impedance.engine`: the wall a Kelvin–Voigt contact, the
        set-valued joint Coulomb friction box rows of the step problem, one row per step at
        its midpoint): ``engine`` (default), the compiled law in the loop
        (:func:`nsmb.control.fthic_law.fthic_law`); ``spatial``, the controller object
        through the engine's Python hook (the same law, equal to round-off; ``tests/ft``
        compares them).
    """

    study: str = "setpoint"
    controller: str = "finite-time"
    uncertainty: float = 0.0
    seed: int = 0
    friction: str = "auto"
    saturation: str = "auto"
    h: float = 5e-4
    t_final: float = 0.0
    k_e: float = 1e5
    a4: float = 0.6
    alpha1: float = 0.4
    force_term: str = "single"
    every: int = 1
    loop: str = "engine"

    def __post_init__(self) -> None:
        choices = {"study": ("setpoint", "tracking"), "controller": ("finite-time", "linear"),
                   "friction": ("auto", "on", "off"), "saturation": ("auto", "on", "off"),
                   "force_term": ("single", "double"), "loop": ("engine", "spatial")}
        for key, allowed in choices.items():
            if getattr(self, key) not in allowed:
                raise ValueError(f"{key} must be one of {allowed}, got {getattr(self, key)!r}")
        if not (0.0 <= self.uncertainty < 1.0):
            raise ValueError(f"uncertainty must be in [0, 1), got {self.uncertainty}")
        for key in ("h", "k_e"):
            if not getattr(self, key) > 0:
                raise ValueError(f"{key} must be > 0, got {getattr(self, key)}")
        if self.t_final < 0:
            raise ValueError(f"t_final must be >= 0, got {self.t_final}")
        if self.every < 1:
            raise ValueError(f"every must be >= 1, got {self.every}")

    @classmethod
    def from_settings(cls, study: str, settings: dict[str, str] | None = None) -> FTImpedanceConfig:
        """Parse ``--set key=value`` strings (unknown keys raise ``ValueError``)."""
        kw: dict = {"study": study}
        types = {f.name: f.type for f in fields(cls)}
        for key, val in (settings or {}).items():
            if key not in types or key == "study":
                known = sorted(set(types) - {"study"})
                raise ValueError(f"unknown setting {key!r}; known: {known}")
            typ = types[key]
            try:
                kw[key] = float(val) if typ == "float" else int(val) if typ == "int" else str(val)
            except ValueError as exc:
                raise ValueError(f"{key} must be a {typ}, got {val!r}") from exc
        return cls(**kw)

    @property
    def duration(self) -> float:
        """Horizon in seconds."""
        if self.t_final > 0:
            return self.t_final
        return 5.0 if self.study == "setpoint" else 20.0

    def flag(self, name: str) -> bool:
        """Resolve ``friction``/``saturation``."""
        v = getattr(self, name)
        return self.uncertainty > 0 if v == "auto" else v == "on"


@dataclass
class RefSample:
    """A :class:`nsmb.control.ft_impedance.TaskReferenceSample`."""

    r_d: Array
    r_d_dot: Array
    r_d_ddot: Array
    f_d: Array
    q_d: Array
    omega_d: Array
    omega_d_dot: Array


class SetpointReference:
    """Study 1: constant ``r_d,t``, ``f_d,n``, ``q_d`` (``ω_d = ω̇_d = 0``)."""

    def __init__(self, r_t: Array, f_n: float, q_d: Array) -> None:
        z = np.zeros(3)
        self.sample = RefSample(np.r_[0.0, r_t], z, z, np.array([f_n, 0.0, 0.0]),
                                np.asarray(q_d, dtype=np.float64), z, z)

    def __call__(self, t: float) -> RefSample:
        return self.sample

    def table(self, times: Array) -> Array:
        """The sample on every time (rows of :func:`reference_table`)."""
        s = self.sample
        row = np.concatenate((s.r_d, s.r_d_dot, s.r_d_ddot, s.f_d, s.q_d, s.omega_d,
                              s.omega_d_dot))
        return np.tile(row, (len(times), 1))


class TrackingReference:
    """Study 2 references (:class:`nsmb.references.Study2Reference`) as task samples."""

    def __init__(self, ref: Study2Reference) -> None:
        self.ref = ref

    def __call__(self, t: float) -> RefSample:
        r, rd, rdd = self.ref.tangential(t)
        q, w, wd = self.ref.orientation(t)
        return RefSample(np.r_[0.0, r], np.r_[0.0, rd], np.r_[0.0, rdd],
                         np.array([self.ref.force(t), 0.0, 0.0]), q, w, wd)

    def table(self, times: Array) -> Array:
        """Vectorised samples (rows of :func:`reference_table`)."""
        return self.ref.table(times)


def ik_pose(chain: SerialChain, p: Array, R: Array, q_guess: Array, *, tol: float = 1e-13,
            max_iter: int = 100) -> Array:
    """Joint angles with end-effector pose ``(p, R)``, by Newton from ``q_guess`` (same branch)."""
    q = np.array(q_guess, dtype=np.float64)
    for _ in range(max_iter):
        T = fk(chain, q)[-1] @ chain.tool
        dR = R @ T[:3, :3].T
        # rotation vector of dR (small near convergence)
        w = 0.5 * np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]])
        err = np.r_[p - T[:3, 3], w]
        if np.abs(err).max() < tol:
            return q
        q = q + np.linalg.lstsq(jacobian(chain, q), err, rcond=None)[0]
    raise ValueError(f"ik_pose did not converge from q_guess={np.asarray(q_guess).tolist()}")


def build(cfg: FTImpedanceConfig):
    """Plant chain, wall, controller and initial joints for a configuration."""
    fr_on = cfg.flag("friction")
    plant = puma560(friction=fr_on)
    nominal = plant if not fr_on else puma560(friction=False)
    model_chain = perturbed_chain(nominal, cfg.uncertainty, cfg.seed)
    model = SerialArmModel(model_chain, compensate_friction=False)
    if cfg.controller == "finite-time":
        gains = ImpedanceGains.finite_time(alpha1=cfg.alpha1)
    else:
        gains = ImpedanceGains.linear(force_term=cfg.force_term)
    frame = TaskFrame()  # n = +y, psi = (p_x, p_z); the controller's a4 is irrelevant (k_n = 0)
    wall = CompliantWall(a4=cfg.a4, k_e=cfg.k_e)
    q_guess = plant.configuration("study1")
    R0 = rot_from_quat(Q_E0)
    if cfg.study == "setpoint":
        ref = SetpointReference(np.array([0.20, 0.044]), -10.0, Q_D_STUDY1)
        p0 = P_E0_STUDY1
    else:
        s2 = Study2Reference([0.17, 0.014], Q_E0, cfg.duration + 1.0)
        ref = TrackingReference(s2)
        # in contact equilibrium: phi(p_e(0)) = f_d,n(0)/k_e
        p0 = np.array([0.17, -cfg.a4 + s2.force(0.0) / cfg.k_e, 0.014])
    q0 = ik_pose(plant, p0, R0, q_guess)
    tau_max = plant.torque_limits if cfg.flag("saturation") else None
    ctrl = HybridImpedanceController(model, gains, frame, ref, tau_max=tau_max, q_e0=Q_E0)
    return plant, wall, ctrl, q0


def run(cfg: FTImpedanceConfig) -> ArmRun:
    """Simulate one configuration on the engine (:func:`simulate_arm_engine`)."""
    plant, wall, ctrl, q0 = build(cfg)
    res = simulate_arm_engine(plant, wall, ctrl, q0, t_final=cfg.duration, h=cfg.h,
                              law=cfg.loop == "engine")
    if cfg.every > 1:
        res = res.every(cfg.every)
    res.meta["tau_max"] = None if ctrl.tau_max is None else ctrl.tau_max.tolist()
    res.meta.update(asdict(cfg))
    return res


def write_outputs(res: ArmRun, cfg: FTImpedanceConfig, out: Path) -> dict:
    """``trajectory.npz``, ``stats.json``, ``config.json``, metrics CSV/MD and the figures."""
    from nsmb.studies.ft_impedance.report import metrics, save_figures, write_metrics

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    res.save(str(out / "trajectory.npz"))
    rob = robustness_outputs(res, cfg, out)
    steps = int(round(cfg.duration / cfg.h))
    stats = {"steps": steps, "loop_wall_s": res.wall_s, "us_per_step": 1e6 * res.wall_s / steps,
             "compile_s": res.meta.get("compile_s"),
             "guard_count": res.guard_count, "friction_unconverged": res.friction_unconverged,
             "saturated_fraction": float(res.saturated.mean()),
             "max_xi": float(res.xi.max()), "max_xi_tilde": rob["max_xi_tilde"],
             "bound_2_90_violations_in_scope": rob["violations_in_scope"]}
    write_json(out / "stats.json", stats, indent=2)
    (out / "config.json").write_text(json.dumps(asdict(cfg), indent=2))
    m = metrics(res)
    write_metrics({cfg.controller: m}, out / "metrics")
    save_figures(res, out, title=f"{cfg.study}, {cfg.controller}, uncertainty {cfg.uncertainty:g}")
    return m


def robustness_outputs(res: ArmRun, cfg: FTImpedanceConfig, out: Path) -> dict:
    """The robustness quantities of Sec. 2.6 along the run: ``robustness.json`` (the workspace
    bounds of (2.77)–(2.88),
    the summary of ``‖Ξ̃‖`` against ``ϱ`` of (2.90)) and ``robustness.npz`` (the series).

    Uses at most ~2000 samples (:func:`nsmb.studies.ft_impedance.robust.robustness`).
    Returns the summary.
    """
    from nsmb.studies.ft_impedance.robust import robustness

    plant, _, ctrl, _ = build(cfg)
    stride = max(1, len(res.t) // 2000)
    rb = robustness(res, plant, ctrl.model.chain, ctrl, cfg.k_e, stride=stride)
    out = Path(out)
    (out / "robustness.json").write_text(json.dumps(
        {"bounds": rb["bounds"], "summary": rb["summary"], "stride": stride}, indent=2))
    np.savez_compressed(out / "robustness.npz", **{k: v for k, v in rb.items()
                                                    if isinstance(v, np.ndarray)})
    return rb["summary"]


def run_scene(name: str, out: str | Path, settings: dict[str, str] | None = None) -> dict:
    """Entry for ``nsmb run NAME --out DIR --set key=value``: simulate and write outputs."""
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r}; known: {sorted(SCENES)}")
    cfg = FTImpedanceConfig.from_settings(SCENES[name], settings)
    res = run(cfg)
    return write_outputs(res, cfg, Path(out))


SCENES = {"ft-impedance-setpoint": "setpoint", "ft-impedance-tracking": "tracking"}

