"""One sweep task: a picklable config, run in a worker, returning a flat summary row.

The task carries only plain data (problem name, parameter dict, seed, step settings); the worker
rebuilds the model from it through the scene registry (live simulator objects are not
pickled). Any exception inside the run is caught and recorded in the row
(``status = "error"``, ``error = "Type: message"``) so one bad grid point never stops a sweep.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class SweepTask:
    """Everything a worker needs to run one grid point (picklable: plain data only).

    Attributes
    ----------
    index : int
        Position in the grid (row number of the table).
    problem : str
        Scene name in the registry (``nsmb problems``) or a scene file's path.
    params : dict
        Grid parameters of this point (overrides of the scene defaults).
    seed_entropy, seed_spawn_key : int, tuple
        The task's :class:`numpy.random.SeedSequence` (``SeedSequence(entropy,
        spawn_key=...)``), spawned from the sweep's root sequence.
    h, t_final : float or None
        Step and duration (``None``: the scene's defaults).
    solver : str
        Per-step contact solver.
    """

    index: int
    problem: str
    params: dict[str, Any] = field(hash=False)
    seed_entropy: int = 0
    seed_spawn_key: tuple[int, ...] = ()
    h: float | None = None
    t_final: float | None = None
    solver: str = "prox"

    def seed_sequence(self) -> np.random.SeedSequence:
        """This task's seed sequence (independent of scheduling order)."""
        return np.random.SeedSequence(self.seed_entropy, spawn_key=self.seed_spawn_key)

    def seed(self) -> int:
        """A 63-bit integer seed drawn from :meth:`seed_sequence` (recorded in the table)."""
        return int(self.seed_sequence().generate_state(1, np.uint64)[0] >> np.uint64(1))


def run_task(task: SweepTask) -> dict[str, Any]:
    """Run one grid point and summarise it; never raises for a failing run.

    Returns
    -------
    dict
        ``index``, ``seed``, the grid parameters, ``status`` (``"ok"``, ``"stopped"`` for a
        run that ended early, e.g. on a non-finite state, with the reason in ``error``, or
        ``"error"``), ``error`` (empty when ok), the scene summary
        (:func:`nsmb.sweep.summaries.summarize`) and ``wall_s`` (the whole task, model build
        included).
    """
    t0 = time.perf_counter()
    seed = task.seed()
    row: dict[str, Any] = {"index": task.index, "seed": seed, **task.params}
    try:
        from nsmb.studies import resolve_scene, run_scene
        from nsmb.sweep.summaries import summarize

        scene = resolve_scene(task.problem)
        overrides = dict(task.params)
        if "seed" in scene.defaults and "seed" not in overrides:
            overrides["seed"] = seed
        traj = run_scene(scene, overrides, h=task.h, t_final=task.t_final, solver=task.solver)
        summary = summarize(task.problem, traj, scene.params(overrides))
        stopped = traj.metadata.get("stopped_early")
        row.update(status="stopped" if stopped else "ok", error=stopped or "")
        row.update(summary)
    except Exception as exc:  # noqa: BLE001 — recorded in the table, by design
        row.update(status="error", error=f"{type(exc).__name__}: {exc}")
        row["traceback"] = traceback.format_exc(limit=5)
    row["wall_s"] = time.perf_counter() - t0
    return row
