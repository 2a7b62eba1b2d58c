"""Per-step contact problems of the non-fixed grasp from a trajectory (A10 fixtures).

Two independent builds of the Moreau midpoint problem (thesis (3.39)–(3.41)) for step ``k``:

- :func:`engine_step_problem` — the engine's own assembly
  (:func:`nsmb.simulate.step_problem`) at the saved state with the controller's torque;
  this is what the fixtures ``contact/fixtures/grasp_*.npz`` store;
- :func:`step_problem` — rebuilt from the closed-form model of
  :mod:`nsmb.studies.nonfixed_grasp.kinematics`: ``q_M = q_A + h/2 u_A``,
  ``u_free = u_A + M_M⁻¹ h_M Δt``, ``G = W_Mᵀ M_M⁻¹ W_M``, ``c = W_Mᵀ u_free + E W_Mᵀ u_A``
  over the active contacts (``g_N(q_M) ≤ gap_tol``, 0 by default), unknowns
  ``[normals..., tangents...]``.

Their agreement, and solving either back to the trajectory's impulses, is the check that the
engine integrates the closed-form model. Steps are picked by :func:`select_steps`
(sticking, sliding, impact, opening).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from nsmb.studies.nonfixed_grasp.checks import IMPACT_TOL, OPEN, SLIP, STICK, StepData, _get
from nsmb.studies.nonfixed_grasp.control import grasp_controller
from nsmb.studies.nonfixed_grasp.kinematics import (
    contact_frames,
    contact_jacobians,
    mass_matrix,
    smooth_forces,
)
from nsmb.studies.nonfixed_grasp.params import GraspParams

_Arr = NDArray[np.float64]


@dataclass(frozen=True)
class StepProblem:
    """One recomputed step problem ``ξ = GΛ + c`` over the active contacts."""

    step: int
    category: str
    active: tuple[int, ...]
    G: _Arr
    c: _Arr
    mu: _Arr
    Lambda: _Arr  # the trajectory's impulses on the active contacts, same ordering


def step_problem(p: GraspParams, traj: object, k: int, category: str = "",
                 controller: object | None = None) -> StepProblem:
    """Rebuild the contact problem of step ``k`` (``u_E`` eliminated: ``ξ = G Λ + c``).

    ``controller`` defaults to a fresh :func:`grasp_controller` (pass one to rebuild many).
    """
    t, q, u = _get(traj, "t"), _get(traj, "q"), _get(traj, "u")
    h = float(t[k + 1] - t[k])
    qA, uA = q[k], u[k]
    qM = qA + 0.5 * h * uA
    ctrl = grasp_controller(p) if controller is None else controller
    tau = ctrl(t[k] + 0.5 * h, qM, uA, None)
    M = mass_matrix(p, qM)
    hM = smooth_forces(p, qM, uA, tau)
    gN, _, _ = contact_frames(p, qM)
    WN, WT = contact_jacobians(p, qM)
    act = np.flatnonzero(gN <= p.gap_tol)
    W = np.hstack([WN[:, act], WT[:, act]])
    L = np.linalg.cholesky(M)
    MinvW = np.linalg.solve(L.T, np.linalg.solve(L, W))
    u_free = uA + np.linalg.solve(L.T, np.linalg.solve(L, hM * h))
    E = np.concatenate([np.full(act.size, p.e_N), np.full(act.size, p.e_T)])
    G = W.T @ MinvW
    G = 0.5 * (G + G.T)
    c = W.T @ u_free + E * (W.T @ uA)
    LN, LT = _get(traj, "lambda_n"), _get(traj, "lambda_t")
    Lam = np.concatenate([LN[k, act], LT[k, act]])
    return StepProblem(k, category, tuple(int(i) for i in act), G, c,
                       np.full(act.size, p.mu), Lam)


def select_steps(s: StepData, per_category: int = 6) -> list[tuple[str, int]]:
    """Representative steps: both sticking, a contact sliding, impacts, openings.

    ``opening`` steps have an active contact whose solution is ``Λ_N = 0`` (the contact
    separates within the step) or are the last closed step before an opening.
    Steps are spread evenly over each category's occurrences (deterministic).
    """
    closed = s.mode != OPEN
    both_stick = np.flatnonzero(np.all(s.mode == STICK, axis=1))
    sliding = np.flatnonzero(np.any(s.mode == SLIP, axis=1))
    closing = (s.mode[1:] != OPEN) & (s.mode[:-1] == OPEN) & (s.gamma_A_N[1:] < -IMPACT_TOL)
    impact = np.flatnonzero(np.any(closing, axis=1)) + 1
    zero_active = np.any(s.active & (s.LN == 0.0), axis=1) & np.any(s.active, axis=1)
    before_open = np.any(closed[:-1] & ~closed[1:], axis=1)
    opening = np.union1d(np.flatnonzero(zero_active),
                         np.flatnonzero(before_open & np.any(s.active[:-1], axis=1)))
    out: list[tuple[str, int]] = []
    taken: set[int] = set()
    zero_first = np.concatenate([np.flatnonzero(zero_active), opening])
    for name, idx in (("impact", impact), ("opening", zero_first), ("slide", sliding),
                      ("stick", both_stick)):
        idx = np.array([i for i in dict.fromkeys(idx.tolist()) if i not in taken], dtype=int)
        if idx.size == 0:
            continue
        if name == "opening":  # steps that separate inside an active step come first
            pick = idx[:per_category]
        else:
            pick = np.unique(idx[np.linspace(0, idx.size - 1, min(per_category, idx.size))
                                 .round().astype(int)])
        out.extend((name, int(i)) for i in pick)
        taken.update(int(i) for i in pick)
    return sorted(out, key=lambda x: x[1])


def engine_step_problem(p: GraspParams, traj: object, k: int):
    """The engine's :class:`contact.ContactProblem` of step ``k`` and its active contacts."""
    from nsmb.model import State
    from nsmb.simulate import step_problem as engine_problem
    from nsmb.studies.nonfixed_grasp.scene import build_model

    t, q, u = _get(traj, "t"), _get(traj, "q"), _get(traj, "u")
    h = float(t[k + 1] - t[k])
    qM = q[k] + 0.5 * h * u[k]
    tau = grasp_controller(p)(t[k] + 0.5 * h, qM, u[k], None)
    return engine_problem(build_model(p), State(t[k], q[k], u[k]), h, tau=tau,
                          gap_tol=p.gap_tol)


def write_fixtures(p: GraspParams, traj: object, steps: list[tuple[str, int]],
                   out_dir: str | Path, prefix: str) -> list[Path]:
    """Save the engine's problem of each ``(category, step)`` as
    ``{prefix}_{category}_{step}.npz`` via ``ContactProblem.save``.

    Extra arrays ride along in the same file (``ContactProblem.load`` ignores them):
    ``reference_Lambda`` (the trajectory's impulses on the active contacts, ordering of the
    problem), ``active_contacts``, ``t_A``, ``q_A``, ``u_A`` (the step's start state), so a
    test can rebuild the problem and hold the solvers against the run.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    LN, LT = _get(traj, "lambda_n"), _get(traj, "lambda_t")
    t, q, u = _get(traj, "t"), _get(traj, "q"), _get(traj, "u")
    paths = []
    for category, k in steps:
        prob, act = engine_step_problem(p, traj, k)
        if prob is None:
            continue
        label = (f"nonfixed grasp {p.scenario} step {k} (t_A = {t[k]:.5f} s, {category}), "
                 f"active contacts {act.tolist()}")
        prob = type(prob).planar(prob.G, prob.c, prob.mu, label=label)
        path = out / f"{prefix}_{category}_{k:05d}.npz"
        prob.save(path)
        with np.load(path, allow_pickle=False) as z:
            data = dict(z)
        data.update(reference_Lambda=np.concatenate([LN[k, act], LT[k, act]]),
                    active_contacts=np.asarray(act, dtype=np.int64), t_A=np.float64(t[k]),
                    q_A=q[k], u_A=u[k], category=np.array(category))
        np.savez(path, **data)
        paths.append(path)
    return paths
