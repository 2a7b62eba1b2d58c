"""The controller of the whiteboard experiment (thesis §2.8.2) as one sampled-data controller.

:class:`WhiteboardController` implements the contract of :mod:`nsmb.control.base` and runs
the whole §2.8.2 sequence (:class:`Timeline`):

* joint-space inverse dynamics ``τ = M̂(θ̈_d + K_v ė + K_p e) + ĉ(θ, θ̇) + ĝ(θ)`` along the
  cycloidal moves (2.110) ``θ_A → θ_B`` and ``θ_B → θ_C``, then holding ``θ_C``;
* from ``t_hic`` the translational FT-HIC: the task law (2.56) (the compiled kernel
  :func:`nsmb.control.ft_impedance.task_law`) in the task coordinates
  ``r_e = [p_y + a4, p_x, p_z]`` of §2.8.1, mapped to joint torques by (2.45) with the
  3 × 3 Jacobian ``𝕁 = J_r J_p`` of the three-joint arm (no orientation is controlled);
  ``f_d = 0`` and ``k_d,n = 1100`` first (the arm holds the position of the switch), then
  ``f_d,n = −10`` N and ``k_d,n = 0``, the half circle of §2.8.2 in ``(p_x, p_z)``
  (:func:`nsmb.references.half_circle` driven by the App. G profile
  :class:`nsmb.references.JerkLimitedProfile`, ``ς: 0 → π → 0``), ``f_d,n = +10`` N for
  0.5 s to leave the board, then ``f_d = 0``, ``k_d,n = 1100`` about the normal position
  measured at that switch;
* joint-space inverse dynamics again, along (2.110) from the configuration at ``t_back``
  back to ``θ_A``.

The force/torque sensor reading (the force of the probe on the board, base frame) passes
through a 4th-order Butterworth low-pass at 50 Hz (§2.8.1). It is designed with
``scipy.signal.butter(4, 50, fs=1/T_s)``, i.e. discretised at the controller's sample time
``T_s`` by the bilinear transform with the cut-off pre-warped, and run sample by sample in
second-order sections, direct form II transposed (:class:`ButterworthFilter`).

Joint angles and velocities are the engine's by default; with ``encoder=True`` they are
measured as in the experiment (quantised angles, velocities by differencing through an 80 Hz
Butterworth, :meth:`WhiteboardController.measure`).

The torques are saturated at the actuator limits after either law. The actuators turn the
command into torque through the gains (2.109), ``τ_i = k_i^τu u_i``, which the controller
takes as exact; ``actuator_gain`` ``g`` is the true gain relative to that nominal one, so the
arm receives ``g ⊙ τ`` (``g = 1`` by default; the thesis suspects an inaccurate gain behind
the settled normal force of −1.5 N instead of −10 N). The controller runs at
the samples ``t_k = k T_s`` (:class:`nsmb.control.base.SampleClock`) and holds its output in
between; on the engine's step ``h = T_s`` it runs once per step. A sample evaluates the
references at ``t_k`` on the measurement of the call that runs it, which the engine takes
at the step's midpoint, half a step after ``t_k``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.control.base import SampleClock, Sensors
from nsmb.control.ft_impedance import ImpedanceGains, task_law
from nsmb.references import JerkLimitedProfile, cycloidal, half_circle
from nsmb.robots import SerialChain
from nsmb.robots.dynamics import ee_pose, jacobian, jdot_qdot, mass_bias

Array = NDArray[np.float64]

__all__ = ["ButterworthFilter", "Timeline", "WhiteboardController", "circle_profile"]


class ButterworthFilter:
    """A digital low-pass Butterworth filter on a vector signal, one sample per call.

    Parameters
    ----------
    order : int
        Filter order (``>= 1``).
    cutoff : float
        Cut-off frequency (Hz), ``0 < cutoff < 1/(2 T_s)``.
    period : float
        Sample time ``T_s`` (s).
    channels : int
        Length of the filtered vector.

    Notes
    -----
    Coefficients from ``scipy.signal.butter(order, cutoff, fs=1/period, output="sos")``
    (bilinear transform, pre-warped cut-off); each section runs in direct form II transposed
    from a zero state.
    """

    def __init__(self, order: int, cutoff: float, period: float, channels: int) -> None:
        from scipy.signal import butter

        if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 1:
            raise ValueError(f"order must be a positive integer, got {order!r}")
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be > 0 (s), got {period!r}")
        nyq = 0.5 / period
        if not (math.isfinite(cutoff) and 0.0 < cutoff < nyq):
            raise ValueError(f"cutoff must be in (0, {nyq}) Hz for period {period}, "
                             f"got {cutoff!r}")
        self.sos = np.asarray(butter(int(order), float(cutoff), fs=1.0 / period,
                                     output="sos"), dtype=np.float64)
        self.channels = int(channels)
        self.reset()

    def reset(self) -> None:
        """Zero state."""
        self.z = np.zeros((self.sos.shape[0], 2, self.channels))

    def __call__(self, x: ArrayLike) -> Array:
        """Filter one sample ``x`` (``channels``,) and return the output."""
        y = np.array(x, dtype=np.float64)
        for s, (b0, b1, b2, _a0, a1, a2) in enumerate(self.sos):
            z = self.z[s]
            out = b0 * y + z[0]
            z[0] = b1 * y - a1 * out + z[1]
            z[1] = b2 * y - a2 * out
            y = out
        return y


def circle_profile(t0: float, duration: float) -> tuple[JerkLimitedProfile, JerkLimitedProfile]:
    """The two passes ``ς: 0 → π`` and ``π → 0`` of the half circle, each lasting
    ``duration / 2``, as App. G profiles (``duration >= 4.02`` s, else ``ValueError``).

    The thesis gives only the total duration. The App. G ratios ``v̄/ā = 1`` s and
    ``ā/j̄ = 0.005`` s are kept, so that a pass of ``T = π/v̄ + 1.005`` s has
    ``v̄ = π / (T − 1.005)`` (App. G, total ``T = D/v̄ + v̄/ā + ā/j̄``).
    """
    tp = 0.5 * float(duration)
    # the cruise phase must exist: π/v̄ >= v̄/ā + ā/j̄ = 1.005 s, i.e. a pass >= 2.01 s
    if not (math.isfinite(tp) and tp >= 2.01):
        raise ValueError(f"duration must be >= 4.02 s (two passes of >= 2.01 s), "
                         f"got {duration!r}")
    v = math.pi / (tp - 1.005)
    a, j = v, v / 0.005
    p1 = JerkLimitedProfile(t0, 0.0, math.pi, v, a, j)
    p2 = JerkLimitedProfile(t0 + tp, math.pi, -math.pi, v, a, j)
    return p1, p2


@dataclass(frozen=True)
class Timeline:
    """The event times of §2.8.2 (s) and the references' parameters.

    Defaults are the thesis's: moves in 1–6 s and 6–8.5 s, FT-HIC from 11.5 s, the force
    set-point from 13.5 s, the circle (``R = 0.0625`` m, 12.254 s) from 18 s, the push-off
    at 36–36.5 s and the joint controller from 39.5 s. ``back_duration`` (the return move's
    length, which the thesis does not state) is the length of the first move.
    """

    t_move1: float = 1.0
    d_move1: float = 5.0
    d_move2: float = 2.5
    t_hic: float = 11.5
    t_force: float = 13.5
    t_circle: float = 18.0
    d_circle: float = 12.254
    radius: float = 0.0625
    t_push: float = 36.0
    d_push: float = 0.5
    t_back: float = 39.5
    back_duration: float = 5.0
    f_contact: float = -10.0
    f_push: float = 10.0
    k_n_hold: float = 1100.0

    def __post_init__(self) -> None:
        order = (("t_move1", self.t_move1), ("t_hic", self.t_hic), ("t_force", self.t_force),
                 ("t_circle", self.t_circle), ("t_push", self.t_push),
                 ("t_back", self.t_back))
        for nm, v in order + (("d_move1", self.d_move1), ("d_move2", self.d_move2),
                              ("d_circle", self.d_circle), ("radius", self.radius),
                              ("d_push", self.d_push), ("back_duration", self.back_duration)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{nm} must be a finite number >= 0, got {v!r}")
        ends = {"t_hic": self.t_move1 + self.d_move1 + self.d_move2,
                "t_circle": self.t_force, "t_push": self.t_circle + self.d_circle,
                "t_back": self.t_push + self.d_push}
        for nm, v in order:
            if nm in ends and v < ends[nm] - 1e-12:
                raise ValueError(f"{nm} = {v} must be >= {ends[nm]} (the previous phase's end)")

    @property
    def t_end(self) -> float:
        """End of the return move."""
        return self.t_back + self.back_duration


#: encoder resolution (rad): 655360 pulses per revolution (§2.8.1)
ENCODER_STEP = 2.0 * math.pi / 655360
#: cut-off of the velocity filter (Hz), §2.8.1
VELOCITY_CUTOFF = 80.0

#: phase codes of the log
PHASE_JOINT, PHASE_HOLD, PHASE_FORCE, PHASE_PUSH, PHASE_RELEASE, PHASE_BACK = range(6)


class WhiteboardController:
    """The §2.8.2 sequence on the RRR arm (see the module docstring).

    Parameters
    ----------
    model : SerialChain
        The controller's model of the arm (``M̂``, ``ĉ``, ``ĝ``, kinematics).
    theta : mapping
        ``{"A": θ_A, "B": θ_B, "C": θ_C}`` (rad).
    a4 : float
        Whiteboard offset (m): ``r_e,n = p_y + a4``.
    tangents : (2, 3) array_like
        The contact's tangent directions ``t_1, t_2`` (what the engine's tangential impulses
        refer to).
    timeline : Timeline
    period : float
        Sample time ``T_s`` (s).
    kp, kv : float
        Joint-space gains (1/s², 1/s), ``> 0``.
    gains_hold, gains_force : ImpedanceGains
        FT-HIC gains with ``k_d,n = 1100`` and ``k_d,n = 0``.
    tau_max : (3,) array_like
        Symmetric torque limits (N m).
    filter_cutoff : float
        Force-sensor low-pass cut-off (Hz); ``0`` reads the force unfiltered.
    encoder : bool
        Measure as the experiment does (§2.8.1): joint angles quantised to the encoders'
        655360 pulses per revolution and velocities by differencing them, filtered by a
        4th-order Butterworth at 80 Hz. ``False`` (default): the engine's ``(q, u)``.
    actuator_gain : (3,) array_like
        True actuator gain relative to the nominal (2.109) per joint, ``> 0``: the arm
        receives ``actuator_gain ⊙ τ``; the log's ``tau`` is the controller's ``τ``.
    n_log : int
        Rows preallocated for the log (one per sample).
    """

    def __init__(self, model: SerialChain, theta: dict, a4: float, tangents: ArrayLike,
                 timeline: Timeline, *, period: float, kp: float, kv: float,
                 gains_hold: ImpedanceGains, gains_force: ImpedanceGains,
                 tau_max: ArrayLike, filter_cutoff: float = 50.0, encoder: bool = False,
                 actuator_gain: ArrayLike = (1.0, 1.0, 1.0), n_log: int = 0) -> None:
        for nm, v in (("kp", kp), ("kv", kv)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{nm} must be a finite number > 0, got {v!r}")
        if not (math.isfinite(filter_cutoff) and filter_cutoff >= 0):
            raise ValueError(f"filter_cutoff must be >= 0 (Hz), got {filter_cutoff!r}")
        g = np.asarray(actuator_gain, dtype=np.float64)
        if g.shape != (3,) or not (np.all(np.isfinite(g)) and np.all(g > 0)):
            raise ValueError(f"actuator_gain must be 3 finite numbers > 0, got {actuator_gain!r}")
        self.actuator_gain = g
        self.model = model
        self.theta = {k: np.asarray(theta[k], dtype=np.float64) for k in ("A", "B", "C")}
        self.a4 = float(a4)
        self.tangents = np.asarray(tangents, dtype=np.float64).reshape(2, 3)
        self.tl = timeline
        self.period = float(period)
        self.kp, self.kv = float(kp), float(kv)
        self.g_hold, self.g_force = gains_hold.packed, gains_force.packed
        self.tau_max = np.asarray(tau_max, dtype=np.float64)
        self.circle = circle_profile(timeline.t_circle, timeline.d_circle)
        self.filter = (ButterworthFilter(4, filter_cutoff, self.period, 3)
                       if filter_cutoff > 0 else None)
        self.encoder = bool(encoder)
        self.vel_filter = (ButterworthFilter(4, VELOCITY_CUTOFF, self.period, 3)
                           if self.encoder else None)
        self.clock = SampleClock(self.period)
        self.Jr = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        self.n_log = int(n_log)
        self._zero3 = np.zeros(3)
        self._q_id = np.array([1.0, 0.0, 0.0, 0.0])
        self._u6 = np.zeros(6)
        self.reset()

    # -- state ---------------------------------------------------------------------------
    def reset(self) -> None:
        """Clear the filter, the sample clock, the latched set-points and the log."""
        self.clock.reset()
        if self.filter is not None:
            self.filter.reset()
        if self.vel_filter is not None:
            self.vel_filter.reset()
        self.q_enc_prev: Array | None = None
        self.tau = np.zeros(3)
        self.r_set: Array | None = None      # task set-point latched at t_hic
        self.rn_release: float | None = None  # normal set-point latched at the release
        self.q_back: Array | None = None      # configuration latched at t_back
        n = self.n_log
        self.log = {k: np.zeros((n, d)) for k, d in (
            ("t", 1), ("q", 3), ("u", 3), ("tau", 3), ("tau_cmd", 3), ("F_raw", 3),
            ("F", 3), ("r_e", 3), ("r_d", 3), ("f_d", 1), ("q_d", 3), ("phase", 1))}
        self.k_log = 0

    # -- measurement ---------------------------------------------------------------------
    def raw_force(self, sensors: Sensors | None) -> Array:
        """The probe's force on the board (base frame, N) over the previous step:
        ``−(Λ_N n + Λ_T,1 t_1 + Λ_T,2 t_2)/h``."""
        if sensors is None or sensors.h <= 0 or len(sensors.Lambda_N) == 0:
            return np.zeros(3)
        ln = float(sensors.Lambda_N[0])
        lt = np.asarray(sensors.Lambda_T)[0]
        f_robot = ln * np.array([0.0, 1.0, 0.0]) + lt[0] * self.tangents[0] \
            + lt[1] * self.tangents[1]
        return -f_robot / sensors.h

    # -- references ----------------------------------------------------------------------
    def joint_reference(self, t: float, q: Array) -> tuple[Array, Array, Array]:
        """``(θ_d, θ̇_d, θ̈_d)`` of the joint phases (2.110)."""
        tl, th = self.tl, self.theta
        if t >= tl.t_back:
            if self.q_back is None:
                self.q_back = q.copy()
            p, v, a = cycloidal(t - tl.t_back, tl.back_duration, self.q_back, th["A"])
        elif t < tl.t_move1 + tl.d_move1:
            p, v, a = cycloidal(t - tl.t_move1, tl.d_move1, th["A"], th["B"])
        else:
            p, v, a = cycloidal(t - tl.t_move1 - tl.d_move1, tl.d_move2, th["B"], th["C"])
        return p.reshape(3), v.reshape(3), a.reshape(3)

    def tangential_reference(self, t: float) -> tuple[Array, Array, Array]:
        """``(r_d,t, ṙ_d,t, r̈_d,t)``: the latched set-point, then the half circle."""
        c = self.r_set[1:]
        if t < self.tl.t_circle:
            return c.copy(), np.zeros(2), np.zeros(2)
        p1, p2 = self.circle
        prof = p1 if t < p2.t0 else p2
        s, sd, sdd, _ = prof.evaluate(t)
        r, rd, rdd = half_circle(s, sd, sdd, c, self.tl.radius)
        return r, rd, rdd

    # -- the law -------------------------------------------------------------------------
    def __call__(self, t: float, q: Array, u: Array, sensors: Sensors | None = None) -> Array:
        """Joint torque at ``(t, q, u)``: runs the samples due and returns the newest output."""
        q = np.array(q, dtype=np.float64)
        u = np.array(u, dtype=np.float64)
        F_raw = self.raw_force(sensors)
        for k in self.clock.due(t):
            self._sample(k * self.period, q, u, F_raw)
        return self.tau

    def measure(self, q: Array, u: Array) -> tuple[Array, Array]:
        """The joint measurement of one sample: ``(q, u)`` itself, or with ``encoder`` the
        quantised angles and their filtered backward difference (zero velocity at the first
        sample)."""
        if not self.encoder:
            return q, u
        q_m = np.round(q / ENCODER_STEP) * ENCODER_STEP
        prev = q_m if self.q_enc_prev is None else self.q_enc_prev
        self.q_enc_prev = q_m
        return q_m, self.vel_filter((q_m - prev) / self.period)

    def _sample(self, t: float, q: Array, u: Array, F_raw: Array) -> None:
        tl = self.tl
        q, u = self.measure(q, u)
        F = self.filter(F_raw) if self.filter is not None else F_raw
        M, b = mass_bias(self.model, q, u)
        p = ee_pose(self.model, q)[:3, 3]
        r_e = self.Jr @ p
        r_e[0] += self.a4
        r_d = np.full(3, np.nan)
        f_d = 0.0
        q_d = np.full(3, np.nan)
        if t < tl.t_hic or t >= tl.t_back:
            phase = PHASE_BACK if t >= tl.t_back else PHASE_JOINT
            q_d, qd_d, qdd_d = self.joint_reference(t, q)
            tau_cmd = M @ (qdd_d + self.kv * (qd_d - u) + self.kp * (q_d - q)) + b
        else:
            J = jacobian(self.model, q)[:3]
            Jdu = jdot_qdot(self.model, q, u)[:3]
            if self.r_set is None:
                self.r_set = r_e.copy()
            rt, rtd, rtdd = self.tangential_reference(t)
            rn = self.r_set[0]
            if t < tl.t_force:
                phase, g, f_d = PHASE_HOLD, self.g_hold, 0.0
            elif t < tl.t_push:
                phase, g, f_d = PHASE_FORCE, self.g_force, tl.f_contact
            elif t < tl.t_push + tl.d_push:
                phase, g, f_d = PHASE_PUSH, self.g_force, tl.f_push
            else:
                phase, g, f_d = PHASE_RELEASE, self.g_hold, 0.0
                if self.rn_release is None:
                    self.rn_release = float(r_e[0])
                rn = self.rn_release
            r_d = np.array([rn, rt[0], rt[1]])
            rd_d = np.array([0.0, rtd[0], rtd[1]])
            rdd_d = np.array([0.0, rtdd[0], rtdd[1]])
            Jbb = self.Jr @ J
            e_r = r_d - r_e
            de_r = rd_d - Jbb @ u
            e_f = self.Jr @ F - np.array([f_d, 0.0, 0.0])
            z = self._zero3
            task_law(g, e_r, de_r, e_f, rdd_d, self._q_id, z, z, z, 0.05, self._u6)
            qdd = np.linalg.solve(Jbb, self._u6[:3] - self.Jr @ Jdu)
            tau_cmd = M @ qdd + b + J.T @ F            # (2.45) without τ̂_f
        tau = np.clip(tau_cmd, -self.tau_max, self.tau_max)
        self.tau = self.actuator_gain * tau
        k = self.k_log
        if k < self.n_log:
            lg = self.log
            for key, val in (("t", t), ("q", q), ("u", u), ("tau", tau), ("tau_cmd", tau_cmd),
                             ("F_raw", F_raw), ("F", F), ("r_e", r_e), ("r_d", r_d),
                             ("f_d", f_d), ("q_d", q_d), ("phase", phase)):
                lg[key][k] = val
        self.k_log = k + 1
