"""From recorded steps to replay frames: sampling, mean contact forces, contact states.

A run at Δt = 4e-5 s has 25 000 steps per simulated second; the replay shows
``fps`` frames per second of playback and ``speed`` simulated seconds per
playback second, so frame ``k`` shows the recorded state nearest to
``t_0 + k·speed/fps``. Impulses of the steps between two frames are summed and
divided by the elapsed time (mean contact force over the window), so an impact
that falls between two frames still shows up. Contact states per step follow
the contact laws of :mod:`nsmb.events`: closed where ``Λ_N > 0``, slipping where
closed and ``|γ_T| > v_slip``, an impact where a contact closes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nsmb.events import OPEN, RELEASE_MARGIN, SLIP, STICK, contact_modes, slip_speed

__all__ = ["OPEN", "SLIP", "STICK", "Frames", "frame_times", "sample", "step_states"]
from nsmb.viz.replay_data import ReplayData

F64 = NDArray[np.float64]



@dataclass
class Frames:
    """Sampled replay frames.

    Attributes
    ----------
    times : (K,) simulated times of the frames.
    index : (K,) index of the recorded state shown in each frame.
    force_n, force_t : (K, n_c) / (K, n_t) mean contact forces over each frame's window (N).
    state : (K, n_c) OPEN / STICK / SLIP at the last step of the window.
    impact : (K, n_c) bool, a contact closed (or an ``impact`` event fell) in the window.
    fps, speed : playback frame rate and simulated seconds per playback second.
    """

    times: F64
    index: NDArray[np.int64]
    force_n: F64
    force_t: F64
    state: NDArray[np.int8]
    impact: NDArray[np.bool_]
    fps: float
    speed: float

    @property
    def n_frames(self) -> int:
        return int(self.times.size)


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


def frame_times(t0: float, t1: float, fps: float, speed: float) -> F64:
    """Simulated times ``t0 + k·speed/fps``, k = 0 … ⌊(t1 − t0)·fps/speed⌋."""
    fps, speed = _check_positive("fps", fps), _check_positive("speed", speed)
    dt = speed / fps
    k = int(np.floor((t1 - t0) / dt + 1e-9))
    return t0 + dt * np.arange(k + 1)


def step_states(data: ReplayData, v_slip: float = 1e-6,
                impact_tol: float = 1e-6) -> tuple[NDArray, NDArray]:
    """Per-step contact state (OPEN/STICK/SLIP) and impact flags, (n, n_c) each.

    The modes are the event log's (:func:`nsmb.events.contact_modes`: closed when
    ``Λ_N > 0``, micro-releases below the run's ``gap_tol`` + 1e-9 m merged). An impact is a
    closed step with pre-step normal velocity ``γ_N⁻ < −impact_tol`` when the run records
    ``gamma_n_pre``; otherwise a step where the contact closes.
    """
    ln = data.lambda_n
    nc = ln.shape[1]
    gap_tol = data.meta.get("gap_tol") if isinstance(data.meta, dict) else None
    gap = data.gap if data.gap.shape == ln.shape else None
    release = None if gap_tol is None else float(gap_tol) + RELEASE_MARGIN
    modes = contact_modes(ln, slip_speed(data.gamma_t, nc), gap, v_tol=v_slip,
                          release_gap=release)
    state = modes.mode.astype(np.int8)
    closed = ln > 0.0
    if data.gamma_n_pre is not None and data.gamma_n_pre.shape == closed.shape:
        impact = closed & (data.gamma_n_pre < -impact_tol)
    else:
        impact = np.zeros_like(closed)
        impact[1:] = closed[1:] & ~closed[:-1]
        if closed.shape[0]:
            impact[0] = closed[0] & (data.gamma_n[0] < 0)
    return state, impact


def _event_impacts(data: ReplayData, frames_t: F64, nc: int) -> NDArray[np.bool_]:
    """Frames whose window holds an ``impact`` event of events.json (any contact if none given)."""
    out = np.zeros((frames_t.size, nc), dtype=bool)
    for ev in data.events:
        if not isinstance(ev, dict):
            continue
        kind = str(ev.get("kind", ev.get("type", ""))).lower()
        t_ev = ev.get("t", ev.get("time"))
        if "impact" not in kind or t_ev is None:
            continue
        k = int(np.searchsorted(frames_t, float(t_ev), side="left"))
        if k >= frames_t.size:
            continue
        c = ev.get("contact")
        if isinstance(c, int) and 0 <= c < nc:
            out[k, c] = True
        else:
            out[k, :] = True
    return out


def sample(data: ReplayData, fps: float = 30.0, speed: float = 1.0, *,
           t_start: float | None = None, t_end: float | None = None,
           v_slip: float = 1e-6) -> Frames:
    """Sample ``data`` into replay frames (see module docstring).

    Parameters
    ----------
    fps : frames per second of playback (> 0).
    speed : simulated seconds per playback second (> 0); 0.1 is a 10× slow motion.
    t_start, t_end : simulated interval to show (default: the whole run).
    v_slip : tangential speed (m/s) above which a closed contact counts as slipping.
    """
    t = data.t
    t0 = t[0] if t_start is None else float(t_start)
    t1 = t[-1] if t_end is None else float(t_end)
    if not (t[0] <= t0 < t1 <= t[-1] + 1e-12):
        raise ValueError(f"t_start/t_end must satisfy {t[0]} <= t_start < t_end <= {t[-1]}, "
                         f"got {t0}, {t1}")
    times = frame_times(t0, t1, fps, speed)
    right = np.clip(np.searchsorted(t, times), 1, t.size - 1)
    left = right - 1
    index = np.where(np.abs(t[right] - times) < np.abs(times - t[left]), right, left)
    if t.size == 1:
        index = np.zeros(times.size, dtype=np.int64)
    index = index.astype(np.int64)

    # mean force over the steps between consecutive frames: steps j = i_{k-1} .. i_k - 1
    nc = data.n_contacts
    csum_n = np.vstack([np.zeros((1, nc)), np.cumsum(data.lambda_n, axis=0)])
    csum_t = np.vstack([np.zeros((1, data.lambda_t.shape[1])), np.cumsum(data.lambda_t, axis=0)])
    prev = np.concatenate([[index[0]], index[:-1]])
    elapsed = (t[index] - t[prev])[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        force_n = np.where(elapsed > 0, (csum_n[index] - csum_n[prev]) / elapsed, 0.0)
        force_t = np.where(elapsed > 0, (csum_t[index] - csum_t[prev]) / elapsed, 0.0)

    st, imp = step_states(data, v_slip)
    state = np.zeros((times.size, nc), dtype=np.int8)
    impact = np.zeros((times.size, nc), dtype=bool)
    if st.shape[0]:
        csum_i = np.vstack([np.zeros((1, nc), dtype=np.int64), np.cumsum(imp, axis=0)])
        has = index > prev
        last = np.clip(index - 1, 0, st.shape[0] - 1)
        state[has] = st[last[has]]
        impact = (csum_i[index] - csum_i[prev]) > 0
    impact |= _event_impacts(data, times, nc)
    return Frames(times=times, index=index, force_n=force_n, force_t=force_t, state=state,
                  impact=impact, fps=float(fps), speed=float(speed))
