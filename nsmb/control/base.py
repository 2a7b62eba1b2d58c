"""The controller contract every nsmb controller implements.

One contract, for the engine's continuous-time controllers and for sampled-data ones:

``reset() -> None``
    Clear the internal state (filters, integrators, delay lines, the sample clock). A run
    starts from a reset controller.
``__call__(t, q, u, sensors) -> tau``
    Generalized actuation, an array of length ``n_u`` (the number of generalized velocities of
    the system the controller drives), zero on unactuated coordinates. ``(t, q, u)`` is the
    measured state; :class:`Sensors` carries everything else a controller may measure.

The engine evaluates a controller once per time step at the step's midpoint
``(t_M, q_M, u_A)`` with a zero-order hold over the step (the thesis does not say how) and
adds ``tau`` to the smooth forces ``h`` of (3.39). Controllers never reach into the engine.

Three optional parts, each used where it applies and nowhere else:

``compiled_law() -> ControlLaw | None``
    The same law as plain data for the engine's compiled loop (:mod:`nsmb.control.laws`), so
    the engine evaluates it without a Python call per step (e.g.
    :class:`nsmb.control.pd.PDGravityController`).
``period`` (float, s)
    A sampled-data controller computes its output at the samples ``t_k = k·period`` only and
    holds it in between (zero-order hold); it may be called at any rate and tracks the samples
    with a :class:`SampleClock`. Called at ``t``, it runs every sample ``t_k ≤ t`` it has not
    run yet, on the measurement of that call, and returns the output of the newest one. The
    IMPACT controllers of :mod:`nsmb.teleop.controllers` are sampled-data controllers.
``sent``
    A controller whose law produces a message for another station (IMPACT's master sends the
    command ``v`` to the slave, thesis Fig. 4.4) exposes the message of its newest sample as
    ``sent``; the message it receives arrives in ``sensors.received``.

Where the communication delay lives. The channel between two stations (the network: its true
delays ``T1``, ``T2``, their jitter and losses) is a separate object owned by the simulation
that couples the stations (:class:`nsmb.teleop.channel.Channel`), not a part of either
controller: a controller cannot know the network's delay, only its own model of it, and a
study varies the network (constant, time-varying, lossy) with the controllers unchanged. What
a controller holds inside are its own delay lines: IMPACT's master keeps the round-trip model
delay ``e^{-2Ls}`` of (4.20) as ring buffers, cleared by :meth:`Controller.reset`. Measurements
that a station transmits (the slave's position and contact force) are sensor data: the
simulation sends them before any law of the sample is evaluated, so a zero-delay loop has no
algebraic loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray


@dataclass
class Sensors:
    """What a controller may measure besides ``(t, q, u)``.

    Attributes
    ----------
    Lambda_N, Lambda_T : ndarray
        Normal and tangential contact impulses of the previous step, per contact (N·s).
    g_N : ndarray
        Normal gaps at the previous step's midpoint (m).
    h : float
        Time step (s); ``Lambda / h`` is the mean contact force over the step.
    extra : dict
        Scene-specific measurements (e.g. an end-effector wrench from a compliant wall).
    received : object or None
        The newest message the channel has delivered from the other station of a
        teleoperation system (a :class:`nsmb.teleop.controllers.Packet`), ``None`` before the
        first arrival or when nothing communicates.
    """

    Lambda_N: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    Lambda_T: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    g_N: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    h: float = 0.0
    extra: dict = field(default_factory=dict)
    received: Any = None


@runtime_checkable
class Controller(Protocol):
    """Generalized actuation from the measured state (the contract of this module).

    ``__call__(t, q, u, sensors)`` returns an array of length ``n_u`` (the number of
    generalized velocities of the system it drives), zero on unactuated coordinates.
    """

    def reset(self) -> None:
        """Clear internal state (filters, delay lines, integrators, sample clock)."""
        ...

    def __call__(
        self,
        t: float,
        q: NDArray[np.float64],
        u: NDArray[np.float64],
        sensors: Sensors,
    ) -> NDArray[np.float64]:
        ...


class SampleClock:
    """The samples ``t_k = k T`` of a sampled-data controller (zero-order hold between them).

    Parameters
    ----------
    period : float
        Sample period ``T`` (s), > 0.

    Notes
    -----
    ``t`` is compared with the sample instants with a relative slack of 1e-9 sample, so
    ``t = k T`` computed in floating point counts as sample ``k``.
    """

    def __init__(self, period: float) -> None:
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be a positive number of seconds, got {period!r}")
        self.period = float(period)
        self.reset()

    def reset(self) -> None:
        """No sample run yet."""
        self.k = -1

    def due(self, t: float) -> range:
        """The samples ``k`` with ``t_k ≤ t`` not run yet (empty between samples); marks them
        as run."""
        k_now = math.floor(t / self.period + 1e-9)
        done = range(self.k + 1, k_now + 1)
        self.k = max(self.k, k_now)
        return done
