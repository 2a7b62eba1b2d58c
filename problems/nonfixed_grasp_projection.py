"""Convergence in h of the non-fixed grasp (S1) with and without the position projection.

For h = 4e-5/f, f = 1, 2, 4, ... (``--f``), runs S1 to ``--t-final`` (tolerance 1e-13, so
the solver's absolute tolerance does not mask the discretisation error) with
``projection`` off and on, and prints per run: open/close/impact/total events in
0.2–0.3 s, the deepest recorded midpoint gap over the whole run and after 0.21 s, the
largest projection residual, µs/step; then the successive differences
``e_f(t) = max |q_f(t) - q_2f(t)|`` and their ratios ``e_f / e_2f`` (2 = first order) at
the times ``--times``.

    python problems/nonfixed_grasp_projection.py --f 1 2 4 8 16 --t-final 1.0
    python problems/nonfixed_grasp_projection.py --json out.json
    python problems/nonfixed_grasp_projection.py --cost 3     # µs/step off/on, S1 1 s, h 4e-5
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nsmb.scenes.nonfixed_grasp import scenario_params, simulate_grasp  # noqa: E402


def run(f: int, projection: bool, t_final: float) -> dict:
    h = 4e-5 / f
    tr = simulate_grasp(scenario_params("S1", h=h, tol=1e-13, t_final=t_final),
                        projection=projection)
    win = [e for e in tr.events if 0.2 <= e["time"] <= 0.3]
    k21 = int(round(0.21 / h))
    return {
        "f": f, "h": h, "projection": projection, "traj": tr,
        "events_02_03": len(win),
        "events_02_03_by_type": {k: sum(e["type"] == k for e in win)
                                 for k in ("open", "close", "impact", "stick_to_slip",
                                           "slip_to_stick")},
        "min_gap": float(tr.gap.min()), "min_gap_after_0.21": float(tr.gap[k21:].min()),
        "max_residual": float(tr.residual.max()),
        "unconverged": int(np.count_nonzero(tr.status)),
        "projection_max_residual": (float(tr.projection_residual.max())
                                    if tr.projection_residual is not None else None),
        "us_per_step": float(tr.metadata["us_per_step"]),
    }


def cost(repeat: int) -> int:
    """Median µs/step of S1 (1 s, h = 4e-5, tolerance 1e-9) without / with the projection,
    runs alternating so that both see the same machine load."""
    us: dict[bool, list[float]] = {False: [], True: []}
    for _ in range(repeat + 1):            # the first round loads the compiled kernels
        for proj in (False, True):
            tr = simulate_grasp(scenario_params("S1", t_final=1.0), projection=proj)
            us[proj].append(float(tr.metadata["us_per_step"]))
    for proj, v in us.items():
        print(f"projection={'on' if proj else 'off'}: median {np.median(v[1:]):.2f} us/step "
              f"({', '.join(f'{x:.2f}' for x in v[1:])})")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--f", type=int, nargs="+", default=[1, 2, 4, 8, 16])
    ap.add_argument("--t-final", type=float, default=1.0)
    ap.add_argument("--times", type=float, nargs="+", default=[0.1, 0.21, 0.25, 0.3, 0.5, 1.0])
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--cost", type=int, default=0,
                    help="only time S1 (1 s, h = 4e-5) off/on, alternating, this many times")
    a = ap.parse_args(argv)
    if a.cost:
        return cost(a.cost)
    times = [t for t in a.times if t <= a.t_final + 1e-12]
    out: dict = {"f": a.f, "times": times, "runs": [], "ratios": {}}
    for proj in (False, True):
        runs = [run(f, proj, a.t_final) for f in a.f]
        print(f"\nprojection={'on' if proj else 'off'}")
        print(" f  events(0.2-0.3)  open/close/impact  min gap     min gap>0.21  proj res   "
              "us/step")
        for r in runs:
            b = r["events_02_03_by_type"]
            pr = r["projection_max_residual"]
            print(f"{r['f']:2d}  {r['events_02_03']:15d}  {b['open']:4d}/{b['close']:d}/"
                  f"{b['impact']:d}{'':8s} {r['min_gap']:.2e}  {r['min_gap_after_0.21']:.2e}"
                  f"     {'-' if pr is None else f'{pr:.1e}':8s} {r['us_per_step']:.2f}")
        diffs = {}
        for t in times:
            e = []
            for r1, r2 in zip(runs, runs[1:], strict=False):
                q1 = r1["traj"].q[int(round(t / r1["h"]))]
                q2 = r2["traj"].q[int(round(t / r2["h"]))]
                e.append(float(np.max(np.abs(q1 - q2))))
            diffs[t] = e
            rat = [a_ / b_ if b_ > 0 else float("inf") for a_, b_ in zip(e, e[1:], strict=False)]
            out["ratios"][f"{'on' if proj else 'off'}@{t}"] = {"diffs": e, "ratios": rat}
            print(f"t = {t:5.2f}  diffs " + " ".join(f"{x:.2e}" for x in e)
                  + "   ratios " + " ".join(f"{x:.2f}" for x in rat))
        for r in runs:
            r.pop("traj")
            out["runs"].append(r)
    if a.json:
        a.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
