"""The whiteboard experiment of thesis §2.8 with and without joint friction, side by side.

Runs ``nsmb run rrr-whiteboard`` for the default model and the variants of
``docs/rrr-whiteboard.md`` (light and no joint friction, App. B.2's fast circle, a compliant
board, no F/T filter, actuator gains 10 % off with and without joint friction), each into
``OUT/<label>/`` (every file ``nsmb run`` writes), and writes ``OUT/comparison.md``: the
thesis's figures beside every run's. ``--set`` assignments apply to every run.

Usage::

    python problems/rrr_whiteboard.py --out results/rrr-whiteboard [--set mu=0.3]
"""

from __future__ import annotations

import sys
from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

#: label -> the run's own ``--set`` assignments
VARIANTS: dict[str, dict[str, str]] = {
    "default": {},
    "joint_friction=0.25": {"joint_friction": "0.25"},
    "joint_friction=0": {"joint_friction": "0"},
    "fast=true": {"fast": "true"},
    "stiffness=2e4 damping=200": {"stiffness": "2e4", "damping": "200"},
    "filter_cutoff=0": {"filter_cutoff": "0"},
    "actuator_gain=0.9,0.9,0.9": {"actuator_gain": "0.9,0.9,0.9"},
    "actuator_gain=1.1,1.1,1.1": {"actuator_gain": "1.1,1.1,1.1"},
    "joint_friction=0 actuator_gain=0.9,0.9,0.9": {"joint_friction": "0",
                                                   "actuator_gain": "0.9,0.9,0.9"},
    "joint_friction=0 actuator_gain=1.1,1.1,1.1": {"joint_friction": "0",
                                                   "actuator_gain": "1.1,1.1,1.1"},
}


def main(argv: list[str] | None = None) -> int:
    """Run the variants into ``--out`` and print the comparison; 2 on a bad setting."""
    from nsmb.studies import get_scene
    from nsmb.studies.base import parse_overrides, run_scene
    from nsmb.studies.rrr_whiteboard.study import comparison, summary

    a = _cli.parser(__doc__, "results/rrr-whiteboard").parse_args(argv)
    out = Path(a.out)
    scene = get_scene("rrr-whiteboard")
    common = _cli.assignments(a.set)
    sums = {}
    try:
        for label, own in VARIANTS.items():
            items = [f"{k}={v}" for k, v in {**common, **own}.items()]
            traj = run_scene(scene, parse_overrides(scene, items))
            traj.write_dir(out / label.replace(" ", "_").replace("=", "-"))
            sums[label] = summary(traj.run_data)
            print(f"{label}: done", flush=True)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    md = comparison(sums)
    (out / "comparison.md").write_text(md, encoding="utf-8")
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
