"""Thesis §3.4.2 (S1, Figs. 3.8–3.11): convergence in h of the non-fixed grasp with and
without the position projection.

For h = 4e-5/f, f = 1, 2, 4, ... (``f``), runs S1 to ``t_final`` (tolerance 1e-13, so
the solver's absolute tolerance does not mask the discretisation error) with
``projection`` off and on, and prints per run: open/close/impact/micro-release/total events in
0.2–0.3 s, the deepest recorded midpoint gap over the whole run and after 0.21 s, the
largest projection residual, µs/step; then the successive differences
``e_f(t) = max |q_f(t) - q_2f(t)|`` and their ratios ``e_f / e_2f`` (2 = first order) at
the times ``times``; writes it all to ``OUT/projection.json``. ``--set cost=K`` only times S1
(1 s, h = 4e-5) off and on, alternating, K times. ``docs/engine.md`` quotes the results.

Usage::

    python problems/nonfixed_grasp_projection.py --out results/projection \
        [--set f=1,2,4,8,16 t_final=1.0 times=0.1,0.21,0.25,0.3,0.5,1.0]
    python problems/nonfixed_grasp_projection.py --set cost=3
"""

from __future__ import annotations

import json
from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

import numpy as np  # noqa: E402

from nsmb.studies.nonfixed_grasp.scene import scenario_params, simulate_grasp  # noqa: E402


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
                                 for k in ("open", "close", "impact", "micro_release",
                                           "stick_to_slip", "slip_to_stick")},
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
    """The convergence study (or, with ``cost``, the timing only)."""
    a = _cli.parser(__doc__, "results/projection").parse_args(argv)
    v = _cli.number_lists(a.set, {"f": "1,2,4,8,16", "t_final": "1.0",
                                  "times": "0.1,0.21,0.25,0.3,0.5,1.0", "cost": "0"})
    if v["cost"][0]:
        return cost(int(v["cost"][0]))
    fs, t_final = [int(f) for f in v["f"]], v["t_final"][0]
    times = [t for t in v["times"] if t <= t_final + 1e-12]
    out: dict = {"f": fs, "times": times, "runs": [], "ratios": {}}
    for proj in (False, True):
        runs = [run(f, proj, t_final) for f in fs]
        print(f"\nprojection={'on' if proj else 'off'}")
        print(" f  events(0.2-0.3)  open/close/impact/micro  min gap     min gap>0.21  "
              "proj res   us/step")
        for r in runs:
            b = r["events_02_03_by_type"]
            pr = r["projection_max_residual"]
            print(f"{r['f']:2d}  {r['events_02_03']:15d}  {b['open']:4d}/{b['close']:d}/"
                  f"{b['impact']:d}/{b['micro_release']:d}{'':8s} {r['min_gap']:.2e}  "
                  f"{r['min_gap_after_0.21']:.2e}"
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
    path = Path(a.out) / "projection.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
