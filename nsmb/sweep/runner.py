"""Running a grid of :class:`~nsmb.sweep.tasks.SweepTask` on joblib (loky) or dask.distributed.

* ``loky`` (default): loky's reusable process pool (the one under :class:`joblib.Parallel`),
  one future per task; a worker that dies fails only the task it ran (:func:`_run_loky`);
  ``workers=1`` runs in this process.
* ``dask``: :class:`distributed.Client` on ``scheduler`` (an address such as
  ``tcp://host:8786``) or, without one, a local process cluster
  (``LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
  dashboard_address=None)``); ``client.map`` then
  ``as_completed`` for the bar, and the rows are put back in grid order.

Every finished row is handed to ``on_row`` at once (``nsmb sweep`` appends it to a file), and
rows of an earlier run can be passed back as ``done_rows`` so a rerun skips them.

Both backends run the same pure function on the same picklable tasks with seeds spawned from one
:class:`numpy.random.SeedSequence`, so the tables agree value for value apart from the wall-clock
columns (:data:`TIMING_COLUMNS`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nsmb.sweep.grid import cartesian
from nsmb.sweep.tasks import SweepTask, run_task

BACKENDS = ("loky", "dask")
# columns that measure this machine's clock, not the physics: excluded from table equality
TIMING_COLUMNS = ("wall_s", "loop_wall_s")


@dataclass
class SweepResult:
    """Rows (grid order) and the grid that produced them."""

    problem: str
    grid: dict[str, list[Any]]
    rows: list[dict[str, Any]]
    backend: str
    workers: int
    root_seed: int
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def n_failed(self) -> int:
        return sum(r.get("status") != "ok" for r in self.rows)


def make_tasks(problem: str, grid: Mapping[str, Sequence[Any]], *, root_seed: int = 0,
               h: float | None = None, t_final: float | None = None,
               solver: str = "prox") -> list[SweepTask]:
    """One task per grid point; task ``i`` gets ``SeedSequence(root_seed).spawn(n)[i]``."""
    points = cartesian(grid)
    seqs = np.random.SeedSequence(int(root_seed)).spawn(len(points))
    return [SweepTask(i, problem, p, int(s.entropy), tuple(int(k) for k in s.spawn_key),
                      h, t_final, solver)
            for i, (p, s) in enumerate(zip(points, seqs, strict=True))]


def _check(backend: str, workers: int) -> None:
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if int(workers) < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")


def _crashed_row(task: SweepTask, exc: BaseException) -> dict[str, Any]:
    """The row of a task whose worker process died (recorded as failed, the sweep goes on)."""
    return {"index": task.index, "seed": task.seed(), **task.params, "status": "error",
            "error": f"worker process died: {type(exc).__name__}: {' '.join(str(exc).split())}",
            "wall_s": float("nan")}


def _run_loky(tasks: list[SweepTask], workers: int, on_row: Callable[[dict], None],
              fn: Callable[[SweepTask], dict] = run_task) -> list[dict]:
    """Run ``tasks`` on loky's process pool; a dying worker does not end the sweep.

    A worker that dies (killed, segfault, out of memory) breaks the pool and fails every
    unfinished task with ``TerminatedWorkerError``. Those tasks are run again, each alone in
    a one-worker pool: one that dies there too is recorded as failed
    (:func:`_crashed_row`), the others give their rows. ``fn`` is the task function.
    """
    from concurrent.futures import as_completed

    from joblib.externals.loky import get_reusable_executor
    from joblib.externals.loky.process_executor import BrokenProcessPool

    rows: list[dict] = []

    def got(row: dict) -> None:
        rows.append(row)
        on_row(row)

    if workers == 1:
        for t in tasks:
            got(fn(t))
        return rows
    ex = get_reusable_executor(max_workers=workers)
    try:
        futures = {ex.submit(fn, t): t for t in tasks}
        broken: list[SweepTask] = []
        for fut in as_completed(futures):
            try:
                got(fut.result())
            except BrokenProcessPool:
                broken.append(futures[fut])
        for t in sorted(broken, key=lambda t: t.index):  # isolate the one that kills its worker
            ex = get_reusable_executor(max_workers=1)
            try:
                got(ex.submit(fn, t).result())
            except BrokenProcessPool as exc:
                got(_crashed_row(t, exc))
    except BaseException:  # interrupted: stop the workers now instead of waiting for them
        ex.shutdown(wait=False, kill_workers=True)
        raise
    return rows


def _run_dask(tasks: list[SweepTask], workers: int, scheduler: str | None,
              on_row: Callable[[dict], None]) -> list[dict]:
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = client.map(run_task, tasks, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        rows: list[dict | None] = [None] * len(tasks)
        for fut in as_completed(futures):
            i = index[fut.key]
            if fut.status == "error":  # the worker itself failed (run_task never raises)
                rows[i] = _crashed_row(tasks[i], fut.exception())
            else:
                rows[i] = fut.result()
            on_row(rows[i])
        return [r for r in rows if r is not None]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(problem: str, grid: Mapping[str, Sequence[Any]], *, backend: str = "loky",
              workers: int = 2, scheduler: str | None = None, root_seed: int = 0,
              h: float | None = None, t_final: float | None = None, solver: str = "prox",
              progress: bool = False, done_rows: Mapping[int, dict] | None = None,
              on_row: Callable[[dict], None] | None = None) -> SweepResult:
    """Run ``problem`` at every point of the Cartesian ``grid``.

    Parameters
    ----------
    problem : str
        Scene name (``nsmb problems``) or a scene file's path
        (:func:`nsmb.studies.resolve_scene`); checked here, before any worker starts. The
        tasks carry a file's absolute path, so workers find it whatever their directory.
    grid : mapping
        ``{parameter: [values...]}``; every key must be a parameter of the scene.
    backend : {"loky", "dask"}
        joblib's loky process pool, or dask.distributed.
    workers : int
        Processes (loky ``n_jobs`` / local cluster workers). Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a running dask scheduler (``backend="dask"`` only).
    root_seed : int
        Root of the :class:`numpy.random.SeedSequence` the task seeds are spawned from.
    h, t_final, solver :
        Passed to every run (``None``: the scene's defaults).
    progress : bool
        Text progress bar on stderr (one tick per finished task).
    done_rows : mapping, optional
        Rows of an earlier run of the same sweep by grid index; those points are not run
        again (a resumed sweep).
    on_row : callable, optional
        Called with every new row as soon as it is finished (e.g. to append it to a file).

    Returns
    -------
    SweepResult
        One row per grid point, in grid order; failed runs have ``status == "error"``
        (a task whose worker process died included).
    """
    from nsmb.progress import ProgressBar
    from nsmb.studies import is_scene_path, resolve_scene

    _check(backend, workers)
    if scheduler is not None and backend != "dask":
        raise ValueError(f"scheduler={scheduler!r} needs backend='dask', got {backend!r}")
    scene = resolve_scene(problem)
    for key in grid:
        if key not in scene.defaults:
            raise ValueError(f"unknown parameter {key!r} for problem {problem!r}; "
                             f"valid keys: {', '.join(sorted(scene.defaults))}")
    grid = {k: list(v) for k, v in grid.items()}
    task_problem = str(Path(problem).resolve()) if is_scene_path(problem) else problem
    tasks = make_tasks(task_problem, grid, root_seed=root_seed, h=h, t_final=t_final, solver=solver)
    kept = {i: dict(r) for i, r in (done_rows or {}).items() if 0 <= i < len(tasks)}
    todo = [t for t in tasks if t.index not in kept]
    with ProgressBar(len(tasks), label="runs", enabled=progress) as bar:
        done = [len(kept)]
        bar.update(done[0])

        def tick(row: dict) -> None:
            if on_row is not None:
                on_row(row)
            done[0] += 1
            bar.update(done[0])

        if not todo:
            new_rows = []
        elif backend == "loky":
            new_rows = _run_loky(todo, int(workers), tick)
        else:
            new_rows = _run_dask(todo, int(workers), scheduler, tick)
    by_index = {**kept, **{r["index"]: r for r in new_rows}}
    rows = [by_index[i] for i in sorted(by_index)]
    return SweepResult(problem, grid, rows, backend, int(workers), int(root_seed),
                       meta={"h": h, "t_final": t_final, "solver": solver,
                             "scheduler": scheduler})
