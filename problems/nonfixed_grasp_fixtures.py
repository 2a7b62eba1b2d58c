"""Write the A10 solver fixtures ``contact/fixtures/grasp_*.npz`` from S1 and S2 runs.

    python problems/nonfixed_grasp_fixtures.py [--out contact/fixtures] [--per-category 6]

Runs both scenarios for 1 s on the engine, picks sticking, sliding, impact and opening
steps (:func:`nsmb.scenes.nonfixed_grasp_fixtures.select_steps`) and saves the engine's
per-step contact problem of each, with the trajectory's impulses and the step's start
state alongside. Deterministic: the same code gives the same files.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from nsmb.scenes.nonfixed_grasp import scenario_params, simulate_grasp  # noqa: E402
from nsmb.scenes.nonfixed_grasp_checks import step_data  # noqa: E402
from nsmb.scenes.nonfixed_grasp_fixtures import select_steps, write_fixtures  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "contact"
                                         / "fixtures"))
    ap.add_argument("--per-category", type=int, default=4)
    args = ap.parse_args(argv)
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
