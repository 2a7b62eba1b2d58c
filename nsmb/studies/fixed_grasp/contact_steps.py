"""Per-step record of the fixed grasp's environment contact (``contact_steps.npz``).

The scene records its signals every ``record_every`` steps; a researcher checking the contact
law wants every step. The spatial engine already writes the environment row's impulses, gap,
velocities and the solver record of every step into preallocated arrays inside its compiled
loop (:func:`nsmb.engine.run_steps`); this module only converts them, after the run, into
the scene's world-frame layout — nothing is added to the hot loop.

Fields (``n`` steps; step ``k`` spans ``[t[k], t[k+1]]``; impulses on the object, N s):

- ``t`` (n+1): step boundaries; ``record_steps`` (n_rec+1): the steps at the records, so
  recorded interval ``j`` of ``trajectory.npz`` is steps ``record_steps[j] … record_steps[j+1]−1``;
- ``lambda_n`` (n): normal impulse ``Λ_N`` of the row (``0`` when the row is not in the step
  problem); for the explicit Kelvin–Voigt force (``contact=kelvin-voigt``) the impulse the step
  applied, ``h f_KV(q_M, u_A)`` — negative when the unclamped damper pulls;
- ``lambda_t`` (n × 2): tangential impulse ``Λ_T`` on the object, world x, y (zero without
  friction);
- ``gap`` (n): ``g_N(q_M)`` (m), the gap the step tested (activity ``g_N ≤ gap_tol``);
- ``gamma_n`` (n), ``gamma_t`` (n × 2, world x, y): the contact point's velocity after the step,
  ``W(q_M)ᵀ u_E`` (m/s; the object's surface point, not its centre);
- ``active`` (n, int): the row was in the step problem;
- ``xi_n`` (n, rows only): the normal row's complementarity variable, ``Λ_N ≥ 0 ⊥ ξ_N ≥ 0``:
  ``ξ_N = γ_N`` for the rigid row (``e_N = 0``), ``γ_N + Λ_N/(h s) + k g_N(q_M)/s`` with
  ``s = d + h k/2`` for the compliant one (:mod:`nsmb.spatial.step`);
- ``mu`` (scalar): the row's friction coefficient;
- ``residual`` (n), ``iterations`` (n), ``status`` (n): each step problem's natural-map residual
  (of the whole problem, welds included), prox sweeps and status (0 solved).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from nsmb.spatial import SpatialModel

Array = np.ndarray


def contact_steps(model: SpatialModel, r, h: float, record_steps: list[int]) -> dict[str, Array]:
    """The per-step record (module docstring) of the environment of run ``r`` (a
    :class:`nsmb.spatial.SpatialResult` of ``model``); ``record_steps`` as recorded."""
    n = int(r.lambda_b.shape[0])
    (qs, us), = model.layout()["bodies"]
    out: dict[str, Array] = {"t": np.asarray(r.t, dtype=float),
                             "record_steps": np.asarray(record_steps, dtype=np.int64)}
    if model.contacts:
        ct = model.contacts[0]
        nrm = np.asarray(ct.plane_normal, dtype=float)
        t1, t2 = ct.tangents()
        ln = r.lambda_n[:, 0].copy()
        P_t = r.lambda_t[:, 0, 0:1] * t1 + r.lambda_t[:, 0, 1:2] * t2
        g_t = r.gamma_t[:, 0, 0:1] * t1 + r.gamma_t[:, 0, 1:2] * t2
        gap, g_n = r.gap[:, 0].copy(), r.gamma_n[:, 0].copy()
        active = (np.asarray(r.n_active) > 0).astype(np.int64)
        xi = g_n.copy()
        if ct.compliant:
            s = ct.d + 0.5 * h * ct.k
            xi += ln / (h * s) + ct.k * gap / s
        out["xi_n"] = np.where(active > 0, xi, np.nan)
        mu = float(ct.mu)
    else:
        kv = model.kelvin_voigt[0]
        nrm = np.asarray(kv.plane_normal, dtype=float)
        ln = h * r.kv_force[:, 0]
        P_t = np.zeros((n, 3))
        # the object at q_M (position advanced linearly, orientation by Exp of the body rate)
        # and its surface point −r n after the step, as the row's W(q_M)ᵀ u_E
        qA, uA, uE = r.q[:n], r.u[:n], r.u[1 : n + 1]
        xM = qA[:, qs.start:qs.start + 3] + 0.5 * h * uA[:, us.start:us.start + 3]
        quat = qA[:, qs.start + 3:qs.start + 7]
        RM = (Rotation.from_quat(quat[:, [1, 2, 3, 0]])
              * Rotation.from_rotvec(0.5 * h * uA[:, us.start + 3:us.start + 6]))
        w_world = RM.apply(uE[:, us.start + 3:us.start + 6])
        v_c = uE[:, us.start:us.start + 3] + np.cross(w_world, -kv.radius * nrm)
        gap = (xM - np.asarray(kv.plane_point)) @ nrm - kv.radius
        g_n = v_c @ nrm
        g_t = v_c - g_n[:, None] * nrm
        active = (gap <= 0.0).astype(np.int64)
        mu = 0.0
    out.update(lambda_n=ln, lambda_t=P_t[:, 0:2].copy(), gap=gap, gamma_n=g_n,
               gamma_t=g_t[:, 0:2].copy(), active=active, mu=np.array(mu),
               residual=np.asarray(r.residual, dtype=float),
               iterations=np.asarray(r.iterations, dtype=np.int64),
               status=np.asarray(r.step_status, dtype=np.int64))
    return out


def interval_sums(steps: dict[str, Array]) -> tuple[Array, Array]:
    """``(lambda_n, lambda_t)`` of each recorded interval: the sum of its steps' impulses
    (``n_rec × 1``, ``n_rec × 2``; N s), i.e. the interval's mean force times its length."""
    idx = steps["record_steps"]
    if len(idx) < 2:
        return np.zeros((0, 1)), np.zeros((0, 2))
    start = idx[:-1]
    return (np.add.reduceat(steps["lambda_n"], start)[:, None],
            np.add.reduceat(steps["lambda_t"], start, axis=0))
