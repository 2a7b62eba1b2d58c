"""IMPACT's master and slave controllers behind the controller contract (thesis ch. 4).

Both are sampled-data controllers of :mod:`nsmb.control.base`: ``reset()``,
``__call__(t, q, u, sensors) -> tau`` with ``tau`` of length 1 (a 1-DOF device), a sample
``period = Ts``, the output held between samples. The message from the other station arrives in
``sensors.received``; packets are :class:`Packet` ``(stamp, value, force)``.

* :class:`ImpactMaster` — master side of IMPACT (Smith predictor and estimator) with modes
``impact``,
  ``smith`` and ``plain`` (PERR (4.1)); it holds the round-trip model delay ``d_L`` of (4.20)
  as two ring buffers, and sends the command ``v`` (``sent``); optional estimator freeze (while
  the received contact force exceeds ``freeze_force``) and saturation ``|d̂| ≤ d̂_max``
  (against force wind-up in contact, both off by default).
* :class:`PerrSlave` — slave law (4.2) with the command ``v`` in place of ``q_m`` (step 5).
* :func:`measurement_packet` — what the slave station transmits: its measured position and
  contact force, sent before any law of the sample runs.
* :class:`LinearDevice` — a 1-DOF device (4.3)/(4.4) integrated exactly over a sample (ZOH).
* :func:`run_linear` — master device + channels + slave device through the contract; check 12
  compares it with the compiled loop of :mod:`nsmb.teleop.simulate`.

The channel (:class:`nsmb.teleop.channel.Channel`: the network's true delays, jitter and
losses) is owned by the simulation that couples the stations, not by the controllers (the
reasons are in :mod:`nsmb.control.base`). The master keeps its own filter states; it is
independent of the compiled loop's code.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from nsmb.control.base import SampleClock, Sensors
from nsmb.teleop.channel import Channel, as_delay_model
from nsmb.teleop.filters import estimate_step, sos_step, ss_step
from nsmb.teleop.models import Plant1DOF
from nsmb.teleop.simulate import (
    TeleopConfig,
    TeleopResult,
    _plant_advance,
    loop_status,
    realize,
)

Array = NDArray[np.float64]
#: ``t -> (q_ref, q̇_ref, q̈_ref)``, the operator reference in deviation coordinates.
Reference = Callable[[float], tuple[float, float, float]]


@dataclass(frozen=True)
class Packet:
    """One message on the channel: sample stamp, position-like value, measured force."""

    stamp: int
    value: float
    force: float = 0.0


def measurement_packet(k: int, q_s: float, f_e: float = 0.0) -> Packet:
    """The slave station's message of sample ``k``: measured position ``q_s`` (including a
    virtual output disturbance, if any) and contact force ``f_e``."""
    return Packet(k, float(q_s), float(f_e))


class SampledReference:
    """A reference given at the samples ``t_k = k Ts`` as arrays, as a :data:`Reference`.

    Parameters
    ----------
    q, qd, qdd : ndarray
        ``q_ref``, ``q̇_ref``, ``q̈_ref`` at ``t_k`` (deviation coordinates).
    Ts : float
        Sample period (s).
    """

    def __init__(self, q: Array, qd: Array, qdd: Array, Ts: float) -> None:
        self._q, self._qd, self._qdd = (np.asarray(a, float).tolist() for a in (q, qd, qdd))
        self.Ts = float(Ts)

    def __call__(self, t: float) -> tuple[float, float, float]:
        k = int(round(t / self.Ts))
        return self._q[k], self._qd[k], self._qdd[k]


@njit(cache=True)
def _master_kernel(Km, zKm, TA, TB, TC, TD, xT1, xT2, tmp, F, zF, w_buf, m_buf, est,
                   k, d_L, use_smith, use_est, frozen, dhat_max, qm, qref, y, ff):
    """Smith predictor, estimator and master law for one sample; ring buffers of length ``d_L``
    hold w and m."""
    i = k % d_L
    w = ss_step(TA, TB, TC, TD, xT1, tmp, qm)
    w_del = w_buf[i]  # value written at k − d_L (zero before)
    w_buf[i] = w
    qsp = w + y - w_del if use_smith else y
    mis = y - m_buf[i]
    if use_est:
        dh = est[0] if frozen else estimate_step(F, zF, mis, dhat_max)
    else:
        dh = 0.0
    est[0] = dh
    v = qm - dh
    m_buf[i] = ss_step(TA, TB, TC, TD, xT2, tmp, v)
    um = sos_step(Km, zKm, qref + qsp - 2.0 * qm) + ff
    return um, v, dh, mis


class ImpactMaster:
    """Master-side controller (IMPACT, Smith-only or plain PERR).

    A sampled-data controller (period ``cfg.Ts``) of the contract of :mod:`nsmb.control.base`.
    At sample ``k`` it reads the master device ``q = [q_m]``, ``u = [q̇_m]``, the reference
    ``reference(k Ts)`` and the newest slave packet ``sensors.received`` (its ``value`` is
    ``y``, its ``force`` drives the freeze), and computes ``τ_m`` (4.16) with the Smith
    predictor and the estimator of (4.20)–(4.30); ``sent`` is ``Packet(k, v)``.

    Parameters
    ----------
    cfg : TeleopConfig
        Design (ε, estimator, nominal models, nominal delay L, mode, compensation, d̂_max).
    reference : callable
        ``t -> (q_ref, q̇_ref, q̈_ref)`` of the operator (deviation coordinates); the
        derivatives feed the optional feedforward.
    freeze_force : float
        Freeze the estimate while the received slave force exceeds this value (``inf`` = off).

    Attributes
    ----------
    sent : Packet or None
        Message of the newest sample (the command ``v``), ``None`` before the first.
    dhat, mismatch : float
        Disturbance estimate ``d̂`` and model mismatch ``ℰ`` of the newest sample.
    frozen : bool
        The estimate was held at the newest sample.
    reference_sample : tuple
        ``(q_ref, q̇_ref, q̈_ref)`` of the newest sample.
    """

    def __init__(self, cfg: TeleopConfig, reference: Reference,
                 freeze_force: float = np.inf) -> None:
        if not freeze_force > 0:
            raise ValueError(f"freeze_force must be positive, got {freeze_force!r}")
        self.cfg = cfg
        self.reference = reference
        self.freeze_force = float(freeze_force)
        self.period = cfg.Ts
        self._clock = SampleClock(cfg.Ts)
        R = realize(cfg)
        self._R = R
        self.d_L = cfg.d_L
        self.reset()

    def reset(self) -> None:
        """Filters at rest, delay lines empty, no sample run."""
        R = self._R
        self._zKm = np.zeros((R.Km.shape[0], 2))
        self._zF = np.zeros((R.F.shape[0], 2))
        self._xT1 = np.zeros(R.TA.shape[0])
        self._xT2 = np.zeros(R.TA.shape[0])
        self._tmp = np.zeros(R.TA.shape[0])
        self._w = np.zeros(self.d_L)
        self._m = np.zeros(self.d_L)
        self._est = np.zeros(1)
        self._clock.reset()
        self._tau = 0.0
        self.sent: Packet | None = None
        self.dhat = 0.0
        self.mismatch = 0.0
        self.frozen = False
        self.reference_sample = (0.0, 0.0, 0.0)

    def __call__(self, t: float, q: Array, u: Array, sensors: Sensors) -> Array:
        """``[τ_m]`` of the newest sample ``t_k ≤ t`` (held between samples)."""
        for k in self._clock.due(t):
            self._sample(k, float(q[0]), float(u[0]), sensors.received)
        return np.array([self._tau])

    def _sample(self, k: int, qm: float, qdm: float, received: Packet | None) -> None:
        cfg, R = self.cfg, self._R
        qref, qdref, qddref = self.reference_sample = self.reference(k * self.period)
        y = received.value if received is not None else 0.0
        self.frozen = received is not None and abs(received.force) > self.freeze_force
        ff = (cfg.master_nominal.J * qddref + cfg.master_nominal.B * qdref) if cfg.feedforward \
            else 0.0
        um, v, self.dhat, self.mismatch = _master_kernel(
            R.Km, self._zKm, R.TA, R.TB, R.TC, R.TD, self._xT1, self._xT2, self._tmp, R.F,
            self._zF, self._w, self._m, self._est, k, self.d_L, cfg.mode != "plain",
            cfg.mode == "impact", self.frozen, float(cfg.dhat_max), qm, qref, y, ff)
        if cfg.comp_m.tau_c_hat > 0:
            um += cfg.comp_m(qdm)
        self._tau = um
        self.sent = Packet(k, v)


class PerrSlave:
    """Slave law (4.2) ``u_s = K_s (r − q_s)`` with ``r`` the newest received command.

    A sampled-data controller (period ``cfg.Ts``) of the contract of :mod:`nsmb.control.base`:
    ``q = [q_s]`` is the measured slave position (including a virtual output disturbance, if
    any), ``u = [q̇_s]``, ``sensors.received`` the newest master packet (its ``value`` is
    ``r``; ``None`` → ``r = 0``). Returns ``[τ_s]`` with the Coulomb compensation (4.53). The
    station's own message is :func:`measurement_packet`.
    """

    def __init__(self, cfg: TeleopConfig) -> None:
        self.cfg = cfg
        self.period = cfg.Ts
        self._clock = SampleClock(cfg.Ts)
        self._Ks = realize(cfg).Ks
        self.reset()

    def reset(self) -> None:
        """Filter at rest, no sample run."""
        self._z = np.zeros((self._Ks.shape[0], 2))
        self._clock.reset()
        self._tau = 0.0

    def __call__(self, t: float, q: Array, u: Array, sensors: Sensors) -> Array:
        """``[τ_s]`` of the newest sample ``t_k ≤ t`` (held between samples)."""
        for _ in self._clock.due(t):
            received = sensors.received
            r = received.value if received is not None else 0.0
            us = sos_step(self._Ks, self._z, r - float(q[0]))
            if self.cfg.comp_s.tau_c_hat > 0:
                us += self.cfg.comp_s(float(u[0]))
            self._tau = us
        return np.array([self._tau])


class LinearDevice:
    """1-DOF device (4.3)/(4.4) with optional Coulomb friction, advanced one sample (ZOH)."""

    def __init__(self, plant: Plant1DOF, Ts: float, substeps: int = 10, v_reg: float = 1e-4):
        from nsmb.teleop.models import zoh_plant

        self.plant = plant
        self.n_sub = substeps if plant.tau_c > 0 else 1
        self.Ad, self.bd = zoh_plant(plant, Ts / self.n_sub)
        self.v_reg = v_reg
        self.x = np.zeros(2)

    def reset(self) -> None:
        self.x[:] = 0.0

    def advance(self, tau: float) -> None:
        _plant_advance(self.x, self.Ad, self.bd, float(tau), self.n_sub, self.plant.tau_c,
                       self.v_reg)


def run_linear(cfg: TeleopConfig, qref: np.ndarray, d: np.ndarray | None = None,
               freeze_force: float = np.inf) -> TeleopResult:
    """Master device + channels + slave device, the controllers called through the contract.

    Per sample ``k``: the slave station sends its measurement
    (:func:`measurement_packet`), the master reads the newest delivered one and sends ``v``,
    the slave reads the newest delivered command; then both devices advance one sample with
    the actuation held (ZOH). Deviation coordinates; the same signals as
    :func:`nsmb.teleop.simulate.simulate_teleop` (used by check 12).
    """
    qref = np.asarray(qref, float)
    n = len(qref)
    d = np.zeros(n) if d is None else np.asarray(d, float)
    Ts = cfg.Ts
    qd = np.gradient(qref, Ts)
    qdd = np.gradient(qd, Ts)
    master = ImpactMaster(cfg, SampledReference(qref, qd, qdd, Ts), freeze_force)
    slave = PerrSlave(cfg)
    ms, sm = Channel(cfg.T1, Ts, n), Channel(cfg.T2, Ts, n)
    dev_m = LinearDevice(cfg.master, Ts, cfg.substeps, cfg.v_reg)
    dev_s = LinearDevice(cfg.slave, Ts, cfg.substeps, cfg.v_reg)
    at_m, at_s = Sensors(h=Ts), Sensors(h=Ts)
    rows = []
    d_l = d.tolist()
    xm, xs = dev_m.x, dev_s.x
    t0 = time.perf_counter()
    stop = n
    for k in range(n):
        t = k * Ts
        qm, vm = float(xm[0]), float(xm[1])
        qsp, vs = float(xs[0]), float(xs[1])
        qs = qsp + d_l[k]
        # the measurement goes out before any actuation is computed (no algebraic loop even
        # with zero delays): slave position, then the master's command, then the slave's law
        sm.send(k, measurement_packet(k, qs))
        _, at_m.received = sm.receive(k)
        tau_m = float(master(t, np.array([qm]), np.array([vm]), at_m)[0])
        ms.send(k, master.sent)
        _, at_s.received = ms.receive(k)
        tau_s = float(slave(t, np.array([qs]), np.array([vs]), at_s)[0])
        rows.append((qm, vm, qs, qsp, vs, master.sent.value, master.dhat, master.mismatch,
                     tau_m, tau_s))
        if not all(math.isfinite(x) for x in (qm, qs, tau_m, tau_s)):
            stop = k
            break
        dev_m.advance(tau_m)
        dev_s.advance(tau_s)
    wall = time.perf_counter() - t0
    a = np.full((n, 10), np.nan)
    a[: len(rows)] = rows
    out = dict(zip(("qm", "vm", "qs", "qsp", "vs", "v", "dhat", "mis", "tm", "ts"), a.T,
                   strict=True))
    status = loop_status(stop, n, Ts, [])
    dT1 = int(round(as_delay_model(cfg.T1).nominal / Ts))
    qdel = np.concatenate([np.full(min(dT1, n), qref[0]), qref[: n - dT1]]) if dT1 else qref.copy()
    return TeleopResult(t=np.arange(n) * Ts, qref=qref.copy(), qref_delayed=qdel, qm=out["qm"],
                        qs=out["qs"], qs_plant=out["qsp"], vm=out["vm"], vs=out["vs"], v=out["v"],
                        dhat=out["dhat"], mismatch=out["mis"], tau_m=out["tm"], tau_s=out["ts"],
                        d=d.copy(), config=cfg, wall_s=wall, status=status)


__all__ = ["Packet", "measurement_packet", "SampledReference", "ImpactMaster", "PerrSlave",
           "LinearDevice", "run_linear"]
