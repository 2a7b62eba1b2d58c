"""Operator references of the teleoperation studies: the repetitive App. G profile.

The single stroke is :class:`nsmb.references.JerkLimitedProfile` (App. G, corrected; shared with
the ch. 2 studies). The experiments of Sec. 4.5.3 repeat it out and back; the stroke and dwell are
not given, so [P] Δ = 0.1 m from p0 = 0.2 m and back without dwell (period 6.01 s ≈ "6 s").
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nsmb.references import JerkLimitedProfile

Array = NDArray[np.float64]

#: App. G values: p0 = 0.2 m, v̄ = 0.05 m/s, ā = 0.05 m/s², j̄ = 10 m/s³; stroke [P] 0.1 m.
APPG = dict(p0=0.2, stroke=0.1, v_max=0.05, a_max=0.05, j_max=10.0)


def appg_repetitive(
    t: Array,
    *,
    p0: float = APPG["p0"],
    stroke: float = APPG["stroke"],
    v_max: float = APPG["v_max"],
    a_max: float = APPG["a_max"],
    j_max: float = APPG["j_max"],
    dwell: float = 0.0,
    t_start: float = 0.0,
) -> tuple[Array, Array, Array, Array]:
    """Out-and-back App. G strokes repeated from ``t_start``: ``(q, q̇, q̈, jerk)`` at ``t``.

    Parameters
    ----------
    t : ndarray
        Sample times (s).
    p0, stroke : float
        Start position and stroke Δ (the profile needs Δ ≥ v̄(v̄/ā + ā/j̄) = 0.05025 m).
    v_max, a_max, j_max : float
        App. G bounds.
    dwell : float
        Rest at each end (s), ≥ 0.
    t_start : float
        Time of the first stroke; the profile rests at ``p0`` before.
    """
    if not (np.isfinite(dwell) and dwell >= 0):
        raise ValueError(f"dwell must be >= 0, got {dwell!r}")
    out = JerkLimitedProfile(0.0, p0, stroke, v_max, a_max, j_max)
    back = JerkLimitedProfile(0.0, p0 + stroke, -stroke, v_max, a_max, j_max)
    T = out.duration
    period = 2.0 * (T + dwell)
    t = np.asarray(t, float)
    tau = np.mod(np.maximum(t - t_start, 0.0), period)
    first = tau < T + dwell
    q = np.empty_like(t)
    qd = np.empty_like(t)
    qdd = np.empty_like(t)
    jk = np.empty_like(t)
    for mask, prof, tt in ((first, out, tau), (~first, back, tau - (T + dwell))):
        p, v, a, j = prof.evaluate(tt[mask])
        q[mask], qd[mask], qdd[mask], jk[mask] = p, v, a, j
    before = t < t_start
    q[before], qd[before], qdd[before], jk[before] = p0, 0.0, 0.0, 0.0
    return q, qd, qdd, jk


def appg_period(stroke: float = APPG["stroke"], v_max: float = APPG["v_max"],
                a_max: float = APPG["a_max"], j_max: float = APPG["j_max"],
                dwell: float = 0.0) -> float:
    """Period of the out-and-back cycle (6.01 s for the defaults)."""
    return 2.0 * (JerkLimitedProfile(0.0, 0.0, stroke, v_max, a_max, j_max).duration + dwell)
