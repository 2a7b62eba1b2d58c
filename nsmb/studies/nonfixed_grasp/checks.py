"""Per-step acceptance checks A1–A9 (:func:`report`) on a non-fixed-grasp trajectory.

The checks recompute the step quantities from the saved ``t, q, u`` with the closed-form
kinematics of :mod:`nsmb.studies.nonfixed_grasp.kinematics` (independent of the engine):
midpoint ``q_M = q_A + h/2 u_A``, force directions ``W(q_M)``, ``γ_A = Wᵀu_A``,
``γ_E = Wᵀu_E`` and ``ξ = γ_E + E γ_A`` (thesis (3.39)–(3.41)), and hold the saved impulses
``Λ_N, Λ_T`` against the Signorini–Coulomb–Newton laws on impulse level (§3.3) at every
step. Contact-mode classification and transition events are derived the same way.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from nsmb.events import MODE_NAMES, OPEN, RELEASE_MARGIN, SLIP, STICK, contact_modes
from nsmb.events import SLIP_TOL as EV_SLIP_TOL
from nsmb.studies.nonfixed_grasp.kinematics import contact_kinematics_batch
from nsmb.studies.nonfixed_grasp.params import CONTACT_LABELS, GraspParams

_Arr = NDArray[np.float64]

#: Sliding threshold on |ξ_T| (m/s), A3 (the event log's, :mod:`nsmb.events`).
SLIP_TOL = EV_SLIP_TOL
#: A closing contact is an impact if its pre-step normal velocity is below −IMPACT_TOL (m/s).
IMPACT_TOL = 1e-3
#: An open run whose midpoint gaps all stay below gap_tol + GAP_TOL (m) is a *micro-release*
#: (:mod:`nsmb.events`): not an opening; counted separately, the contact is maintained.
GAP_TOL = RELEASE_MARGIN

_MODE_NAME = MODE_NAMES


def _get(traj: object, name: str) -> _Arr:
    try:
        return np.asarray(traj[name])
    except (TypeError, KeyError, IndexError):
        return np.asarray(getattr(traj, name))


@dataclass
class StepData:
    """Recomputed per-step contact quantities (n steps × 2 contacts)."""

    t_M: _Arr
    gap_M: _Arr
    active: NDArray[np.bool_]
    LN: _Arr
    LT: _Arr
    gamma_A_N: _Arr
    gamma_A_T: _Arr
    gamma_E_N: _Arr
    gamma_E_T: _Arr
    xi_N: _Arr
    xi_T: _Arr
    mode: NDArray[np.int64]
    #: merged open runs ``(contact, first_step, last_step)`` (:func:`nsmb.events.contact_modes`)
    micro_releases: list[tuple[int, int, int]] = field(default_factory=list)


def step_data(p: GraspParams, traj: object) -> StepData:
    """Recompute the §5.2 step quantities of every step of ``traj``."""
    t, q, u = _get(traj, "t"), _get(traj, "q"), _get(traj, "u")
    LN, LT = _get(traj, "lambda_n"), _get(traj, "lambda_t")
    h = np.diff(t)
    qM = q[:-1] + 0.5 * h[:, None] * u[:-1]
    gap, WN, WT = contact_kinematics_batch(p, qM)
    gAN = np.einsum("nik,ni->nk", WN, u[:-1])
    gAT = np.einsum("nik,ni->nk", WT, u[:-1])
    gEN = np.einsum("nik,ni->nk", WN, u[1:])
    gET = np.einsum("nik,ni->nk", WT, u[1:])
    xiN = gEN + p.e_N * gAN
    xiT = gET + p.e_T * gAT
    active = gap <= p.gap_tol          # the step's active set: g_N(q_M) <= gap_tol
    if p.projection:
        # the engine's projection keeps a contact loaded in the previous step active while
        # g_N(q_M) <= projection_tol (nsmb.projection): the same rule here
        meta = getattr(traj, "metadata", None) or {}
        loaded = np.zeros_like(active)
        loaded[1:] = LN[:-1] > 0.0
        active |= loaded & (gap <= float(meta.get("projection_tol", 1e-10)))
    modes = contact_modes(np.where(active, LN, 0.0), np.abs(xiT), gap, v_tol=SLIP_TOL,
                          release_gap=p.gap_tol + GAP_TOL)
    return StepData(t[:-1] + 0.5 * h, gap, active, LN, LT, gAN, gAT, gEN, gET, xiN, xiT,
                    modes.mode, [(c, i, j) for c, i, j, _ in modes.micro_releases])


def natural_map_residual(p: GraspParams, s: StepData) -> _Arr:
    """Per-step natural-map residual ρ (thesis (D.13), (D.15)–(D.18)) over active contacts
    (0 if none)."""
    rN = np.abs(s.LN - np.maximum(0.0, s.LN - s.xi_N))
    bound = p.mu * s.LN
    rT = np.abs(s.LT - np.clip(s.LT - s.xi_T, -bound, bound))
    r = np.where(s.active, np.maximum(rN, rT), 0.0)
    return r.max(axis=1)


def acceptance(p: GraspParams, traj: object, s: StepData | None = None) -> dict[str, float]:
    """Worst-case values of the per-step quantities bounded by the impulse-level contact laws
    (§3.3): Signorini (``normal_impulse_sign``, ``active_normal_velocity``,
    ``active_complementarity``, ``inactive_impulse``), Coulomb (``friction_cone``,
    ``sliding_on_cone``, ``sliding_direction``, ``sticking_slip_speed``) and the natural-map
    ``residual`` (checks A1–A4, in this order).

    Returns a dict of floats; each ``*_viol`` entry must be ``<= 0`` for the check to pass
    (it is the largest excess over its bound), the other entries are diagnostics. The keys
    are documented in docs/outputs.md (``grasp_report.json``).
    """
    s = step_data(p, traj) if s is None else s
    mu = p.mu
    a = s.active
    out: dict[str, float] = {}
    # A1 sign / feasibility
    out["normal_impulse_sign_viol"] = float(np.max(-1e-12 - s.LN))
    out["friction_cone_viol"] = float(np.max(np.abs(s.LT) - mu * s.LN - 1e-12))
    # A2 complementarity on active contacts, zero impulse on inactive ones
    xiN_act = np.where(a, s.xi_N, np.inf)
    out["active_normal_velocity_viol"] = float(np.max(-1e-7 - xiN_act)) if a.any() else -np.inf
    prod = np.where(a, np.abs(s.LN * s.xi_N) - 1e-9 * np.maximum(1.0, s.LN), -np.inf)
    out["active_complementarity_viol"] = float(np.max(prod))
    inactive_imp = np.where(~a, np.maximum(np.abs(s.LN), np.abs(s.LT)), 0.0)  # g_N > gap_tol
    out["inactive_impulse_max"] = float(np.max(inactive_imp))
    out["inactive_impulse_viol"] = out["inactive_impulse_max"]  # must be exactly 0
    # A3 friction law
    sliding = a & (np.abs(s.xi_T) > SLIP_TOL)
    sat = np.abs(np.abs(s.LT) - mu * s.LN) - 1e-9
    out["sliding_on_cone_viol"] = float(np.max(np.where(sliding, sat, -np.inf)))
    out["sliding_direction_viol"] = float(np.max(np.where(sliding, s.LT * s.xi_T, -np.inf)))
    inside = a & (np.abs(s.LT) < mu * s.LN - 1e-9)
    out["sticking_slip_speed_viol"] = float(
        np.max(np.where(inside, np.abs(s.xi_T) - SLIP_TOL, -np.inf)))
    # A4 residual (recomputed here, and the engine's own)
    rho = natural_map_residual(p, s)
    out["residual_max"] = float(rho.max())
    out["residual_viol"] = float(rho.max() - 1e-8)
    try:
        out["engine_residual_max"] = float(np.max(_get(traj, "residual")))
    except (KeyError, AttributeError):
        pass
    out["n_steps"] = float(s.LN.shape[0])
    out["n_sliding_contact_steps"] = float(sliding.sum())
    out["n_sticking_contact_steps"] = float((s.mode == STICK).sum())
    return out


def transitions(s: StepData) -> list[dict]:
    """Contact-mode changes (open/stick/slip) and impacts, in time order.

    A mode change is an event at the midpoint time of the first step in the new mode.
    A closing (open → stick/slip) with ``γ_A,N < −IMPACT_TOL`` is an ``impact`` carrying
    pre- and post-step normal velocities and their ratio (Newton's law: ``−e_N``).
    """
    events: list[dict] = []
    n = s.mode.shape[0]
    for k in range(s.mode.shape[1]):
        m = s.mode[:, k]
        changes = np.flatnonzero(m[1:] != m[:-1]) + 1
        for i in changes:
            old, new = int(m[i - 1]), int(m[i])
            ev = {"t": float(s.t_M[i]), "step": int(i), "contact": k,
                  "label": CONTACT_LABELS[k], "kind": f"{_MODE_NAME[old]}->{_MODE_NAME[new]}"}
            if old == OPEN and s.gamma_A_N[i, k] < -IMPACT_TOL:
                ev["impact"] = True
                ev["gamma_minus"] = float(s.gamma_A_N[i, k])
                ev["gamma_plus"] = float(s.gamma_E_N[i, k])
                ev["ratio"] = float(s.gamma_E_N[i, k] / s.gamma_A_N[i, k])
            events.append(ev)
        if n and m[0] != OPEN:
            events.append({"t": float(s.t_M[0]), "step": 0, "contact": k,
                           "label": CONTACT_LABELS[k],
                           "kind": f"initial {_MODE_NAME[int(m[0])]}"})
    events.sort(key=lambda e: (e["t"], e["contact"]))
    return events


def contact_maintained(s: StepData, k: int) -> bool:
    """True if contact ``k`` never opens (micro-releases below GAP_TOL excepted)."""
    return bool(np.all(s.mode[:, k] != OPEN))


def event_counts(events: list[dict]) -> dict[str, int]:
    """Counts per event kind, plus ``impacts``, per contact and in total."""
    counts: dict[str, int] = {}
    for e in events:
        key = f"{e['kind']} ({CONTACT_LABELS[e['contact']]})"
        counts[key] = counts.get(key, 0) + 1
        if e.get("impact"):
            counts["impacts"] = counts.get("impacts", 0) + 1
    return dict(sorted(counts.items()))


def stick_slip_stick(s: StepData, k: int) -> list[tuple[float, float]]:
    """Slip intervals ``(t_start, t_end)`` of contact ``k`` bounded by sticking on both sides."""
    m = s.mode[:, k]
    out = []
    i = 1
    n = m.size
    while i < n:
        if m[i] == SLIP and m[i - 1] == STICK:
            j = i
            while j < n and m[j] == SLIP:
                j += 1
            if j < n and m[j] == STICK:
                out.append((float(s.t_M[i]), float(s.t_M[j])))
            i = j
        else:
            i += 1
    return out


def at_rest(traj: object, window: float) -> float:
    """``max ‖u‖∞`` over the last ``window`` seconds."""
    t, u = _get(traj, "t"), _get(traj, "u")
    return float(np.max(np.abs(u[t >= t[-1] - window])))


def _arm_mass_batch(p: GraspParams, th2: _Arr) -> _Arr:
    c2 = np.cos(th2)
    M = np.empty((th2.size, 2, 2))
    M[:, 0, 0] = (p.m1 * p.lc1**2 + p.I1 + p.m2 * (p.l1**2 + p.lc2**2 + 2 * p.l1 * p.lc2 * c2)
                  + p.I2)
    M[:, 0, 1] = M[:, 1, 0] = p.m2 * (p.lc2**2 + p.l1 * p.lc2 * c2) + p.I2
    M[:, 1, 1] = p.m2 * p.lc2**2 + p.I2
    return M


def kinetic_energy_change(p: GraspParams, traj: object,
                          reference: object) -> tuple[_Arr, _Arr]:
    """``T_M(u_E) − T_M(u_free)`` and ``T_M(u_free)`` per step (A6 b), vectorized.

    ``u_free = u_A + Δt M_M⁻¹ h_M`` with ``h_M`` of §8.3 under (3.136) evaluated at
    ``(t_M, q_M, u_A)``: the arm gravity cancels against its compensation, leaving
    ``K_p(q_ref − θ) − K_d θ̇ − C(θ, θ̇)θ̇`` on the arms and ``−m_o g`` on ``y_o``.
    ``reference(t)`` returns ``q_ref`` samples (n, 4) (``StepReference.sample``).
    """
    t, q, u = _get(traj, "t"), _get(traj, "q"), _get(traj, "u")
    h = np.diff(t)
    tM = t[:-1] + 0.5 * h
    qM = q[:-1] + 0.5 * h[:, None] * u[:-1]
    uA, uE = u[:-1], u[1:]
    qref = np.asarray(reference(tM))
    n = tM.size
    M = np.zeros((n, 7, 7))
    hM = np.zeros((n, 7))
    for arm, (i, j) in enumerate(((0, 1), (5, 6))):
        M[:, i:j + 1, i:j + 1] = _arm_mass_batch(p, qM[:, j])
        kappa = -p.m2 * p.l1 * p.lc2 * np.sin(qM[:, j])
        d1, d2 = uA[:, i], uA[:, j]
        cor = np.stack([kappa * (2 * d1 * d2 + d2**2), -kappa * d1**2], axis=1)
        r = qref[:, 2 * arm:2 * arm + 2]
        hM[:, i:j + 1] = p.Kp * (r - qM[:, i:j + 1]) - p.Kd * uA[:, i:j + 1] - cor
    M[:, 2, 2] = M[:, 3, 3] = p.m_o
    M[:, 4, 4] = p.J_o
    hM[:, 3] = -p.m_o * p.g
    u_free = uA + h[:, None] * np.linalg.solve(M, hM[..., None])[..., 0]
    T_free = 0.5 * np.einsum("ni,nij,nj->n", u_free, M, u_free)
    T_E = 0.5 * np.einsum("ni,nij,nj->n", uE, M, uE)
    return T_E - T_free, T_free


def impact_energy(p: GraspParams, traj: object, s: StepData) -> list[dict]:
    """Kinetic energy ``T = ½uᵀM(q)u`` just before and after each impact step (A6 d).

    With ``e_N = 0.99``, ``e_T = 0`` and friction the Newton-type law is not energetically
    consistent in general: the balance is reported, not asserted.
    """
    from nsmb.studies.nonfixed_grasp.kinematics import mass_matrix

    q, u = _get(traj, "q"), _get(traj, "u")
    out = []
    for e in transitions(s):
        if not e.get("impact"):
            continue
        k = e["step"]
        qM = 0.5 * (q[k] + q[k + 1])
        M = mass_matrix(p, qM)
        Tm, Tp = 0.5 * u[k] @ M @ u[k], 0.5 * u[k + 1] @ M @ u[k + 1]
        out.append({"t": e["t"], "contact": e["contact"], "T_minus": float(Tm),
                    "T_plus": float(Tp), "dT": float(Tp - Tm)})
    return out


def report(p: GraspParams, traj: object) -> dict:
    """Summary of a run for ``grasp_report.json``: acceptance values, events, counts."""
    s = step_data(p, traj)
    ev = transitions(s)
    counts = event_counts(ev)
    per_contact = {}
    for k in (0, 1):
        m = s.mode[:, k]
        per_contact[CONTACT_LABELS[k]] = {
            "closings": int(np.sum((m[1:] != OPEN) & (m[:-1] == OPEN))),
            "openings": int(np.sum((m[1:] == OPEN) & (m[:-1] != OPEN))),
            "stick_to_slip": int(np.sum((m[1:] == SLIP) & (m[:-1] == STICK))),
            "slip_to_stick": int(np.sum((m[1:] == STICK) & (m[:-1] == SLIP))),
            # the event log's definition (nsmb.events): a loaded step approaching faster
            # than IMPACT_TOL, also where it ends a micro-release
            "impacts": int(np.sum((s.LN[:, k] > 0.0) & s.active[:, k]
                                  & (s.gamma_A_N[:, k] < -IMPACT_TOL))),
            "micro_releases": sum(1 for c, _, _ in s.micro_releases if c == k),
            "maintained": contact_maintained(s, k),
        }
    return {
        "scenario": p.scenario,
        "acceptance": acceptance(p, traj, s),
        "per_contact": per_contact,
        "event_counts": counts,
        "transitions": ev,
        "impact_energy": impact_energy(p, traj, s) if p.e_N > 0 else [],
        "max_speed_last_0.1s": at_rest(traj, 0.1),
        "min_gap": float(s.gap_M.min()),
        "max_gap_closed": float(np.max(np.where(s.mode != OPEN, s.gap_M, -np.inf))),
    }
