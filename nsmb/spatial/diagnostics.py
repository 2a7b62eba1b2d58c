"""Weld errors at the step midpoints of a spatial run (the β study, docs/fixed-grasp.md).

The step records the closure error at ``q_E`` (``SpatialResult.drift``); the rows, the forces
and the controller are evaluated at ``q_M``, where the weld error propagates as
``g_B(q_M') = (1 − 2β) g_B(q_M) + O(h²)`` (:mod:`nsmb.spatial.step`). This recomputes
``g_B(q_M)`` of every step from the recorded states with the engine's own kernels.
"""

from __future__ import annotations

import numpy as np

from nsmb.spatial.kinematics import advance, chain_fk, frames_at, weld_rows
from nsmb.spatial.model import SpatialModel


def midpoint_weld_errors(model: SpatialModel, q: np.ndarray, u: np.ndarray,
                         h: float) -> np.ndarray:
    """``g_B(q_M)`` (n × 6 per weld: ``o_b − o_a`` (m), ``½ Σ c_a × c_b`` (rad)) of the ``n``
    steps of a run with states ``q``, ``u`` (n+1 rows, e.g. ``SpatialResult.q``/``.u``) and
    step ``h``; ``q_M = q_k ⊕ (h/2) u_k``."""
    from nsmb.spatial.step import make_work

    q = np.asarray(q, dtype=float)
    u = np.asarray(u, dtype=float)
    if q.ndim != 2 or q.shape[1] != model.n_q or u.shape != (q.shape[0], model.n_u):
        raise ValueError(f"q, u must be (n+1) × n_q / n_u state rows, got {q.shape}, {u.shape}")
    if not (np.isfinite(h) and h > 0.0):
        raise ValueError(f"h must be a finite number > 0, got {h!r}")
    fl = model.flatten()
    w = make_work(fl)
    out = np.zeros((q.shape[0] - 1, w.gB.shape[0]))
    for k in range(out.shape[0]):
        advance(fl, q[k], u[k], 0.5 * h, w.qM)
        chain_fk(fl, w.qM, w.Tbuf, w.qbuf)
        frames_at(fl, w.qM, w.Tbuf, w.FP, w.FR, w.FJ, False)
        weld_rows(fl, w.FP, w.FR, w.FJ, w.gB, w.WB, False)
        out[k] = w.gB
    return out


def alternating_part(x: np.ndarray) -> np.ndarray:
    """Amplitude of the step-to-step alternating component ``(−1)^k a`` of each column of
    ``x`` (n × m): the RMS of the second difference / 4 (a smooth signal contributes
    ``h² ẍ / 4``)."""
    x = np.asarray(x, dtype=float)
    if x.shape[0] < 3:
        return np.zeros(x.shape[1:])
    d2 = (x[2:] - 2.0 * x[1:-1] + x[:-2]) / 4.0
    return np.sqrt(np.mean(d2**2, axis=0))
