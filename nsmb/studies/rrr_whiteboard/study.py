"""The whiteboard experiment of thesis §2.8 (and App. B.2's faster circle) as one run.

:func:`run` builds the arm and the whiteboard (:mod:`nsmb.studies.rrr_whiteboard.arm`), the
§2.8.2 controller (:mod:`nsmb.studies.rrr_whiteboard.controller`), integrates them with the
spatial Moreau engine (:func:`nsmb.spatial.simulate`, step ``h = T_s = 0.5`` ms) from rest at
``θ_A``, and returns a :class:`WhiteboardRun`; :func:`summary` measures on it the figures
the thesis states (§2.8.2, App. B.2) and :func:`table` sets them side by side.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsmb.control.ft_impedance import ImpedanceGains
from nsmb.spatial import SpatialModel, SpatialState
from nsmb.studies.rrr_whiteboard import arm as _arm
from nsmb.studies.rrr_whiteboard.controller import (
    PHASE_FORCE,
    Timeline,
    WhiteboardController,
)

Array = NDArray[np.float64]

__all__ = ["THESIS", "WhiteboardConfig", "WhiteboardRun", "comparison", "run", "summary",
           "table"]

#: App. B.2's circle duration (s)
FAST_CIRCLE = 8.958
#: the circle duration of §2.8.2 (s)
CIRCLE = 12.254


@dataclass(frozen=True)
class WhiteboardConfig:
    """Parameters of the run (defaults: the thesis's where it states them).

    Parameters
    ----------
    fast : bool
        App. B.2's circle (8.958 s) instead of §2.8.2's (12.254 s).
    mu : float
        Probe–whiteboard Coulomb coefficient (not stated in the thesis; 0.2 is taken for an
        aluminium ball on a melamine board).
    joint_friction : float
        Scale of the set-valued joint Coulomb levels :data:`~nsmb.studies.rrr_whiteboard.
        arm.JOINT_FRICTION` (``0`` switches joint friction off, ``1`` the default levels).
    stiffness, damping : float
        ``inf``/``0``: rigid contact; finite: compliant (Kelvin–Voigt) probe contact.
    kp, kv : float
        Joint-space inverse-dynamics gains (the thesis does not print them): a critically
        damped 30 rad/s error dynamics by default.
    filter_cutoff : float
        F/T-sensor low-pass cut-off (Hz), §2.8.1; ``0`` = unfiltered.
    encoder : bool
        Joint angles quantised to the encoders' resolution and velocities from their
        80 Hz-filtered differences (§2.8.1), instead of the engine's exact ``(q, u)``.
    actuator_gain : tuple of 3 float
        True actuator gains relative to the nominal (2.109) that the controller uses
        (``(1, 1, 1)``: exact); the arm receives ``actuator_gain ⊙ τ``.
    h : float
        Step = controller sample time ``T_s`` (s), §2.8.1.
    t_final : float
        Duration (s); by default the end of the return move plus 0.5 s.
    """

    fast: bool = False
    mu: float = 0.2
    joint_friction: float = 1.0
    stiffness: float = math.inf
    damping: float = 0.0
    kp: float = 900.0
    kv: float = 60.0
    filter_cutoff: float = 50.0
    encoder: bool = False
    actuator_gain: tuple[float, float, float] = (1.0, 1.0, 1.0)
    h: float = 5e-4
    t_final: float | None = None
    timeline: Timeline = field(default_factory=Timeline)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.joint_friction) and self.joint_friction >= 0):
            raise ValueError(f"joint_friction must be a finite number >= 0, got "
                             f"{self.joint_friction!r}")
        if not (math.isfinite(self.h) and self.h > 0):
            raise ValueError(f"h must be a finite number > 0, got {self.h!r}")
        if self.fast and self.timeline.d_circle == CIRCLE:
            object.__setattr__(self, "timeline", Timeline(**{**asdict(self.timeline),
                                                             "d_circle": FAST_CIRCLE}))

    @property
    def duration(self) -> float:
        """``t_final``, or the end of the return move plus 0.5 s."""
        return self.timeline.t_end + 0.5 if self.t_final is None else float(self.t_final)


def gains(k_n: float) -> ImpedanceGains:
    """The gains of §2.8.1: ``M_d = 2I``, ``B_d = 27I``, ``K_d = 1100I`` (normal entry
    ``k_n``), ``K_f = diag(0.9, 0.35, 0.35)``, ``α1 = 4/5`` (so ``α2 = 8/9``)."""
    return ImpedanceGains(m_t=2.0, m_n=2.0, b_t=27.0, b_n=27.0, k_t=1100.0, k_n=k_n,
                          k_f=(0.9, 0.35, 0.35), alpha1=0.8)


@dataclass
class WhiteboardRun:
    """A run: the engine result ``res``, the controller log ``log`` (one row per sample) and
    the configuration."""

    config: WhiteboardConfig
    res: Any
    log: dict
    model: Any
    wall_s: float

    @property
    def steps(self) -> int:
        return int(self.res.steps)


def build(cfg: WhiteboardConfig) -> tuple[SpatialModel, WhiteboardController, SpatialState]:
    """``(model, controller, state0)`` of ``cfg``: the arm at rest at ``θ_A``."""
    jf = cfg.joint_friction * np.asarray(_arm.JOINT_FRICTION)
    model = _arm.whiteboard_model(mu=cfg.mu, joint_friction=jf, stiffness=cfg.stiffness,
                                  damping=cfg.damping)
    n = int(round(cfg.duration / cfg.h)) + 1
    ctl = WhiteboardController(
        _arm.rrr_arm(), _arm.CONFIGURATIONS, _arm.A4, np.array(model.contacts[0].tangents()),
        cfg.timeline, period=cfg.h, kp=cfg.kp, kv=cfg.kv, gains_hold=gains(1100.0),
        gains_force=gains(0.0), tau_max=_arm.TORQUE_LIMITS, filter_cutoff=cfg.filter_cutoff,
        encoder=cfg.encoder, actuator_gain=cfg.actuator_gain, n_log=n)
    state0 = model.state(chain_q=[np.array(_arm.CONFIGURATIONS["A"])], chain_u=[np.zeros(3)])
    return model, ctl, state0


def run(cfg: WhiteboardConfig | None = None) -> WhiteboardRun:
    """Simulate ``cfg`` (default: the thesis's §2.8.2 run)."""
    from nsmb.spatial import simulate

    cfg = WhiteboardConfig() if cfg is None else cfg
    from nsmb.control.base import Sensors

    model, ctl, state0 = build(cfg)
    # one call loads the controller's compiled kernels outside the engine's timed loop;
    # simulate() resets the controller before the first step
    ctl(0.5 * cfg.h, state0.q.copy(), state0.u.copy(), Sensors(h=cfg.h))
    res = simulate(model, state0, h=cfg.h, t_final=cfg.duration, controller=ctl)
    if res.status != "ok":
        raise FloatingPointError(f"whiteboard run failed: {res.status}")
    m = ctl.k_log
    log = {k: v[:m] for k, v in ctl.log.items()}
    return WhiteboardRun(cfg, res, log, model, res.loop_wall_s)


#: the figures the thesis states (§2.8.2; App. B.2 repeats the run with a faster circle)
THESIS = {
    "contact_time_s": 14.7,
    "normal_force_after_contact_N": -1.5,
    "normal_force_rest_N": -2.5,
    "tangential_force_rest_N": (-0.42, -0.7),
    "joint_error_end_of_motion_rad": (3.8e-5, 1.5e-4, 5.7e-3),
    "circle_radius_m": 0.0625,
}


def _circle_fit(x: Array, z: Array) -> tuple[float, Array]:
    """Least-squares (Kåsa) circle through the points: radius and centre."""
    A = np.column_stack((2 * x, 2 * z, np.ones_like(x)))
    sol, *_ = np.linalg.lstsq(A, x**2 + z**2, rcond=None)
    c = sol[:2]
    return float(math.sqrt(sol[2] + c @ c)), c


def summary(r: WhiteboardRun) -> dict[str, Any]:
    """The simulated counterparts of :data:`THESIS`, and run statistics.

    * ``contact_time_s``: first step after ``t_force`` with a positive normal impulse;
    * ``normal_force_after_contact_N``: the mean filtered sensor force ``f_n`` over
      ``[t_circle − 1, t_circle]`` (settled after contact, before the circle);
    * ``normal_force_rest_N``, ``tangential_force_rest_N``: mean ``f_n``, ``(f_x, f_z)``
      over the 2 s before the push-off (resting after the circle);
    * ``joint_error_end_of_motion_rad``: ``|θ_d − θ|`` at the end of the second move;
    * ``circle_radius_m`` / ``circle_centre_m``: circle fitted to the drawn path (the probe
      centre's ``(p_x, p_z)`` while in contact during the first pass); ``circle_rms_m``: its
      RMS distance from the reference half circle.

    A figure whose phase the run does not reach (a shortened ``t_final``) is ``None``.
    """
    cfg, res, lg = r.config, r.res, r.log
    tl = cfg.timeline
    t = lg["t"][:, 0]
    ln = res.lambda_n[:, 0]
    ts = res.t[:-1]
    after = (ts >= tl.t_force) & (ln > 0)
    t_contact = float(ts[np.argmax(after)]) if after.any() else None
    F = lg["F"]

    def mean(a: Array, t0: float, t1: float) -> Array:
        sel = (t >= t0) & (t < t1)
        return a[sel].mean(axis=0) if sel.any() else np.full(a.shape[1:], np.nan)

    def or_none(x: Any) -> float | list | None:
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if np.any(np.isnan(x)):
            return None
        return float(x[0]) if x.size == 1 else x.tolist()

    fn_contact = or_none(mean(F[:, 1], tl.t_circle - 1.0, tl.t_circle))
    fn_rest = or_none(mean(F[:, 1], tl.t_push - 2.0, tl.t_push))
    ft_rest = or_none(mean(F[:, [0, 2]], tl.t_push - 2.0, tl.t_push))
    t_end_move = tl.t_move1 + tl.d_move1 + tl.d_move2
    k_end = int(np.searchsorted(t, t_end_move))
    err = (np.abs(lg["q_d"][k_end] - lg["q"][k_end]).tolist() if k_end < len(t) else None)
    t_mid = tl.t_circle + 0.5 * tl.d_circle
    in_pass = (t >= tl.t_circle) & (t < t_mid)
    # contact per sample: the engine's impulse of the step the sample belongs to
    k_step = np.minimum(np.round(t / cfg.h).astype(int), len(ln) - 1)
    touching = ln[k_step] > 0
    sel = in_pass & touching
    radius = centre = rms = None
    if sel.sum() > 10:
        x, z = lg["r_e"][sel, 1], lg["r_e"][sel, 2]
        radius, c = _circle_fit(x, z)
        centre = c.tolist()
        c_ref = lg["r_d"][sel][0, 1:] + np.array([0.0, tl.radius])
        rms = float(np.sqrt(np.mean((np.hypot(x - c_ref[0], z - c_ref[1]) - tl.radius) ** 2)))
    on_circle = (t >= tl.t_circle) & (t < tl.t_circle + tl.d_circle)
    contact_frac_circle = float(touching[on_circle].mean()) if on_circle.any() else None
    sat = np.any(lg["tau"] != lg["tau_cmd"], axis=1)
    n = res.steps
    return {
        "contact_time_s": t_contact,
        "normal_force_after_contact_N": fn_contact,
        "normal_force_rest_N": fn_rest,
        "tangential_force_rest_N": ft_rest,
        "joint_error_end_of_motion_rad": err,
        "circle_radius_m": radius,
        "circle_centre_m": centre,
        "circle_rms_m": rms,
        "circle_contact_fraction": contact_frac_circle,
        "saturated_samples": int(sat.sum()),
        "force_phase_samples": int(np.count_nonzero(lg["phase"][:, 0] == PHASE_FORCE)),
        "steps": n,
        "unconverged_steps": int(res.unconverged_steps),
        "max_residual": float(res.residual.max(initial=0.0)),
        "loop_wall_s": float(res.loop_wall_s),
        "us_per_step": float(res.us_per_step),
        "real_time_factor": float(n * cfg.h / res.loop_wall_s) if res.loop_wall_s > 0 else None,
        "config": {k: (v if not isinstance(v, float) or math.isfinite(v) else str(v))
                   for k, v in asdict(cfg).items() if k != "timeline"},
        "timeline": asdict(cfg.timeline),
    }


_ROWS = (
    ("contact_time_s", "contact time (s)", "{:.3f}"),
    ("normal_force_after_contact_N", "settled normal force after contact (N)", "{:.2f}"),
    ("normal_force_rest_N", "normal force at rest after the circle (N)", "{:.2f}"),
    ("tangential_force_rest_N", "tangential forces at rest (f_x, f_z) (N)", "{:.2f}"),
    ("joint_error_end_of_motion_rad", "joint errors at the end of the moves (rad)", "{:.2g}"),
    ("circle_radius_m", "drawn circle radius (m; thesis: the reference R)", "{:.4f}"),
)


def _fmt(v: Any, f: str) -> str:
    """A table cell: ``–`` for a figure a run did not reach, a list joined by commas."""
    if v is None:
        return "–"
    if isinstance(v, list | tuple):
        return ", ".join(f.format(x) for x in v)
    return f.format(v)


def table(s: dict[str, Any], *, title: str = "") -> str:
    """Markdown table of :data:`THESIS` beside the simulated figures of ``s``
    (:func:`summary`)."""
    lines = ([f"### {title}", ""] if title else []) + [
        "| quantity | thesis (§2.8.2) | simulated |", "|---|---|---|"]
    for key, label, f in _ROWS:
        lines.append(f"| {label} | {_fmt(THESIS[key], f)} | {_fmt(s.get(key), f)} |")
    lines.append("")
    lines.append(f"{s['steps']} steps, {s['us_per_step']:.1f} µs/step, real-time factor "
                 f"{s['real_time_factor']:.2f}, {s['unconverged_steps']} unconverged steps.")
    return "\n".join(lines) + "\n"


def comparison(summaries: dict[str, dict[str, Any]]) -> str:
    """Markdown table: the :data:`THESIS` figures and one column per run (``{label:
    summary}``, :func:`summary`), plus the path's RMS distance from the reference circle."""
    labels = list(summaries)
    lines = ["| quantity | thesis §2.8.2 | " + " | ".join(labels) + " |",
             "|---|---|" + "---|" * len(labels)]
    for key, label, f in _ROWS:
        cells = [_fmt(summaries[k].get(key), f) for k in labels]
        lines.append(f"| {label} | {_fmt(THESIS[key], f)} | " + " | ".join(cells) + " |")
    cells = [_fmt(summaries[k].get("circle_rms_m"), "{:.2g}") for k in labels]
    lines.append("| RMS distance of the path from the reference circle (m) | – | "
                 + " | ".join(cells) + " |")
    cells = [f"{summaries[k]['us_per_step']:.0f}, {summaries[k]['real_time_factor']:.2f}"
             for k in labels]
    lines.append("| µs/step, real-time factor | – | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
