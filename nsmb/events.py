"""Contact modes and the event log: the one definition of closed, open, micro-release, stick,
slip and impact.

Everything nsmb reports about contact state reads it from here: the event log
(``events.json``, :func:`detect_events`), the grasp report and the sweep summaries of the
non-fixed grasp (:mod:`nsmb.studies.nonfixed_grasp.checks`), the replay's contact markers
(:mod:`nsmb.viz.frames`) and compare-grasps' "contact opened". Modes are computed after the
run from the per-step arrays (vectorised, outside the hot loop), per step ``k`` (the step
``t_k → t_{k+1}``) and contact ``c``:

* **closed**: the contact carries a normal impulse in the step, ``Λ_N > 0``;
* **slip**: closed and the tangential slip speed (the post-step tangential velocity
  ``|γ_T^E|``, or the Newton-law ``|ξ_T|``; the norm of both tangents in 3D) exceeds
  ``v_tol`` (default :data:`SLIP_TOL` = 1e-6 m/s); **stick**: closed and not slipping;
* **open**: not closed;
* **micro-release**: a run of open steps next to closed ones whose midpoint gaps
  ``g_N(q_M)`` all stay at or below ``release_gap`` (the activation threshold plus
  :data:`RELEASE_MARGIN` = 1e-9 m). The bodies did not separate: the gap drifted a few
  picometres positive from the velocity residue of a tolerance-limited solve, so the row
  left the active set for a step. Such a run takes the mode of the closed step before it
  (after it, at the start of a run), is logged as one ``micro_release`` event and is neither
  an opening nor a closing;
* **impact**: a step in which the contact carries a normal impulse and its pre-step normal
  velocity ``γ_N^- = W_N^T u_A`` is below ``-impact_tol``.

Event times are step midpoints ``t_k + h/2``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

OPEN, STICK, SLIP = 0, 1, 2
MODE_NAMES = {OPEN: "open", STICK: "stick", SLIP: "slip"}
#: Slip threshold on the tangential speed (m/s).
SLIP_TOL = 1e-6
#: Margin above the activation threshold under which an open run is a micro-release (m).
RELEASE_MARGIN = 1e-9

_ORDER = {"close": 0, "impact": 1, "stick_to_slip": 2, "slip_to_stick": 3, "open": 4,
          "micro_release": 5}


@dataclass(frozen=True)
class ContactModes:
    """Per-step contact modes of a run.

    Attributes
    ----------
    mode : (n, n_c) int64 array
        :data:`OPEN`, :data:`STICK` or :data:`SLIP` per step and contact, micro-releases
        merged.
    micro_releases : list of (contact, first_step, last_step, max_gap)
        The merged open runs (steps inclusive, ``max_gap`` in m).
    """

    mode: NDArray[np.int64]
    micro_releases: list[tuple[int, int, int, float]] = field(default_factory=list)

    def maintained(self, c: int) -> bool:
        """True if contact ``c`` is closed in every step (micro-releases merged)."""
        return bool(np.all(self.mode[:, c] != OPEN))

    def openings(self, c: int) -> int:
        """Number of closed → open transitions of contact ``c``."""
        m = self.mode[:, c]
        return int(np.sum((m[1:] == OPEN) & (m[:-1] != OPEN)))


def slip_speed(gamma_t: NDArray[np.float64], n_contacts: int) -> NDArray[np.float64]:
    """``|γ_T|`` per contact: the absolute value (planar) or the norm of the two tangent
    components ``[t1, t2]`` stored side by side (spatial, ``2 n_c`` columns)."""
    gamma_t = np.asarray(gamma_t, dtype=float)
    if gamma_t.ndim == 2 and gamma_t.shape[1] == 2 * n_contacts and n_contacts > 0:
        return np.hypot(gamma_t[:, 0::2], gamma_t[:, 1::2])
    return np.abs(gamma_t)


def contact_modes(lambda_n: NDArray[np.float64], slip: NDArray[np.float64],
                  gap: NDArray[np.float64] | None = None, *, v_tol: float = SLIP_TOL,
                  release_gap: float | None = None) -> ContactModes:
    """Classify every step of every contact (see the module docstring).

    Parameters
    ----------
    lambda_n : (n, n_c) array
        Normal impulses ``Λ_N`` of each step (N·s).
    slip : (n, n_c) array
        Tangential slip speed of each step (m/s), e.g. :func:`slip_speed` of ``γ_T^E``.
    gap : (n, n_c) array, optional
        Midpoint gaps ``g_N(q_M)`` (m). Without it (or without ``release_gap``) no open run
        is merged.
    v_tol : float
        Slip threshold (m/s).
    release_gap : float, optional
        Largest gap of a micro-release (m): the activation threshold ``gap_tol`` plus
        :data:`RELEASE_MARGIN`.

    Returns
    -------
    ContactModes
    """
    lambda_n = np.asarray(lambda_n, dtype=float)
    slip = np.asarray(slip, dtype=float)
    if slip.shape != lambda_n.shape:
        raise ValueError(f"slip must have the shape of lambda_n {lambda_n.shape}, got "
                         f"{slip.shape}")
    closed = lambda_n > 0.0
    mode = np.where(closed, np.where(slip > v_tol, SLIP, STICK), OPEN).astype(np.int64)
    micro: list[tuple[int, int, int, float]] = []
    if gap is not None and release_gap is not None and mode.size:
        gap = np.asarray(gap, dtype=float)
        if gap.shape != lambda_n.shape:
            raise ValueError(f"gap must have the shape of lambda_n {lambda_n.shape}, got "
                             f"{gap.shape}")
        n = mode.shape[0]
        for c in np.flatnonzero(closed.any(axis=0) & ~closed.all(axis=0)).tolist():
            m = mode[:, c]
            edges = np.diff(np.concatenate(([0], (m == OPEN).astype(np.int8), [0])))
            for s, e in zip(np.flatnonzero(edges == 1).tolist(),
                            np.flatnonzero(edges == -1).tolist(), strict=True):
                g = float(np.max(gap[s:e, c]))
                if g > release_gap:
                    continue
                fill = m[s - 1] if s > 0 else (m[e] if e < n else OPEN)
                if fill != OPEN:
                    m[s:e] = fill
                    micro.append((int(c), int(s), int(e - 1), g))
        micro.sort(key=lambda r: (r[1], r[0]))
    return ContactModes(mode, micro)


def detect_events(t: np.ndarray, lambda_n: np.ndarray, gamma_n: np.ndarray,
                  gamma_t: np.ndarray, gamma_n_pre: np.ndarray,
                  labels: list[str] | None = None, *, v_tol: float = SLIP_TOL,
                  impact_tol: float = 1e-6, gap: np.ndarray | None = None,
                  release_gap: float | None = None) -> list[dict[str, Any]]:
    """Event list (sorted by step, then contact) from the per-step contact arrays.

    Parameters
    ----------
    t : (n+1,) array
    lambda_n, gamma_n, gamma_n_pre : (n, n_c) arrays
    gamma_t : (n, n_c) or (n, 2 n_c) array
        Post-step tangential velocities (one or two tangents per contact).
    labels : contact labels, optional
    v_tol : float
        Slip threshold on the tangential speed (m/s).
    impact_tol : float
        Impact threshold on ``-gamma_N^-`` (m/s).
    gap : (n, n_c) array, optional
        Midpoint gaps; with ``release_gap``, open runs below it are micro-releases
        (:func:`contact_modes`).
    release_gap : float, optional
        Largest gap of a micro-release (m).

    Returns
    -------
    list of dict
        Keys ``type`` (``impact``, ``close``, ``open``, ``stick_to_slip``,
        ``slip_to_stick``, ``micro_release``), ``time``, ``step``, ``contact`` (index),
        ``label``; impacts add ``gamma_n_pre`` and ``gamma_n_post``; micro-releases add
        ``steps`` (their length) and ``max_gap`` (m).
    """
    lambda_n = np.asarray(lambda_n, dtype=float)
    n, nc = lambda_n.shape
    if n == 0 or nc == 0:
        return []
    modes = contact_modes(lambda_n, slip_speed(gamma_t, nc), gap, v_tol=v_tol,
                          release_gap=release_gap)
    tm = 0.5 * (t[:-1] + t[1:])
    mode = modes.mode
    closed = mode != OPEN
    slip = mode == SLIP
    stick = mode == STICK
    prev_closed = np.vstack([np.zeros((1, nc), bool), closed[:-1]])
    prev_slip = np.vstack([np.zeros((1, nc), bool), slip[:-1]])
    prev_stick = np.vstack([np.zeros((1, nc), bool), stick[:-1]])
    kinds = {
        "close": closed & ~prev_closed,
        "impact": (lambda_n > 0.0) & (np.asarray(gamma_n_pre) < -impact_tol),
        "open": ~closed & prev_closed,
        "stick_to_slip": slip & prev_stick,
        "slip_to_stick": stick & prev_slip,
    }
    rows: list[tuple[int, int, int, str, dict[str, Any]]] = []
    for kind, mask in kinds.items():
        ks, cs = np.nonzero(mask)
        for k, c in zip(ks.tolist(), cs.tolist(), strict=True):
            extra: dict[str, Any] = {}
            if kind == "impact":
                extra = {"gamma_n_pre": float(gamma_n_pre[k, c]),
                         "gamma_n_post": float(gamma_n[k, c])}
            rows.append((k, c, _ORDER[kind], kind, extra))
    for c, s, e, g in modes.micro_releases:
        rows.append((s, c, _ORDER["micro_release"], "micro_release",
                     {"steps": e - s + 1, "max_gap": g}))
    rows.sort(key=lambda r: r[:3])
    out = []
    for k, c, _, kind, extra in rows:
        ev: dict[str, Any] = {"type": kind, "time": float(tm[k]), "step": int(k),
                              "contact": int(c),
                              "label": labels[c] if labels is not None else str(c), **extra}
        out.append(ev)
    return out
