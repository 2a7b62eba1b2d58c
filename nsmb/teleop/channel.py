"""The delayed communication channel between master and slave.

Packets ``(k', payload)`` sent at sample ``k'`` are delivered at ``k ≥ k' + d(k')``; the
receiver holds the newest delivered sample (zero-order hold) and drops packets older than the
newest one it already has. Delay models: constant, time-varying (an array of per-packet
delays, or seeded jitter), optional seeded dropouts. The thesis assumes a constant delay
(Sec. 4.6); the others are extensions for robustness studies.

Two equivalent realisations: :func:`receive_schedule` precomputes, for a whole run, which
packet each receiver holds at every sample (used by the compiled loop); :class:`Channel` is the
online FIFO used by the per-sample controllers (:mod:`nsmb.teleop.controllers`). A test checks
they agree.
"""

from __future__ import annotations

import heapq
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsmb.teleop.design import check_delay


def delay_samples(T: float, Ts: float, name: str = "delay") -> int:
    """Delay in samples ``round(T/Ts)``; warns when ``T/Ts`` is not an integer."""
    T = check_delay(name, T)
    if Ts <= 0:
        raise ValueError(f"Ts must be positive, got {Ts!r}")
    d = T / Ts
    di = int(round(d))
    if abs(d - di) > 1e-9 * max(1.0, d):
        warnings.warn(f"{name}={T} s is not a multiple of Ts={Ts} s; rounded to {di} samples",
                      stacklevel=2)
    return di


@dataclass(frozen=True)
class DelayModel:
    """Per-packet delay of one channel direction.

    Attributes
    ----------
    T : float
        Base delay (s), ≥ 0.
    jitter : float
        Extra delay, uniformly distributed in ``[0, jitter]`` seconds per packet (0 = constant).
        Successive delays are clamped to ``d(k+1) ≥ d(k) − 1`` so packets stay in order.
    drop : float
        Probability that a packet is lost, in ``[0, 1)``.
    seed : int
        Seed of the generator for jitter and dropouts (deterministic runs).
    samples : tuple or None
        Explicit per-packet delays in seconds (overrides ``T``/``jitter``); shorter than the run
        → the last value is held.
    """

    T: float = 0.0
    jitter: float = 0.0
    drop: float = 0.0
    seed: int = 0
    samples: tuple | None = None

    def __post_init__(self) -> None:
        check_delay("T", self.T)
        check_delay("jitter", self.jitter)
        if not (0.0 <= self.drop < 1.0):
            raise ValueError(f"drop must be a probability in [0, 1), got {self.drop!r}")
        if self.samples is not None:
            for x in self.samples:
                check_delay("samples", x)

    @property
    def nominal(self) -> float:
        """Mean delay (s), used for the reference of the slave error."""
        if self.samples is not None:
            return float(np.mean(self.samples))
        return self.T + 0.5 * self.jitter

    def per_packet(self, n: int, Ts: float) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """Delays in samples and the dropped mask for packets ``0 … n−1``."""
        # independent streams for delays and drops: a run of n packets is a prefix of a longer one
        seeds = np.random.SeedSequence(self.seed).spawn(2)
        rng_d, rng_p = (np.random.default_rng(c) for c in seeds)
        if self.samples is not None:
            sec = np.asarray(self.samples, float)
            if len(sec) < n:
                sec = np.concatenate([sec, np.full(n - len(sec), sec[-1])])
            d = np.rint(sec[:n] / Ts).astype(np.int64)
        else:
            d0 = delay_samples(self.T, Ts, "T")
            if self.jitter > 0:
                d = d0 + rng_d.integers(0, int(round(self.jitter / Ts)) + 1, size=n)
            else:
                d = np.full(n, d0, dtype=np.int64)
        if self.jitter > 0 or self.samples is not None:
            for k in range(1, n):  # keep order: d(k) >= d(k-1) - 1
                d[k] = max(d[k], d[k - 1] - 1)
        dropped = rng_p.random(n) < self.drop if self.drop > 0 else np.zeros(n, dtype=bool)
        return d, dropped


def as_delay_model(x: float | DelayModel) -> DelayModel:
    """Accept a plain delay in seconds or a :class:`DelayModel`."""
    return x if isinstance(x, DelayModel) else DelayModel(T=float(x))


def receive_schedule(delays: NDArray[np.int64], dropped: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Index of the packet the receiver holds at each sample (−1 before the first arrival).

    ``recv[k] = max{k' : k' + d(k') ≤ k, packet k' not dropped}``.
    """
    n = len(delays)
    arrival = np.arange(n) + delays
    best = np.full(n, -1, dtype=np.int64)
    ok = (~dropped) & (arrival < n)
    np.maximum.at(best, arrival[ok], np.arange(n)[ok])
    return np.maximum.accumulate(best)


class Channel:
    """Online packet channel (one direction) with newest-sample hold.

    Parameters
    ----------
    model : DelayModel or float
        Delay model (seconds) of this direction.
    Ts : float
        Controller sample time.
    n_max : int
        Longest run in samples (delays/dropouts are drawn once, deterministically).
    """

    def __init__(self, model: DelayModel | float, Ts: float, n_max: int) -> None:
        self.model = as_delay_model(model)
        self.Ts = float(Ts)
        self._d, self._drop = self.model.per_packet(int(n_max) + 1, self.Ts)
        self.reset()

    def reset(self) -> None:
        """Empty the channel; the receiver holds nothing."""
        self._queue: list[tuple[int, int, Any]] = []
        self.newest_index = -1
        self.newest: Any = None

    def send(self, k: int, payload: Any) -> None:
        """Send the packet stamped ``k`` (dropped packets vanish)."""
        if self._drop[k]:
            return
        heapq.heappush(self._queue, (k + int(self._d[k]), k, payload))

    def receive(self, k: int) -> tuple[int, Any]:
        """Deliver everything due at ``k``; return ``(stamp, payload)`` of the newest held packet.

        Returns ``(-1, None)`` before the first arrival.
        """
        while self._queue and self._queue[0][0] <= k:
            _, stamp, payload = heapq.heappop(self._queue)
            if stamp > self.newest_index:
                self.newest_index, self.newest = stamp, payload
        return self.newest_index, self.newest
