"""The event log: impacts, contact open/close and stick–slip transitions per contact.

Computed after the run from the per-step arrays (vectorised, outside the hot loop). A contact
is *closed* in step ``k`` when it carries a normal impulse, ``Lambda_N > 0``. A closed contact
*slips* when ``|gamma_T| > v_tol`` (the post-step tangential velocity; spec §10 A3 uses
1e-6 m/s) and *sticks* otherwise. An *impact* is a closed step whose pre-step normal velocity
``gamma_N^- = W_N^T u_A`` is below ``-impact_tol``; it is logged with ``gamma_N^-`` and
``gamma_N^+``. Event times are step midpoints ``t_k + h/2``.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def detect_events(t: np.ndarray, lambda_n: np.ndarray, gamma_n: np.ndarray,
                  gamma_t: np.ndarray, gamma_n_pre: np.ndarray,
                  labels: list[str] | None = None, *, v_tol: float = 1e-6,
                  impact_tol: float = 1e-6) -> list[dict[str, Any]]:
    """Event list (sorted by step, then contact) from the per-step contact arrays.

    Parameters
    ----------
    t : (n+1,) array
    lambda_n, gamma_n, gamma_t, gamma_n_pre : (n, n_c) arrays
    labels : contact labels, optional
    v_tol : float
        Slip threshold on ``|gamma_T|`` (m/s).
    impact_tol : float
        Impact threshold on ``-gamma_N^-`` (m/s).

    Returns
    -------
    list of dict
        Keys ``type`` (``impact``, ``close``, ``open``, ``stick_to_slip``,
        ``slip_to_stick``), ``time``, ``step``, ``contact`` (index), ``label``; impacts add
        ``gamma_n_pre`` and ``gamma_n_post``.
    """
    n, nc = lambda_n.shape
    if n == 0 or nc == 0:
        return []
    tm = 0.5 * (t[:-1] + t[1:])
    closed = lambda_n > 0.0
    slip = closed & (np.abs(gamma_t) > v_tol)
    stick = closed & ~slip
    prev_closed = np.vstack([np.zeros((1, nc), bool), closed[:-1]])
    prev_slip = np.vstack([np.zeros((1, nc), bool), slip[:-1]])
    prev_stick = np.vstack([np.zeros((1, nc), bool), stick[:-1]])
    kinds = {
        "close": closed & ~prev_closed,
        "impact": closed & (gamma_n_pre < -impact_tol),
        "open": ~closed & prev_closed,
        "stick_to_slip": slip & prev_stick,
        "slip_to_stick": stick & prev_slip,
    }
    order = {"close": 0, "impact": 1, "stick_to_slip": 2, "slip_to_stick": 3, "open": 4}
    rows = []
    for kind, mask in kinds.items():
        ks, cs = np.nonzero(mask)
        for k, c in zip(ks.tolist(), cs.tolist(), strict=True):
            rows.append((k, c, order[kind], kind))
    rows.sort()
    out = []
    for k, c, _, kind in rows:
        ev: dict[str, Any] = {"type": kind, "time": float(tm[k]), "step": int(k),
                              "contact": int(c),
                              "label": labels[c] if labels is not None else str(c)}
        if kind == "impact":
            ev["gamma_n_pre"] = float(gamma_n_pre[k, c])
            ev["gamma_n_post"] = float(gamma_n[k, c])
        out.append(ev)
    return out
