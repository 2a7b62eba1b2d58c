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


def generic_summary(traj: Any) -> Summary:
    """Solver and timing figures every scene has (the ``stats.json`` fields)."""
    st = traj.stats()
    min_gap = st.get("min_gap")
    return {
        "steps": int(st["steps"]),
        "unconverged_steps": int(st["unconverged_steps"]),
        "max_residual": float(st["max_residual"]),
        "max_iterations": int(st["max_iterations"]),
        "min_gap": float("nan") if min_gap is None else float(min_gap),
        "loop_wall_s": float(st["loop_wall_s"]),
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


SCENE_SUMMARIES: dict[str, Callable[[Any, dict[str, Any]], Summary]] = {
    "block-incline": block_incline_summary,
}


def scene_summary_fn(problem: str) -> Callable[[Any, dict[str, Any]], Summary] | None:
    """The scene-specific summary for ``problem``: its module's ``summarize`` or ours."""
    if problem in SCENE_SUMMARIES:
        return SCENE_SUMMARIES[problem]
    from nsmb.scenes import SCENE_MODULES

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
