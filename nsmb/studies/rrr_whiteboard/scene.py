"""The registry entry ``nsmb run rrr-whiteboard`` (thesis §2.8; ``--set fast=true``: App. B.2).

:func:`run_scene` simulates :func:`nsmb.studies.rrr_whiteboard.study.run` and returns a
:class:`WhiteboardTrajectory`: an engine :class:`~nsmb.trajectory.Trajectory` with the probe
contact as its one contact (``lambda_n``, ``lambda_t`` along the contact's tangents
``t_1 = e_z``, ``t_2 = e_x`` (:meth:`nsmb.spatial.PointContact.tangents`), ``gap`` at the
step's midpoint, ``gamma_n``/``gamma_t`` after the step, ``gamma_n_pre`` the previous step's
``gamma_n``) and the joint friction impulses ``lambda_f``, whose ``write_dir`` also writes
``summary.json`` (:func:`~nsmb.studies.rrr_whiteboard.study.summary`), ``table.md``
(the thesis's figures beside the simulated ones), the controller's log
(``whiteboard_log.npz``, one row per sample) and the figures
(:mod:`nsmb.studies.rrr_whiteboard.figures`).
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from nsmb.events import detect_events
from nsmb.outdir import write_json
from nsmb.studies.base import Scene
from nsmb.studies.rrr_whiteboard.study import WhiteboardConfig, WhiteboardRun, run, summary, table
from nsmb.trajectory import Trajectory

__all__ = ["SCENE", "WhiteboardTrajectory", "to_trajectory"]


class WhiteboardTrajectory(Trajectory):
    """A :class:`Trajectory` that also writes the study's summary, table, log and figures."""

    run_data: WhiteboardRun | None = None

    def write_dir(self, out: str | Path) -> Path:
        out = super().write_dir(out)
        r = getattr(self, "run_data", None)
        if r is not None:
            from nsmb.studies.rrr_whiteboard.figures import save_figures

            s = summary(r)
            write_json(out / "summary.json", s)
            title = "App. B.2 (fast circle)" if r.config.fast else "§2.8.2"
            (out / "table.md").write_text(table(s, title=title), encoding="utf-8")
            np.savez_compressed(out / "whiteboard_log.npz", **r.log)
            save_figures(r, out)
        return out


def to_trajectory(r: WhiteboardRun) -> WhiteboardTrajectory:
    """The run in the engine's trajectory layout (see the module docstring)."""
    res = r.res
    n = res.steps
    ln = res.lambda_n
    gn = res.gamma_n
    gt = res.gamma_t.reshape(n, -1)
    pre = np.vstack((np.zeros((1, gn.shape[1])), gn[:-1]))
    labels = [c.name for c in r.model.contacts]
    meta: dict[str, Any] = {
        "h": r.config.h, "loop_wall_s": res.loop_wall_s, "us_per_step": res.us_per_step,
        "compile_s": res.meta.get("compile_s"), "integrator": "spatial-midpoint",
        "solver": res.meta.get("solver"), "joint_coulomb": r.model.joint_coulomb,
    }
    tr = WhiteboardTrajectory(
        t=res.t, q=res.q, u=res.u, lambda_n=ln, lambda_t=res.lambda_t.reshape(n, -1),
        gap=res.gap, gamma_n=gn, gamma_t=gt, gamma_n_pre=pre, lambda_b=res.lambda_b,
        kv_force=res.kv_force, residual=res.residual, iterations=res.iterations,
        method=res.method, status=np.minimum(res.step_status, 1), n_active=res.n_active,
        events=detect_events(res.t, ln, gn, gt, pre, labels), metadata=meta,
        contact_labels=labels, lambda_f=res.lambda_f)
    tr.run_data = r
    return tr


_DEFAULTS: dict[str, Any] = {f.name: f.default for f in fields(WhiteboardConfig)
                             if f.name not in ("h", "t_final", "timeline")}


def _run(params: dict, *, h: float, t_final: float, solver: str = "prox",
         progress: bool = False) -> WhiteboardTrajectory:
    if solver != "prox":
        raise ValueError(f"solver must be 'prox' for rrr-whiteboard, got {solver!r}")
    p = dict(params)
    for k in ("stiffness", "damping"):
        p[k] = float(p[k])
    cfg = WhiteboardConfig(h=h, t_final=t_final, **p)
    return to_trajectory(run(cfg))


SCENE = Scene(
    name="rrr-whiteboard",
    description="direct-drive RRR arm drawing a half circle on a whiteboard with FT-HIC "
                "(thesis §2.8; --set fast=true: App. B.2)",
    defaults=_DEFAULTS, run=_run, h=5e-4, t_final=WhiteboardConfig().duration,
    options=("h", "t_final"))
