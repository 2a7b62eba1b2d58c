"""Parameter sweeps over registered scenes (issue 10): grids, seeds, loky/dask, table, map.

``run_sweep(problem, grid, backend="loky"|"dask", workers=2)`` runs the Cartesian grid, each
task rebuilding its model from a picklable :class:`SweepTask` in the worker, and returns one
summary row per run (failures recorded, never raised). ``nsmb sweep`` is :func:`cli.main`.

The names are loaded on first use: ``nsmb --help`` registers the ``sweep`` sub-command
(:mod:`nsmb.sweep.cli`, argparse only) without importing numpy or the runner.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from nsmb.sweep.cli import add_parser
    from nsmb.sweep.cli import main as cli_main
    from nsmb.sweep.grid import cartesian, parse_grid, parse_grid_spec
    from nsmb.sweep.runner import TIMING_COLUMNS, SweepResult, make_tasks, run_sweep
    from nsmb.sweep.table import physics_view, read_csv, write_csv
    from nsmb.sweep.tasks import SweepTask, run_task

_WHERE = {
    "add_parser": ("cli", "add_parser"), "cli_main": ("cli", "main"),
    **{n: ("grid", n) for n in ("cartesian", "parse_grid", "parse_grid_spec")},
    **{n: ("runner", n) for n in ("TIMING_COLUMNS", "SweepResult", "make_tasks", "run_sweep")},
    **{n: ("table", n) for n in ("physics_view", "read_csv", "write_csv")},
    **{n: ("tasks", n) for n in ("SweepTask", "run_task")},
}


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'nsmb.sweep' has no attribute {name!r}")
    module, attr = _WHERE[name]
    return getattr(import_module(f"nsmb.sweep.{module}"), attr)


__all__ = ["TIMING_COLUMNS", "SweepResult", "SweepTask", "add_parser", "cartesian", "cli_main",
           "make_tasks", "parse_grid", "parse_grid_spec", "physics_view", "read_csv",
           "run_sweep", "run_task", "write_csv"]
