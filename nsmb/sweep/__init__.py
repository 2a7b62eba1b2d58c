"""Parameter sweeps over registered scenes (issue 10): grids, seeds, loky/dask, table, map.

``run_sweep(problem, grid, backend="loky"|"dask", workers=2)`` runs the Cartesian grid, each
task rebuilding its model from a picklable :class:`SweepTask` in the worker, and returns one
summary row per run (failures recorded, never raised). ``nsmb sweep`` is :func:`cli.main`.
"""

from nsmb.sweep.cli import add_parser
from nsmb.sweep.cli import main as cli_main
from nsmb.sweep.grid import cartesian, parse_grid, parse_grid_spec
from nsmb.sweep.runner import TIMING_COLUMNS, SweepResult, make_tasks, run_sweep
from nsmb.sweep.table import physics_view, read_csv, write_csv
from nsmb.sweep.tasks import SweepTask, run_task

__all__ = ["TIMING_COLUMNS", "SweepResult", "SweepTask", "add_parser", "cartesian", "cli_main",
           "make_tasks", "parse_grid", "parse_grid_spec", "physics_view", "read_csv",
           "run_sweep", "run_task", "write_csv"]
