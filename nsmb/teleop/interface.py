"""Per-sample master/slave controllers and devices of spec §10.

One controller interface for all sides: ``step(k, measurements, received) -> (actuation,
outgoing)``. Packets are :class:`Packet` ``(stamp, value, force)``; the :class:`~nsmb.teleop.
channel.Channel` delivers them with a delay and the receiver holds the newest one.

* :class:`ImpactMaster` — master side of IMPACT (spec §5.5 steps 1–4) with modes ``impact``,
  ``smith`` and ``plain`` (PERR (4.1)); optional estimator freeze (while the received contact
  force exceeds ``freeze_force``) and saturation ``|d̂| ≤ d̂_max`` (spec §10, both off by default).
* :class:`PerrSlave` — slave law (4.2) with the command ``v`` in place of ``q_m`` (step 5).
* :class:`LinearDevice` — a 1-DOF device (4.3)/(4.4) integrated exactly over a sample (ZOH).
* :func:`run_linear` — master device + channel + slave device through this interface; check 12
  compares it with the compiled loop of :mod:`nsmb.teleop.simulate`.

The master keeps its own filter states; it is independent of the compiled loop's code.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from nsmb.teleop.channel import Channel, as_delay_model
from nsmb.teleop.filters import sos_step, ss_step
from nsmb.teleop.models import Plant1DOF
from nsmb.teleop.simulate import (
    TeleopConfig,
    TeleopResult,
    _plant_advance,
    loop_status,
    realize,
)


@dataclass(frozen=True)
class Packet:
    """One message on the channel: sample stamp, position-like value, measured force."""

    stamp: int
    value: float
    force: float = 0.0


@njit(cache=True)
def _master_kernel(Km, zKm, TA, TB, TC, TD, xT1, xT2, tmp, F, zF, w_buf, m_buf, est,
                   k, d_L, use_smith, use_est, frozen, dhat_max, qm, qref, y, ff):
    """Spec §5.5 steps 2–4 for one sample; ring buffers of length ``d_L`` hold w and m."""
    i = k % d_L
    w = ss_step(TA, TB, TC, TD, xT1, tmp, qm)
    w_del = w_buf[i]  # value written at k − d_L (zero before)
    w_buf[i] = w
    qsp = w + y - w_del if use_smith else y
    mis = y - m_buf[i]
    if use_est:
        if frozen:
            dh = est[0]
        else:
            dh = sos_step(F, zF, mis)
            if dh > dhat_max:
                dh = dhat_max
            elif dh < -dhat_max:
                dh = -dhat_max
    else:
        dh = 0.0
    est[0] = dh
    v = qm - dh
    m_buf[i] = ss_step(TA, TB, TC, TD, xT2, tmp, v)
    um = sos_step(Km, zKm, qref + qsp - 2.0 * qm) + ff
    return um, v, dh, mis


class ImpactMaster:
    """Master-side controller of spec §5.5/§10 (IMPACT, Smith-only or plain PERR).

    Parameters
    ----------
    cfg : TeleopConfig
        Design (ε, estimator, nominal models, nominal delay L, mode, compensation, d̂_max).
    freeze_force : float
        Freeze the estimate while the received slave force exceeds this value (``inf`` = off).

    ``step(k, (q_m, q̇_m, q_ref, q̇_ref, q̈_ref), received)`` returns ``(τ_m, Packet(k, v))``;
    ``received`` is the newest :class:`Packet` from the slave or None.
    """

    def __init__(self, cfg: TeleopConfig, freeze_force: float = np.inf) -> None:
        if not freeze_force > 0:
            raise ValueError(f"freeze_force must be positive, got {freeze_force!r}")
        self.cfg = cfg
        self.freeze_force = float(freeze_force)
        R = realize(cfg)
        self._R = R
        self.d_L = cfg.d_L
        self.reset()

    def reset(self) -> None:
        """Filters at rest, buffers empty."""
        R = self._R
        self._zKm = np.zeros((R.Km.shape[0], 2))
        self._zF = np.zeros((R.F.shape[0], 2))
        self._xT1 = np.zeros(R.TA.shape[0])
        self._xT2 = np.zeros(R.TA.shape[0])
        self._tmp = np.zeros(R.TA.shape[0])
        self._w = np.zeros(self.d_L)
        self._m = np.zeros(self.d_L)
        self._est = np.zeros(1)
        self.dhat = 0.0
        self.mismatch = 0.0
        self.frozen = False

    def step(self, k: int, meas: tuple, received: Packet | None) -> tuple[float, Packet]:
        qm, qdm, qref, qdref, qddref = meas
        cfg, R = self.cfg, self._R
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
        return um, Packet(k, v)


class PerrSlave:
    """Slave law (4.2) ``u_s = K_s (r − q_s)`` with ``r`` the newest received command.

    ``step(k, (q_s, q̇_s, f_e), received)`` returns ``(τ_s, Packet(k, q_s, f_e))``; ``q_s`` is
    the measured slave position (including a virtual output disturbance, if any).
    """

    def __init__(self, cfg: TeleopConfig) -> None:
        self.cfg = cfg
        self._Ks = realize(cfg).Ks
        self.reset()

    def reset(self) -> None:
        self._z = np.zeros((self._Ks.shape[0], 2))

    @staticmethod
    def outgoing(k: int, meas: tuple) -> Packet:
        """The packet of sample ``k`` (measurements only, known before the actuation)."""
        return Packet(k, float(meas[0]), float(meas[2]))

    def step(self, k: int, meas: tuple, received: Packet | None) -> tuple[float, Packet]:
        qs, qds, _ = meas
        r = received.value if received is not None else 0.0
        us = sos_step(self._Ks, self._z, r - qs)
        if self.cfg.comp_s.tau_c_hat > 0:
            us += self.cfg.comp_s(qds)
        return us, self.outgoing(k, meas)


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
    """Master device + channel + slave device through the §10 interface (deviation coordinates).

    Same signals as :func:`nsmb.teleop.simulate.simulate_teleop` (used by check 12).
    """
    qref = np.asarray(qref, float)
    n = len(qref)
    d = np.zeros(n) if d is None else np.asarray(d, float)
    Ts = cfg.Ts
    qd = np.gradient(qref, Ts)
    qdd = np.gradient(qd, Ts)
    master, slave = ImpactMaster(cfg, freeze_force), PerrSlave(cfg)
    ms, sm = Channel(cfg.T1, Ts, n), Channel(cfg.T2, Ts, n)
    dev_m = LinearDevice(cfg.master, Ts, cfg.substeps, cfg.v_reg)
    dev_s = LinearDevice(cfg.slave, Ts, cfg.substeps, cfg.v_reg)
    rows = []
    qref_l, qd_l, qdd_l, d_l = qref.tolist(), qd.tolist(), qdd.tolist(), d.tolist()
    xm, xs = dev_m.x, dev_s.x
    t0 = time.perf_counter()
    stop = n
    for k in range(n):
        qm, vm = float(xm[0]), float(xm[1])
        qsp, vs = float(xs[0]), float(xs[1])
        qs = qsp + d_l[k]
        # measurement packets go out before any actuation is computed (no algebraic loop even
        # with zero delays): slave position, then the master's command, then the slave's law
        sm.send(k, slave.outgoing(k, (qs, vs, 0.0)))
        _, pkt_y = sm.receive(k)
        tau_m, pkt_m = master.step(k, (qm, vm, qref_l[k], qd_l[k], qdd_l[k]), pkt_y)
        ms.send(k, pkt_m)
        _, pkt_v = ms.receive(k)
        tau_s, _ = slave.step(k, (qs, vs, 0.0), pkt_v)
        rows.append((qm, vm, qs, qsp, vs, pkt_m.value, master.dhat, master.mismatch, tau_m,
                     tau_s))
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


__all__ = ["Packet", "ImpactMaster", "PerrSlave", "LinearDevice", "run_linear"]
