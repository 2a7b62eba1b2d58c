"""Thesis §3.4.2 and App. F (S1 and S2): write the solver fixtures
``contact/fixtures/grasp_*.npz`` from the two scenarios' runs.

Usage::

    python problems/nonfixed_grasp_fixtures.py [--out contact/fixtures] [--set per_category=4]

Runs both scenarios for 1 s on the engine, picks sticking, sliding, impact and opening
steps (:func:`nsmb.studies.nonfixed_grasp.fixtures.select_steps`) and saves the engine's
per-step contact problem of each, with the trajectory's impulses and the step's start
state alongside. Deterministic: the same code gives the same files. ``tests/contact`` checks
every solver of ``contact`` on them.
"""

from __future__ import annotations

from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

from nsmb.studies.nonfixed_grasp.checks import step_data  # noqa: E402
from nsmb.studies.nonfixed_grasp.fixtures import select_steps, write_fixtures  # noqa: E402
from nsmb.studies.nonfixed_grasp.scene import scenario_params, simulate_grasp  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    """Both scenarios' fixtures into ``--out``."""
    args = _cli.parser(__doc__, str(Path(__file__).resolve().parents[1] / "contact"
                                    / "fixtures")).parse_args(argv)
    args.per_category = int(_cli.assignments(args.set, {"per_category": 4})
                            .get("per_category", 4))
    for scenario in ("S1", "S2"):
        p = scenario_params(scenario)
        traj = simulate_grasp(p)
        steps = select_steps(step_data(p, traj), per_category=args.per_category)
        paths = write_fixtures(p, traj, steps, args.out, f"grasp_{scenario.lower()}")
        cats = sorted({c for c, _ in steps})
        print(f"{scenario}: {len(paths)} fixtures ({', '.join(cats)}) -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
