"""Thesis ch. 3, fixed vs non-fixed grasp: the planar two-arm disk scene of the non-fixed grasp
(§3.4.2), once with the fingertips welded to the disk (bilateral constraints, the fixed-grasp
model) and once with frictional unilateral contacts, under the same PD + gravity controller,
squeeze and commanded step; the step amplitude (the commanded object acceleration) is swept
until the contact grasp slips or lets go.

Usage::

    python problems/compare_grasps.py --out results/compare-grasps [--set mu=0.3 ...]

keys: ``steps=(0.0,0.02,0.1)``, ``mu=0.3``, ``delta_ref=0.005``, ``t_step=0.2``,
``fixed=weld|pin``, ``t_final=0.5``, ``h=4e-5``. Writes ``compare_table.md/.csv``,
``compare_summary.json``, ``fig_compare_grasps.png`` (the figure of ``docs/compare-grasps.md``)
and both runs of every amplitude.
"""

from __future__ import annotations

import ast
import json
from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli


def main(argv: list[str] | None = None) -> int:
    """Sweep the amplitudes, write the outputs, print the table and the breakdown."""
    from nsmb.studies.compare_grasps.scene import DEFAULTS, sweep, table_markdown, write_outputs

    a = _cli.parser(__doc__, "results/compare-grasps").parse_args(argv)
    out = Path(a.out)
    sets = _cli.assignments(a.set)
    params = dict(DEFAULTS)
    t_final, h = float(sets.pop("t_final", 0.5)), float(sets.pop("h", 4e-5))
    for k, v in sets.items():
        if k not in params:
            raise SystemExit(f"unknown key {k!r}; known: {sorted(params) + ['h', 't_final']}")
        params[k] = ast.literal_eval(v) if k == "steps" else type(DEFAULTS[k])(v)
    over = {k: float(params[k]) for k in ("mu", "delta_ref", "t_step")}
    results = sweep(tuple(params["steps"]), t_final=t_final, fixed=params["fixed"], h=h, **over)
    summary = write_outputs(results, out, {**params, "h": h, "t_final": t_final})
    print(table_markdown(results))
    print(json.dumps(summary["breakdown"], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
