"""The non-fixed grasp (thesis §3.2.2, §3.4.2, App. F) on the nsmb engine.

Two planar RR manipulators hang from the ceiling and hold a disk through two unilateral frictional
fingertip contacts (circular fingertips of radius ``r_f``). Bodies in coordinate order: manipulator
1 (``θ11, θ12``), the disk (``x_o, y_o, φ_o``), manipulator 3 (``θ31, θ32``), i.e. ``q = [θ11, θ12,
x_o, y_o, φ_o, θ31, θ32]``. Contacts: ``disk/arm1`` and ``disk/arm3`` with the normal from the
fingertip into the disk and relative velocities of the disk point with respect to the finger point
(thesis (3.27)).

Scenarios: ``S1`` (:func:`~nsmb.studies.nonfixed_grasp.params.s1_params`, §3.4.2: initial
contact, ``e_N = e_T = 0``) and ``S2`` (``s2_params``, App. F: 10 mm initial gap,
``e_N = 0.99``, ``e_T = 0``). ``contact="kelvin-voigt"`` replaces the rigid contacts by
compliant ones (normal force ``max(0, kδ + bδ̇)`` as a smooth force; frictionless, so the
matching rigid baseline is ``mu = 0``); ``contact="kelvin-voigt-coulomb"`` puts the same
Kelvin–Voigt law into the step problem as compliant rows with Coulomb friction ``mu``, so
the frictional grasp itself can be run rigid and compliant.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from nsmb.model import ChainBody, CompliantContact, Contact, Disk, Model, RigidBody, State
from nsmb.studies.base import Scene, SceneSetup
from nsmb.studies.nonfixed_grasp.control import grasp_arms, grasp_controller
from nsmb.studies.nonfixed_grasp.params import (
    GraspParams,
    initial_state,
    s1_params,
    s2_params,
)
from nsmb.trajectory import Trajectory


def build_model(p: GraspParams) -> Model:
    """The engine model (two RR arms with fingertips, the disk) for parameters ``p``."""
    arm1, arm3 = grasp_arms(p)
    bodies = (
        ChainBody("arm1", arm1, tip_radius=p.r_f),
        RigidBody("disk", p.m_o, p.J_o, Disk(p.R)),
        ChainBody("arm3", arm3, tip_radius=p.r_f),
    )
    compliant: tuple = ()
    if p.contact == "rigid":
        contacts = tuple(Contact("disk", arm, mu=p.mu, e_N=p.e_N, e_T=p.e_T)
                         for arm in ("arm1", "arm3"))
    elif p.contact == "kelvin-voigt-coulomb":
        contacts = tuple(Contact("disk", arm, mu=p.mu, e_T=p.e_T, k=p.k, d=p.b)
                         for arm in ("arm1", "arm3"))
    else:
        contacts = ()
        compliant = tuple(CompliantContact("disk", arm, k=p.k, d=p.b) for arm in ("arm1", "arm3"))
    return Model(bodies=bodies, contacts=contacts, compliant=compliant, gravity=(0.0, -p.g),
                 name=f"nonfixed-grasp {p.scenario}")


def build(p: GraspParams) -> tuple[Model, State, Any]:
    """``(model, state0, controller)`` of the scenario."""
    q0, u0 = initial_state(p)
    return build_model(p), State(0.0, q0, u0), grasp_controller(p)


def simulate_grasp(p: GraspParams, *, progress: bool = False, **kw: Any):
    """Run the scenario on :func:`nsmb.simulate.simulate` with ``h``, ``t_final``, ``tol``,
    ``solver`` from ``p`` (keywords override); parameters go into the metadata."""
    from nsmb.simulate import simulate

    model, state0, ctrl = build(p)
    opts = dict(h=p.h, t_final=p.t_final, controller=ctrl, solver=p.solver, tol=p.tol,
                gap_tol=p.gap_tol, projection=p.projection, progress=progress,
                metadata={"problem": f"nonfixed-grasp {p.scenario}", "parameters": p.as_dict()})
    opts.update(kw)
    return simulate(model, state0, **opts)


def scenario_params(scenario: str, **overrides: Any) -> GraspParams:
    """``S1`` or ``S2`` parameters with overrides."""
    if scenario == "S1":
        return s1_params(**overrides)
    if scenario == "S2":
        return s2_params(**overrides)
    raise ValueError(f"scenario must be 'S1' or 'S2', got {scenario!r}")


def write_results(p: GraspParams, traj: Any, out: str | Path) -> list[Path]:
    """Write the scene's figures (PNG) and ``grasp_report.json`` into ``out``.

    The engine's ``trajectory.npz``, ``events.json``, ``stats.json`` are written by
    ``Trajectory.write_dir`` (``nsmb run``); this adds Figs. 3.8–3.11 (and F.5 for a run
    with impacts) and the acceptance/event summary of
    :func:`nsmb.studies.nonfixed_grasp.checks.report`.
    """
    wait = _submit_figures(p, traj, out)
    paths = _write_report(p, traj, out)
    return wait() + paths


def _submit_figures(p: GraspParams, traj: Any, out: str | Path):
    """Start drawing the figures into ``out`` (:func:`nsmb.figpool.submit`); returns the
    ``wait()`` that gives their paths."""
    from nsmb.figpool import submit
    from nsmb.studies.nonfixed_grasp.control import grasp_reference
    from nsmb.studies.nonfixed_grasp.figures import grasp_figure_jobs

    Path(out).mkdir(parents=True, exist_ok=True)
    smooth_kv = p.contact == "kelvin-voigt"  # a force, not contact rows: no Λ in traj
    view = _compliant_view(p, traj) if smooth_kv else traj
    return submit(grasp_figure_jobs(view, grasp_reference(p).sample,
                                    0.0 if smooth_kv else p.mu, out,
                                    zoom=p.e_N > 0 or p.gap0 > 0))


def _write_report(p: GraspParams, traj: Any, out: str | Path) -> list[Path]:
    """``grasp_report.json`` of a rigid-contact run (none for a compliant one)."""
    if p.contact != "rigid":
        return []
    from nsmb.studies.nonfixed_grasp.checks import report

    path = Path(out) / "grasp_report.json"
    path.write_text(json.dumps(report(p, traj), indent=1, default=float))
    return [path]


def _compliant_view(p: GraspParams, traj: Any) -> dict[str, Any]:
    """Figure arrays of a Kelvin–Voigt run: contact velocities ``W^T u`` at ``q_M``,
    "impulses" ``F_kv Δt`` (frictionless, so ``Λ_T = 0``)."""
    import numpy as np

    from nsmb.studies.nonfixed_grasp.kinematics import contact_kinematics_batch

    h = np.diff(traj.t)
    qM = traj.q[:-1] + 0.5 * h[:, None] * traj.u[:-1]
    _, WN, WT = contact_kinematics_batch(p, qM)
    return {"t": traj.t, "q": traj.q,
            "gamma_n": np.einsum("nik,ni->nk", WN, traj.u[1:]),
            "gamma_t": np.einsum("nik,ni->nk", WT, traj.u[1:]),
            "lambda_n": traj.kv_force * h[:, None], "lambda_t": np.zeros_like(traj.kv_force)}


# ------------------------------------------------------------------ CLI scene (registry)
#: Keys handled by ``nsmb run`` options instead of ``--set`` (``--h``, ``--t-final``,
#: ``--solver``) or fixed by the scenario.
_CLI_KEYS = ("h", "t_final", "solver", "scenario")


def scene_defaults(scenario: str) -> dict[str, Any]:
    """Every ``GraspParams`` field of the scenario (resolved values) as ``--set`` defaults."""
    p = scenario_params(scenario)
    return {f.name: getattr(p, f.name) for f in fields(p) if f.name not in _CLI_KEYS}


def params_from_cli(scenario: str, params: dict[str, Any], **cli: Any) -> GraspParams:
    """``GraspParams`` from the scene's parameter dict: only keys that differ from the
    scenario's defaults are passed as overrides, so derived fields (``lc``, ``I``, ``J_o``)
    follow a changed length or mass unless set themselves."""
    base = scene_defaults(scenario)
    changed = {k: v for k, v in params.items() if base.get(k) != v}
    changed.update({k: v for k, v in cli.items() if v is not None})
    return scenario_params(scenario, **changed)


@dataclass
class GraspTrajectory(Trajectory):
    """A :class:`~nsmb.trajectory.Trajectory` whose :meth:`write_dir` also writes the
    scene's thesis-style figures and ``grasp_report.json`` (so ``nsmb run`` produces them)."""

    grasp_params: Any = field(default=None, repr=False, compare=False)

    @classmethod
    def wrap(cls, traj: Trajectory, p: GraspParams) -> GraspTrajectory:
        kw = {f.name: getattr(traj, f.name) for f in fields(Trajectory)}
        return cls(**kw, grasp_params=p)

    def write_dir(self, out: str | Path) -> Path:
        if self.grasp_params is None:
            return super().write_dir(out)
        # the figures first: with figure workers (nsmb.figpool) they are drawn while this
        # process writes the arrays and the report
        wait = _submit_figures(self.grasp_params, self, out)
        out = super().write_dir(out)
        _write_report(self.grasp_params, self, out)
        wait()
        return out


def make_run(scenario: str):
    """The scene's ``run(params, *, h, t_final, solver, progress)`` for the registry."""

    def run(params: dict[str, Any], *, h: float, t_final: float, solver: str = "prox",
            progress: bool = False) -> GraspTrajectory:
        p = params_from_cli(scenario, params, h=h, t_final=t_final, solver=solver)
        traj = simulate_grasp(p, progress=progress)
        traj.metadata["grasp_parameters"] = p.as_dict()
        return GraspTrajectory.wrap(traj, p)

    return run


def make_build(scenario: str):
    """The scene's ``build(params) -> SceneSetup`` (model, q(0), controller)."""

    def build_setup(params: dict[str, Any]) -> SceneSetup:
        p = params_from_cli(scenario, params)
        model, state0, ctrl = build(p)
        return SceneSetup(model, state0, ctrl, {"tol": p.tol, "gap_tol": p.gap_tol,
                                                "projection": p.projection})

    return build_setup


SCENE = Scene(
    "nonfixed-grasp",
    "thesis §3.4.2 (S1): two RR arms hold a disk, e=0, step on θ12 -> roll/slide (Figs 3.8-3.11)",
    scene_defaults("S1"), make_build("S1"), h=4e-5, t_final=1.0, run=make_run("S1"))
