"""Scene ``fixed-grasp``: thesis §3.4.1 — two 6-DOF arms squeeze, move and press a sphere.

0–0.5 s the object is rotated (ϑ about y_w, 0 → 30°) and lowered to a Kelvin–Voigt surface
(z_env = 0.4 m, s_env = 1e4 N/m, b_env = 1 N s/m) while squeezed with 5 N; from the contact at
≈ 0.5 s a 5 N contact force is commanded. Cascade controller of §3.3 with the thesis gains.

The closed chain is integrated by the spatial Moreau engine (:mod:`nsmb.spatial`): two
6-row welds between the arms' grasp frames and the sphere, the Kelvin–Voigt surface as the
engine's compliant contact, one ``contact.ContactProblem`` per step solved exactly by Cholesky
on its predicted active set (``--solver cholesky``, the default; prox where that is not the
solution; ``--solver`` picks among the spatial methods), drift removed on velocity level and
measured every step. The tests hold it against an independent acceleration-level solve of the
closed chain (Cholesky + Baumgarte, the thesis's "procedure presented in [23]" made explicit):
same settling figures, closure drift ~400× smaller (1.4e-10 m vs 5.7e-8 m over the 1 s run at
h = 1e-4; docs/fixed-grasp.md).

``contact`` picks the environment model of (3.119): ``"kelvin-voigt"``
(default: the thesis's explicit, frictionless, linear spring–damper force),
``"kelvin-voigt-coulomb"`` (the same ``s_env``, ``b_env`` as an implicit compliant row of the
step problem, ``max(0, s_env δ + b_env δ̇)`` at the step's end, with Coulomb friction
``mu_env``) or ``"rigid"`` (Signorini–Coulomb, ``e_N = 0``, ``mu_env``); ``mu_env = auto``
means 0 for the explicit force and 0.3 for the rows. ``clamp_env`` concerns the explicit force
only (the rows never pull). The controller's environment model (``h_ext,c`` (3.120), the
commanded height for 5 N) keeps
``s_env`` in every case.

``projection=on``: the spatial engine's position projection
(:mod:`nsmb.spatial.projection`) — welds closed at position level (``bilateral_beta`` then
defaults to 0) or, with ``projection_welds=hold``, only a rigid environment contact projected.
Without it ``bilateral_beta`` defaults to 0.5, the gain that is deadbeat at the midpoints
(docs/fixed-grasp.md, "Weld stabilisation β").
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from nsmb.control.cooperative import CascadeController, CascadeGains
from nsmb.grasp.so3 import euler_zyx_from_R
from nsmb.outdir import write_json
from nsmb.spatial.simulate import BETA_DEFAULT
from nsmb.studies.fixed_grasp.arm_adapters import robots_arm_pair
from nsmb.studies.fixed_grasp.object import KelvinVoigtPlane, SphereObject
from nsmb.studies.fixed_grasp.setup import CHI_O0, R_O0, initial_joints
from nsmb.studies.fixed_grasp.system import FixedGraspResult, FixedGraspSystem
from nsmb.studies.fixed_grasp.task import FixedGraspTask

NAME = "fixed-grasp"
DEFAULTS: dict[str, Any] = {
    "h": 1e-4,
    "t_final": 1.0,
    "record_every": 10,
    "tau_f": 1e-3,
    "z_env": 0.4,
    "s_env": 1e4,
    "b_env": 1.0,
    "clamp_env": False,
    "f_squeeze": 5.0,
    "f_contact": 5.0,
    "theta_deg": 30.0,
    "grasp": "tilted",
    "internal_force_sign": "normative",
    "bilateral_beta": None,  # auto: 0.5 (deadbeat midpoints); 0 when projection=on closes welds
    "compiled": True,
    "tol": 0.0,
    "contact": "kelvin-voigt",
    "mu_env": None,
    "projection": False,
    "projection_welds": "close",
}
# tol = 0 (auto): the step problem's tolerance 1e-9 (thesis) at h = 1e-4, scaled by (h/1e-4)².
# The weld wrench the sensors and figures see is Λ/h, and the internal-force error left by a
# tolerance-limited prox solve grows faster than 1/h at fixed tol (measured at h = 2e-5, 1 s:
# |Δf_I| = 4.1e-3 N with tol 1e-9, 8.0e-4 with 1e-10, 3.7e-5 with 1e-11, 2.8e-5 with 1e-12).
AUTO_TOL_REF = (1e-9, 1e-4)


def _params(overrides: dict[str, Any]) -> dict[str, Any]:
    unknown = set(overrides) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown fixed-grasp parameter(s): {sorted(unknown)}")
    p = dict(DEFAULTS)
    for k, v in overrides.items():
        if DEFAULTS[k] is None:  # mu_env, bilateral_beta: a number, or None / "auto"
            p[k] = None if v is None or str(v).strip().lower() in ("none", "auto") else v
        elif isinstance(DEFAULTS[k], bool):
            p[k] = _as_bool(k, v)
        else:
            p[k] = type(DEFAULTS[k])(v)
    from nsmb.studies.fixed_grasp.engine_closure import check_env_contact

    p["mu_env"] = check_env_contact(p["contact"], p["mu_env"])
    if not (np.isfinite(p["tol"]) and p["tol"] >= 0.0):
        raise ValueError(f"tol must be >= 0 (0: auto), got {p['tol']!r}")
    if p["projection_welds"] not in ("close", "hold"):
        raise ValueError(f"projection_welds must be one of ('close', 'hold'), got "
                         f"{p['projection_welds']!r}")
    if p["bilateral_beta"] is None:  # the projection holds closed welds (nsmb.spatial.simulate)
        p["bilateral_beta"] = (0.0 if p["projection"] and p["projection_welds"] == "close"
                               else BETA_DEFAULT)
    try:
        p["bilateral_beta"] = float(p["bilateral_beta"])
    except (TypeError, ValueError):
        raise ValueError(f"bilateral_beta must be a number in [0, 1] or auto, got "
                         f"{p['bilateral_beta']!r}") from None
    if not 0.0 <= p["bilateral_beta"] <= 1.0:
        raise ValueError(f"bilateral_beta must be in [0, 1], got {p['bilateral_beta']!r}")
    return p


def _as_bool(name: str, v: Any) -> bool:
    if isinstance(v, bool):
        return v
    if str(v).lower() in ("1", "true", "yes", "on"):
        return True
    if str(v).lower() in ("0", "false", "no", "off"):
        return False
    raise ValueError(f"{name} must be a boolean, got {v!r}")


def build(**overrides: Any) -> tuple[FixedGraspSystem, CascadeController, FixedGraspTask, dict]:
    """System, controller and task of §3.4.1 with this project's choices for
    what the thesis does not give (arms, placement, grasp, trajectory); ``overrides`` by name."""
    p = _params(overrides)
    arms = robots_arm_pair()
    obj = SphereObject()
    env = KelvinVoigtPlane(
        z_env=p["z_env"], stiffness=p["s_env"], damping=p["b_env"], radius=obj.radius,
        clamp=p["clamp_env"],
    )  # fmt: skip
    task = FixedGraspTask(
        x_env_z=env.x_env_z, s_env=p["s_env"], f_contact=p["f_contact"],
        f_squeeze=p["f_squeeze"], theta1=np.deg2rad(p["theta_deg"]),
    )  # fmt: skip
    q0 = initial_joints(p["grasp"])
    system = FixedGraspSystem(
        tuple(arms), obj, env, q0, CHI_O0, R_O0, tau_f=p["tau_f"]
    )
    ctrl = CascadeController(
        arms, q0, CHI_O0, R_O0, task.commanded, task.squeeze, gains=CascadeGains(),
        internal_force_sign=p["internal_force_sign"],
    )  # fmt: skip
    return system, ctrl, task, p


def simulate(solver: str = "cholesky", **overrides: Any) -> tuple[FixedGraspResult, dict]:
    """Run the scene; returns the recorded result and the parameters used.

    ``solver`` is the per-step method: ``"cholesky"`` (default: every step solved exactly on
    its predicted active set, prox where that is not the solution,
    :func:`nsmb.spatial.step.direct_solve`), ``"prox"``, ``"clarabel"``,
    ``"clarabel-desaxce"``; planar-only methods raise ``ValueError``.
    """
    from nsmb.spatial import check_solver
    from nsmb.studies.fixed_grasp.engine_closure import simulate_engine

    system, ctrl, task, p = build(**overrides)
    kw = {"h": p["h"], "t_final": p["t_final"], "record_every": p["record_every"]}
    tol = p["tol"] or max(AUTO_TOL_REF[0] * (p["h"] / AUTO_TOL_REF[1]) ** 2, 1e-13)
    res = simulate_engine(system, ctrl, solver=check_solver(solver), tol=tol,
                          beta=p["bilateral_beta"], task=task if p["compiled"] else None,
                          contact=p["contact"], mu_env=p["mu_env"],
                          projection=p["projection"],
                          projection_welds=p["projection_welds"], **kw)
    p = dict(p, solver=solver)
    res.meta.update(
        params=p,
        lemma35={
            "rank_Gamma": ctrl.lemma35.rank_Gamma,
            "sv_Gamma": ctrl.lemma35.sv_Gamma.tolist(),
            "rank_Psi": ctrl.lemma35.rank_Psi,
            "sv_Psi": ctrl.lemma35.sv_Psi.tolist(),
        },
    )
    return res, p


def errors(res: FixedGraspResult) -> dict[str, np.ndarray]:
    """Signals of figs. 3.6–3.7: motion errors x_oc − x_o and internal wrench errors h_I − h_Iid."""
    phi_o = np.array([euler_zyx_from_R(R) for R in res.R_o])
    return {
        "phi_o": phi_o,
        "dchi": res.x_oc[:, :3] - res.chi_o,
        "dphi": res.x_oc[:, 3:] - phi_o,
        "df_I": np.concatenate(
            [res.h_I[:, 0:3] - res.h_Iid[:, 0:3], res.h_I[:, 6:9] - res.h_Iid[:, 6:9]], axis=1
        ),  # fmt: skip
        "dmu_I": np.concatenate(
            [res.h_I[:, 3:6] - res.h_Iid[:, 3:6], res.h_I[:, 9:12] - res.h_Iid[:, 9:12]], axis=1
        ),  # fmt: skip
    }


def summarize(res: FixedGraspResult, f_contact: float = 5.0, b_env: float = 1.0) -> dict:
    """Settling figures of check B9 (all max-norms; times in s, forces in N, moments in N m)."""
    e = errors(res)
    t = res.t
    out: dict[str, Any] = {"status": res.status, "t_end": float(t[-1])}
    contact = np.nonzero(res.sigma > 0)[0]
    out["first_contact_t"] = float(t[contact[0]]) if len(contact) else None
    end = -1
    out["end_dchi"] = float(np.abs(e["dchi"][end]).max())
    out["end_dphi"] = float(np.abs(e["dphi"][end]).max())
    out["end_df_I"] = float(np.abs(e["df_I"][end]).max())
    out["end_dmu_I"] = float(np.abs(e["dmu_I"][end]).max())
    out["end_h_ext_z"] = float(res.h_ext[end, 2])
    out["end_contact_force_error"] = float(abs(abs(res.h_ext[end, 2]) - f_contact))
    t_c = out["first_contact_t"] if out["first_contact_t"] is not None else 0.5
    free = (t >= 0.15) & (t < min(t_c, 0.5))
    out["free_max_df_I"] = float(np.abs(e["df_I"][free]).max()) if free.any() else None
    ramp_done = t >= 0.1
    out["free_squeeze_N"] = (
        float(np.mean(np.linalg.norm(res.h_I[free, 0:3], axis=1)))
        if free.any() else None
    )  # fmt: skip
    moving = t < 0.5
    win = moving & ramp_done
    out["motion_max_dchi"] = float(np.abs(e["dchi"][win]).max()) if win.any() else None
    out["motion_max_dphi"] = float(np.abs(e["dphi"][win]).max()) if win.any() else None
    if len(contact):
        k0 = contact[0]
        post = slice(k0, None)
        out["contact_max_df_I"] = float(np.abs(e["df_I"][post]).max())
        out["contact_max_dmu_I"] = float(np.abs(e["dmu_I"][post]).max())
        bad = np.nonzero(np.abs(np.abs(res.h_ext[post, 2]) - f_contact) > 0.01 * f_contact)[0]
        out["contact_force_1pct_settled_t"] = (
            float(t[k0 + bad[-1] + 1]) if len(bad) and k0 + bad[-1] + 1 < len(t) else
            (float(t[k0]) if not len(bad) else None)
        )  # fmt: skip
        out["contact_jump_N"] = float(abs(res.h_ext[k0, 2]))
        out["contact_jump_expected_N"] = float(b_env * abs(res.nu_o[k0, 2]))
    eng = res.meta.get("engine")
    if eng is not None:
        out["engine"] = {k: eng[k] for k in ("max_drift_p", "max_drift_R", "max_residual",
                                             "mean_iterations", "max_iterations",
                                             "unconverged_steps", "direct_steps")}
        for k in ("projection_max_residual", "projection_steps", "projection_unconverged_steps"):
            if k in eng:
                out["engine"][k] = eng[k]
        out["engine"]["tol"] = res.meta.get("tol")
    if res.meta.get("environment") is not None:
        out["environment"] = res.meta["environment"]
    out["closure"] = res.meta.get("form")
    out["max_closure_e_p"] = float(res.e_p.max())
    out["max_closure_e_R"] = float(res.e_R.max())
    out["max_newton_euler_residual"] = float(res.newton_euler_residual.max())
    out["steps"] = int(res.steps)
    out["loop_wall_s"] = float(res.loop_wall_s)
    out["us_per_step"] = float(1e6 * res.loop_wall_s / max(res.steps, 1))
    return out


def save_trajectory(res: FixedGraspResult, out: Path, params: dict) -> Path:
    """Run files: ``trajectory.npz`` (engine file contract, see
    :mod:`nsmb.studies.fixed_grasp.replay`), ``events.json``, ``stats.json``, ``visual.json``
    (meshcat replay), ``signals.npz`` (all recorded signals), ``scene.json`` (arm geometry) and,
    with the engine closure, ``contact_steps.npz`` (the environment contact at every step,
    :mod:`nsmb.studies.fixed_grasp.contact_steps`)."""
    from nsmb.robots.models import coop_arm_pair
    from nsmb.studies.fixed_grasp.replay import as_trajectory, write_replay_files

    out = Path(out)
    traj = as_trajectory(res, params["z_env"], 0.1, {"problem": NAME, "parameters": params})
    traj.events = _events(res)
    traj.write_dir(out)
    st = json.loads((out / "stats.json").read_text())
    st.update(steps=int(res.steps), recorded_states=len(res.t), status=res.status)
    write_json(out / "stats.json", st)
    write_replay_files(res, out, params["z_env"], 0.1)
    if res.contact_steps is not None:  # every step's environment contact
        np.savez(out / "contact_steps.npz", **res.contact_steps)
    scene = {
        "name": NAME,
        "q_layout": "arm joints (12), object position (3), quaternion w,x,y,z (4), then the poses "
        "(position, quaternion) of 6 arm segments for drawing",
        "arms": [
            {"dh_a": c.a.tolist(), "dh_alpha": c.alpha.tolist(), "dh_d": c.d.tolist(),
             "convention": "standard", "base": c.base.tolist()}
            for c in coop_arm_pair()
        ],
        "object": {"shape": "sphere", "radius": 0.1},
        "environment": {"shape": "plane", "z": params["z_env"]},
    }  # fmt: skip
    (out / "scene.json").write_text(json.dumps(scene, indent=1))
    return out


def _events(res: FixedGraspResult) -> list[dict]:
    ev = []
    s = res.sigma
    for k in np.nonzero(np.diff(s) != 0)[0]:
        kind = "contact_close" if s[k + 1] > s[k] else "contact_open"
        ev.append({"t": float(res.t[k + 1]), "kind": kind, "contact": "sphere-plane",
                   "v_n": float(res.nu_o[k + 1, 2])})  # fmt: skip
    return ev


def run(out: str | Path, **overrides: Any) -> dict:
    """Simulate, write trajectory/scene/stats/summary files and figures 3.6–3.7 into ``out``."""
    from nsmb.studies.fixed_grasp.figures import fig_3_6, fig_3_7

    out = Path(out)
    res, p = simulate(**overrides)
    save_trajectory(res, out, p)
    summary = _write_summary(res, out, p)
    fig_3_6(res).savefig(out / "fig_3_6_motion.png", dpi=120)
    fig_3_7(res, p["f_contact"]).savefig(out / "fig_3_7_forces.png", dpi=120)
    return summary


def _cli_run(params: dict, *, h: float, t_final: float, solver: str, progress: bool):
    """``nsmb run fixed-grasp``: simulate and return a Trajectory whose ``write_dir`` also
    writes the figures, ``summary.json`` and the replay files. ``solver`` is the engine
    per-step method (a ``ValueError`` for planar-only methods)."""
    res, p = simulate(solver=solver, h=h, t_final=t_final, **params)
    return _RunTrajectory.wrap(res, p)


class _RunTrajectoryMixin:
    def write_dir(self, out):  # type: ignore[override]
        from nsmb.studies.fixed_grasp.figures import fig_3_6, fig_3_7

        out = save_trajectory(self._res, Path(out), self._params)
        _write_summary(self._res, out, self._params)
        fig_3_6(self._res).savefig(out / "fig_3_6_motion.png", dpi=120)
        fig_3_7(self._res, self._params["f_contact"]).savefig(out / "fig_3_7_forces.png", dpi=120)
        return out

    def stats(self):  # type: ignore[override]
        st = super().stats()  # type: ignore[misc]
        st["steps"] = int(self._res.steps)
        return st


def _write_summary(res: FixedGraspResult, out: Path, p: dict) -> dict:
    summary = summarize(res, f_contact=p["f_contact"], b_env=p["b_env"])
    summary["lemma35"] = res.meta.get("lemma35")
    summary["lemma35_W"] = res.meta.get("lemma35_W")
    summary["params"] = p
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


class _RunTrajectory:
    @staticmethod
    def wrap(res: FixedGraspResult, p: dict):
        from nsmb.studies.fixed_grasp.replay import as_trajectory
        from nsmb.trajectory import Trajectory

        cls = type("FixedGraspTrajectory", (_RunTrajectoryMixin, Trajectory), {})
        base = as_trajectory(res, p["z_env"], 0.1, {"problem": NAME, "parameters": p})
        traj = cls(**{f: getattr(base, f) for f in base.__dataclass_fields__})
        traj._res, traj._params = res, p
        traj.events = _events(res)
        return traj


def _scene():
    from nsmb.studies.base import Scene

    defaults = {k: v for k, v in DEFAULTS.items() if k not in ("h", "t_final")}
    return Scene(
        name=NAME,
        description="thesis §3.4.1: two 6-DOF arms squeeze, move and press a sphere "
        "(cascade impedance control, figs 3.6-3.7)",
        defaults=defaults, h=DEFAULTS["h"], t_final=DEFAULTS["t_final"], run=_cli_run,
        options=("h", "t_final", "solver"), solver="cholesky",
    )  # fmt: skip


SCENE = _scene()
