"""``nsmb sweep PROBLEM --grid ... --out DIR``: the command-line face of :func:`run_sweep`.

Writes ``DIR/sweep.csv`` (one row per run), ``DIR/sweep_map.png`` (the map of ``--metric``,
default ``held`` where the scene reports it), ``DIR/sweep.json`` (problem, grid, backend,
seeds, failures, wall time), ``DIR/sweep_rows.jsonl`` (the rows as they finished) and, if some
run failed, ``DIR/errors.txt`` (tracebacks), listed in ``DIR/manifest.json``
(:mod:`nsmb.outdir`). ``DIR`` is checked before any worker starts. Rerunning the same sweep
(same problem, grid, seed, ``--h``, ``--t-final``, ``--solver``) into ``DIR`` skips the rows
that finished ``ok``, e.g. after an interrupt.

Exit status: 0 every row ``ok``; 2 nothing was run (bad input or ``--out``); 3 the table is
written but some rows failed or stopped early; 130 / 143 interrupted (the finished rows stay
in ``sweep_rows.jsonl`` for the rerun).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``sweep`` sub-command on the ``nsmb`` parser's ``subparsers``."""
    s = subparsers.add_parser(
        "sweep", help="run a problem over a Cartesian parameter grid (joblib/dask) and write "
                      "sweep.csv + sweep_map.png")
    s.add_argument("problem", help="problem name (see `nsmb problems`) or the path of a scene "
                                   "file (a .py file defining SCENE = Scene(...))")
    s.add_argument("--grid", action="append", required=True, metavar="KEY=SPEC",
                   help="grid axis: key=start:stop:num (linspace) or key=v1,v2,... (repeatable;"
                        " the Cartesian product of all axes is run)")
    s.add_argument("--out", required=True, help="output directory")
    s.add_argument("--backend", default="loky", choices=["loky", "dask"],
                   help="joblib's loky pool (default) or dask.distributed")
    s.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask scheduler address (default: start a local cluster)")
    s.add_argument("--seed", type=int, default=0,
                   help="root of the numpy SeedSequence the run seeds are spawned from")
    s.add_argument("--h", type=float, default=None, help="time step of every run (s)")
    s.add_argument("--t-final", type=float, default=None, help="duration of every run (s)")
    s.add_argument("--solver", default=None,
                   help="per-step contact solver (default: the problem's, see nsmb problems)")
    s.add_argument("--metric", default=None, help="table column drawn on the map")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.set_defaults(func=main)
    return s


def main(args: argparse.Namespace) -> int:
    """Run the sweep described by parsed ``args``; returns the exit status."""
    from nsmb import interrupt
    from nsmb.outdir import RunDir
    from nsmb.studies import parse_overrides, resolve_scene
    from nsmb.sweep.grid import parse_grid
    from nsmb.sweep.runner import run_sweep
    from nsmb.sweep.table import RowLog

    t0 = time.perf_counter()
    try:
        scene = resolve_scene(args.problem)

        def parse_value(key: str, text: str) -> Any:
            return parse_overrides(scene, [f"{key}={text}"])[key]

        grid = parse_grid(args.grid, parse_value)
        if args.solver is None:
            args.solver = scene.solver
        if args.scheduler is not None and args.backend != "dask":
            raise ValueError(f"--scheduler {args.scheduler!r} needs --backend dask")
        run_dir = RunDir.open(args.out)
        identity = {"problem": args.problem, "grid": grid, "root_seed": args.seed,
                    "h": args.h, "t_final": args.t_final, "solver": args.solver}
        log = RowLog(run_dir.path / ROWS, identity)
        done = log.resume()
        run_dir.begin({"command": "sweep", "problem": args.problem}, [ROWS])
        res = run_sweep(args.problem, grid, backend=args.backend, workers=args.workers,
                        scheduler=args.scheduler, root_seed=args.seed, h=args.h,
                        t_final=args.t_final, solver=args.solver,
                        progress=not args.no_progress, done_rows=done, on_row=log.append)
    except ValueError as exc:
        print(f"nsmb: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except interrupt.Interrupted as exc:
        print(f"nsmb sweep: interrupted by {exc.name}; the finished rows are kept in "
              f"{Path(args.out) / ROWS}, rerun the same command to resume", file=sys.stderr)
        return exc.exit_status
    if interrupt.requested() is not None:  # in-process runs stop early and return
        print(f"nsmb sweep: {interrupt.reason()}; the finished rows are kept in "
              f"{Path(args.out) / ROWS}, rerun the same command to resume", file=sys.stderr)
        return interrupt.exit_status() or 130
    try:
        info = _write(args, run_dir, grid, res, len(done), time.perf_counter() - t0)
    except OSError as exc:
        print(f"nsmb: error: cannot write the sweep into {args.out}: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({k: info[k] for k in ("runs", "failed", "resumed", "backend", "wall_s",
                                           "table", "map")}))
    return 3 if res.n_failed else 0


ROWS = "sweep_rows.jsonl"


def _write(args: argparse.Namespace, run_dir: Any, grid: dict, res: Any, resumed: int,
           wall: float) -> dict:
    """Stage the table, map and summary, commit them with the row log; returns the summary."""
    from nsmb.outdir import write_json
    from nsmb.sweep.figure import sweep_map
    from nsmb.sweep.table import write_csv

    out = run_dir.path
    keys = list(grid)
    with run_dir.staging() as stage:
        write_csv(stage / "sweep.csv", res.rows, keys)
        fig = None
        if keys and any(r.get("status") == "ok" for r in res.rows):
            fig = sweep_map(res.rows, keys, stage / "sweep_map.png", metric=args.metric,
                            title=f"{args.problem}: {args.metric or ''}".rstrip(": "))
        info = {"problem": args.problem, "grid": grid, "runs": len(res.rows),
                "failed": res.n_failed, "resumed": resumed, "backend": res.backend,
                "workers": res.workers, "scheduler": args.scheduler,
                "root_seed": res.root_seed, "h": args.h, "t_final": args.t_final,
                "solver": args.solver, "wall_s": wall, "table": str(out / "sweep.csv"),
                "map": None if fig is None else str(out / "sweep_map.png")}
        write_json(stage / "sweep.json", info, default=str)
        run_dir.commit(stage, {"command": "sweep", "problem": args.problem,
                               "complete": True, "failed_rows": res.n_failed,
                               "exit_status": 3 if res.n_failed else 0}, in_place=(ROWS,))
    return info
