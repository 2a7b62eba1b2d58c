"""Per-run summaries: one flat dict of numbers/bools/strings per sweep task.

:func:`summarize` always gives the generic solver figures of a :class:`~nsmb.trajectory.Trajectory`
(steps, unconverged steps, max natural-map residual, min gap, loop wall time) and adds the
scene's own figures: a scene module may define ``summarize(traj, params) -> dict``; the
validation scenes' summaries are here (``block-incline``: did it stick, how far it slid).
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from typing import Any

import numpy as np

Summary = dict[str, Any]

# displacement below which a block counts as held (m); a sliding block moves
# 0.5 g (sin θ − μ cos θ) t² ≫ 1 mm within the scene's 1 s for the grids of the tests
HELD_TOL_M = 1e-3


def _or_nan(value: Any) -> float:
    """A ``stats.json`` figure as a table cell: NaN where the scene does not measure it."""
    return float("nan") if value is None else value


def generic_summary(traj: Any) -> Summary:
    """Solver and timing figures every scene has (the ``stats.json`` fields)."""
    st = traj.stats()
    min_gap = st.get("min_gap")
    return {
        "steps": int(st["steps"]),
        "unconverged_steps": _or_nan(st["unconverged_steps"]),
        "max_residual": _or_nan(st["max_residual"]),
        "max_iterations": _or_nan(st["max_iterations"]),
        "min_gap": float("nan") if min_gap is None else float(min_gap),
        "loop_wall_s": _or_nan(st["loop_wall_s"]),
    }


def block_incline_summary(traj: Any, params: dict[str, Any]) -> Summary:
    """``held``: the block's centre moved less than :data:`HELD_TOL_M` along the incline.

    Analytic reference (Coulomb, one coefficient): held iff ``tan(theta) <= mu``.
    """
    th = math.radians(float(params["theta_deg"]))
    d = np.asarray(traj.q[:, :2]) - np.asarray(traj.q[0, :2])
    along = d @ np.array([math.cos(th), math.sin(th)])
    slip = float(np.max(np.abs(along)))
    return {"held": bool(slip < HELD_TOL_M), "slip_m": slip,
            "held_analytic": bool(math.tan(th) <= float(params["mu"]))}


# fraction of the run at its end over which both fingertip contacts must stay closed
GRASP_END_WINDOW = 0.05


def grasp_summary(traj: Any, params: dict[str, Any], scenario: str = "S1") -> Summary:
    """Grasp robustness figures of a ``nonfixed-grasp`` run (thesis §3.4.2).

    * ``held``: both fingertip contacts closed (active with ``Lambda_N > 0``, micro-releases
      below the grasp scene's gap tolerance merged, :func:`step_data`) over the last
      :data:`GRASP_END_WINDOW` of the run and the disk not dropped by more than its radius;
      ``lost`` otherwise. ``maintained``: no contact ever opened.
    * ``slip_m``: the larger over the two contacts of the sliding distance
      ``sum |gamma_T^E| h`` over the steps in slip.
    * ``max_internal_force_N``: the squeeze, ``max_t min_k Lambda_N,k / h`` (the normal force
      both fingers press with at once: the internal-force part of two opposing contacts).
    * ``disk_drop_m``, ``disk_rotation_rad``: disk pose change start → end.
    """
    from nsmb.studies.nonfixed_grasp.checks import OPEN, SLIP, contact_maintained, step_data
    from nsmb.studies.nonfixed_grasp.scene import params_from_cli

    p = params_from_cli(scenario, dict(params), h=traj.h, t_final=float(traj.t[-1]))
    s = step_data(p, traj)
    h = np.diff(np.asarray(traj.t))
    n_end = max(1, int(round(GRASP_END_WINDOW * s.mode.shape[0])))
    closed_end = bool(np.all(s.mode[-n_end:] != OPEN))
    q = np.asarray(traj.q)
    drop = float(q[0, 3] - q[-1, 3])  # y_o: coordinates (th11, th12, x_o, y_o, phi_o, ...)
    slip = [float(np.sum(np.abs(s.gamma_E_T[:, k]) * h * (s.mode[:, k] == SLIP))) for k in (0, 1)]
    squeeze = np.min(np.asarray(traj.lambda_n), axis=1) / h
    return {"held": bool(closed_end and drop < float(p.R)),
            "maintained": bool(contact_maintained(s, 0) and contact_maintained(s, 1)),
            "slip_m": max(slip), "max_internal_force_N": float(np.max(squeeze)),
            "disk_drop_m": drop, "disk_rotation_rad": float(q[-1, 4] - q[0, 4])}


def grasp_impact_summary(traj: Any, params: dict[str, Any]) -> Summary:
    """:func:`grasp_summary` for the App. F scenario (``nonfixed-grasp-impact``, S2)."""
    return grasp_summary(traj, params, "S2")


SCENE_SUMMARIES: dict[str, Callable[[Any, dict[str, Any]], Summary]] = {
    "block-incline": block_incline_summary,
    "nonfixed-grasp": grasp_summary,
    "nonfixed-grasp-impact": grasp_impact_summary,
}


def scene_summary_fn(problem: str) -> Callable[[Any, dict[str, Any]], Summary] | None:
    """The scene-specific summary for ``problem``: its module's ``summarize`` or ours (a
    scene file's own ``summarize``, if it defines one)."""
    from nsmb.studies import SCENE_MODULES, is_scene_path, scene_file_module

    if is_scene_path(problem):
        fn = getattr(scene_file_module(problem), "summarize", None)
        return fn if callable(fn) else None
    if problem in SCENE_SUMMARIES:
        return SCENE_SUMMARIES[problem]

    for mod_name in SCENE_MODULES:
        mod = importlib.import_module(mod_name)
        sc = getattr(mod, "SCENE", None)
        if sc is not None and sc.name == problem:
            fn = getattr(mod, "summarize", None)
            return fn if callable(fn) else None
    return None


def summarize(problem: str, traj: Any, params: dict[str, Any]) -> Summary:
    """Generic figures plus the scene's own (scene keys win on a clash)."""
    out = generic_summary(traj)
    fn = scene_summary_fn(problem)
    if fn is not None:
        out.update(fn(traj, params))
    return out
