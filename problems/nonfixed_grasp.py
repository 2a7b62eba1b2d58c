"""Reproduce the thesis's non-fixed-grasp simulations (§3.4.2 Figs. 3.8–3.11, App. F
Figs. F.1–F.5) on the nsmb engine.

    python problems/nonfixed_grasp.py [--scenario S1|S2|both] [--out results/nonfixed-grasp]
                                      [--set key=value ...]

Writes per scenario ``OUT/<scenario>/``: ``trajectory.npz``, ``events.json``, ``stats.json``
(the engine's files), the PNG figures and ``grasp_report.json`` (acceptance checks A1–A4,
event counts, impact energies). Parameters (spec §8.5) are overridable with ``--set``.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import fields
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from nsmb.overrides import parse_assignments  # noqa: E402
from nsmb.scenes.nonfixed_grasp import scenario_params, simulate_grasp, write_results  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="both", choices=["S1", "S2", "both"])
    ap.add_argument("--out", default="results/nonfixed-grasp")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    for sc in (["S1", "S2"] if args.scenario == "both" else [args.scenario]):
        base = scenario_params(sc)
        defaults = {f.name: getattr(base, f.name) for f in fields(base)}
        p = scenario_params(sc, **parse_assignments(args.set, defaults, f" for scenario {sc}"))
        traj = simulate_grasp(p, progress=True)
        out = Path(args.out) / sc
        traj.write_dir(out)
        paths = write_results(p, traj, out)
        st = traj.stats()
        print(f"{sc}: {st.get('steps')} steps, {st.get('us_per_step', float('nan')):.1f} µs/step"
              f" -> {out} ({len(paths)} figure/report files)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
