"""Teleoperation through the simulator: an engine-simulated planar RR arm as slave.

The teleoperated coordinate is the fingertip's x position, pushed against a surface (a
Kelvin–Voigt or a rigid unilateral wall normal to x). A local low-level servo (evaluated at
every engine step, like a robot's current loop) shapes the free-motion tip dynamics into the
1-DOF device of the teleoperation design, by task-space inverse dynamics:

``a_x = (f − B_s ẋ − C_s x)/J_s`` (the device (4.4)/(4.55) driven by the teleoperation force
``f``, held over the controller sample), ``a_y = k_y (y* − y) − d_y ẏ`` (tip height held),
``τ = M(q) J⁻¹ (a − J̇q̇) + C(q, q̇)q̇ + g(q)``.

Contact forces are not fed forward, so in contact the slave is no longer the free-motion model
(4.4) — a situation outside the thesis's free-motion results: the estimator reads the contact as an
output
disturbance of the polynomial class, and since ``A0(0) = 1`` gives integral-type absorption the
command is driven into the surface (force wind-up). The freeze and saturation options of
:class:`~nsmb.teleop.controllers.ImpactMaster` / :class:`~nsmb.teleop.simulate.TeleopConfig`
bound it; both are off by default.

The master (thesis setting, Remark 4.1) is a simulated 1-DOF device driven by ``K_{m,1}`` and
``q_ref``, advanced inside the controller every sample. Seen from the engine, the master station
and the network are the slave arm's environment: :class:`TeleopArmController` runs them at the
samples, with the IMPACT controllers of :mod:`nsmb.teleop.controllers` called through the
controller contract and the two channels owned here, as :func:`~nsmb.teleop.controllers.
run_linear` owns them for the linear devices.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from nsmb.control.base import SampleClock, Sensors
from nsmb.robots.planar import (
    planar_bias,
    planar_mass_matrix,
    planar_point_jacobian,
    planar_point_jdot_qdot,
    planar_point_position,
)
from nsmb.teleop.channel import Channel
from nsmb.teleop.controllers import ImpactMaster, LinearDevice, PerrSlave, measurement_packet
from nsmb.teleop.simulate import TeleopConfig


@njit(cache=True)
def _servo(lengths, com, masses, inertias, g, base, r, q, u, f, Js, Bs, Cs, x0, y0, ky, dy,
           M, b, J, a, p, out):
    """Task-space inverse dynamics of the tip point ``r`` of the last link (module docstring);
    writes ``out`` (2,), returns the tip's ``(x, ẋ)``. ``g`` is gravity along −y (m/s²)."""
    link = q.shape[0] - 1
    planar_point_position(lengths, base, q, link, r, p)
    planar_point_jacobian(lengths, base, q, link, r, J)
    planar_point_jdot_qdot(lengths, q, u, link, r, a)
    planar_mass_matrix(lengths, com, masses, inertias, q, M)
    planar_bias(lengths, com, masses, inertias, g, q, u, b)
    xd = J[0, 0] * u[0] + J[0, 1] * u[1]
    yd = J[1, 0] * u[0] + J[1, 1] * u[1]
    ax = (f - Bs * xd - Cs * (p[0] - x0)) / Js - a[0]
    ay = ky * (y0 - p[1]) - dy * yd - a[1]
    det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
    qdd0 = (J[1, 1] * ax - J[0, 1] * ay) / det
    qdd1 = (-J[1, 0] * ax + J[0, 0] * ay) / det
    out[0] = M[0, 0] * qdd0 + M[0, 1] * qdd1 + b[0]
    out[1] = M[1, 0] * qdd0 + M[1, 1] * qdd1 + b[1]
    return p[0], xd


class TeleopArmController:
    """Engine controller: master device + IMPACT master + channels + slave law + tip servo.

    The contract of :mod:`nsmb.control.base`: the teleoperation runs at the samples
    ``k Ts`` (the sample clock reads the engine step's start ``t_M − h/2``), the slave law's
    force is held between samples, and the tip servo runs at every engine step.

    Parameters
    ----------
    cfg : TeleopConfig
        Teleoperation design; ``cfg.slave`` is the device the servo imposes on the tip (its
        ``tau_c`` is ignored), ``cfg.master`` the simulated master device.
    chain : PlanarChain
        The RR arm of the engine model (same object as in its ``ChainBody``).
    x0, y0 : float
        Tip position at rest (origin of the teleoperated coordinate; held height).
    qref : callable
        ``qref(t) -> (q, q̇, q̈)`` of the operator reference in deviation coordinates.
    force : callable
        ``force(sensors) -> f_e`` measured contact force on the tip (N, ≥ 0 when pushing).
    gravity : float
        Gravity along −y of the engine model (the servo compensates it; planar kernels).
    freeze_force : float
        Estimator freeze threshold on the received force (``inf`` = off).
    ky, dy : float
        Tip-height servo gains (1/s², 1/s).
    n_samples : int
        Longest run in controller samples (sizes the channel's delay draws).
    """

    def __init__(self, cfg: TeleopConfig, chain, x0: float, y0: float, qref, force,
                 gravity: float = 0.0, freeze_force: float = np.inf, ky: float = 2500.0,
                 dy: float = 100.0, n_samples: int = 10**6) -> None:
        self.cfg, self.chain = cfg, chain
        self.x0, self.y0 = float(x0), float(y0)
        self.qref, self.force = qref, force
        self.g = float(gravity)
        self.ky, self.dy = float(ky), float(dy)
        self.master = ImpactMaster(cfg, qref, freeze_force)
        self.slave = PerrSlave(cfg)
        self.period = cfg.Ts
        self._clock = SampleClock(cfg.Ts)
        self._at_m, self._at_s = Sensors(h=cfg.Ts), Sensors(h=cfg.Ts)
        self.dev_m = LinearDevice(cfg.master, cfg.Ts, cfg.substeps, cfg.v_reg)
        self.n_samples = int(n_samples)
        self._ms = Channel(cfg.T1, cfg.Ts, self.n_samples)
        self._sm = Channel(cfg.T2, cfg.Ts, self.n_samples)
        self._arr = dict(lengths=np.asarray(chain.lengths, float), com=np.asarray(chain.com, float),
                         masses=np.asarray(chain.masses, float),
                         inertias=np.asarray(chain.inertias, float),
                         base=np.asarray(chain.base, float))
        self._M = np.zeros((2, 2))
        self._b = np.zeros(2)
        self._J = np.zeros((2, 2))
        self._a = np.zeros(2)
        self._p = np.zeros(2)
        self._tau = np.zeros(2)
        self._r = np.array([self._arr["lengths"][-1], 0.0])
        self.reset()

    def reset(self) -> None:
        """Master device at rest, controllers and channels reset, the log empty."""
        self.master.reset()
        self.slave.reset()
        self.dev_m.reset()
        self._ms.reset()
        self._sm.reset()
        self._clock.reset()
        self._f = 0.0
        self.log: dict[str, list] = {k: [] for k in (
            "t", "qref", "qm", "qs", "v", "dhat", "mismatch", "f_cmd", "f_e", "frozen")}

    def _sample(self, k: int, xs: float, vs: float, fe: float) -> None:
        t = k * self.period
        qm, vm = float(self.dev_m.x[0]), float(self.dev_m.x[1])
        qs = xs - self.x0
        self._sm.send(k, measurement_packet(k, qs, fe))
        _, self._at_m.received = self._sm.receive(k)
        tau_m = float(self.master(t, np.array([qm]), np.array([vm]), self._at_m)[0])
        self._ms.send(k, self.master.sent)
        _, self._at_s.received = self._ms.receive(k)
        self._f = float(self.slave(t, np.array([qs]), np.array([vs]), self._at_s)[0])
        self.dev_m.advance(tau_m)
        lg = self.log
        for key, val in (("t", t), ("qref", self.master.reference_sample[0]), ("qm", qm),
                         ("qs", qs), ("v", self.master.sent.value), ("dhat", self.master.dhat),
                         ("mismatch", self.master.mismatch), ("f_cmd", self._f), ("f_e", fe),
                         ("frozen", self.master.frozen)):
            lg[key].append(val)

    def __call__(self, t: float, q: np.ndarray, u: np.ndarray, sensors: Sensors) -> np.ndarray:
        """Joint torques of the tip servo; runs the teleoperation samples that are due."""
        ar = self._arr
        due = self._clock.due(t - 0.5 * sensors.h)
        if due:
            planar_point_position(ar["lengths"], ar["base"], q, 1, self._r, self._p)
            planar_point_jacobian(ar["lengths"], ar["base"], q, 1, self._r, self._J)
            xd = float(self._J[0] @ u)
            fe = float(self.force(sensors))
            for k in due:
                self._sample(k, float(self._p[0]), xd, fe)
        s = self.cfg.slave
        _servo(ar["lengths"], ar["com"], ar["masses"], ar["inertias"], self.g, ar["base"],
               self._r, np.asarray(q, float), np.asarray(u, float), self._f, s.J, s.B, s.C, self.x0,
               self.y0, self.ky, self.dy, self._M, self._b, self._J, self._a, self._p, self._tau)
        return self._tau.copy()

    def arrays(self) -> dict[str, np.ndarray]:
        """The per-sample log as arrays."""
        return {k: np.asarray(v) for k, v in self.log.items()}
