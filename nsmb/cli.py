"""The ``nsmb`` command line: ``nsmb problems`` and ``nsmb run PROBLEM --out DIR ...``.

``nsmb run`` writes ``DIR/trajectory.npz`` (the arrays of :mod:`nsmb.trajectory`),
``DIR/events.json`` (the event log) and ``DIR/stats.json`` (``steps``, ``loop_wall_s``,
``us_per_step`` — the stepping loop only, no start-up — and solver statistics).
"""

from __future__ import annotations

import argparse
import json
import sys


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="nsmb",
        description="Nonsmooth multibody simulation (Moreau time-stepping with impacts and "
                    "Coulomb friction).")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("problems", help="list the runnable problems and their parameters")
    r = sub.add_parser("run", help="run a problem and write trajectory.npz, events.json, "
                                   "stats.json")
    r.add_argument("problem", help="problem name (see `nsmb problems`)")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--h", type=float, default=None, help="time step (s)")
    r.add_argument("--t-final", type=float, default=None, help="duration (s)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a problem parameter (repeatable)")
    r.add_argument("--solver", default="prox",
                   help="per-step solver: prox (default), lemke, osqp, osqp-desaxce, "
                        "clarabel (Anitescu CCP: flagged in slip), clarabel-desaxce; "
                        "spatial scenes (fixed-grasp): prox, cholesky (weld-only steps), "
                        "clarabel, clarabel-desaxce")
    r.add_argument("--scheme", default=None, choices=["midpoint", "theta"],
                   help="time-stepping scheme (default: the problem's, normally midpoint)")
    r.add_argument("--progress", action="store_true", help="show a progress bar")
    r.add_argument("--plots", action="store_true", help="also write PNG figures")
    from nsmb.viz import cli as viz_cli

    viz_cli.add_run_options(r)
    viz_cli.add_parser(sub)
    from nsmb.sweep import cli as sweep_cli

    sweep_cli.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``nsmb`` console script; returns the exit status."""
    args = _parser().parse_args(argv)
    if args.command in ("replay", "sweep"):
        return args.func(args)
    from nsmb.scenes import all_scenes, get_scene, parse_overrides, run_scene

    if args.command == "problems":
        for name, sc in sorted(all_scenes().items()):
            print(f"{name:24s} {sc.description}")
            print(f"{'':24s}   h={sc.h:g} t_final={sc.t_final:g}; --set "
                  + " ".join(f"{k}={v!r}" for k, v in sc.defaults.items()))
        return 0
    try:
        scene = get_scene(args.problem)
        overrides = parse_overrides(scene, args.set)
        kw = {} if args.scheme is None else {"scheme": args.scheme}
        traj = run_scene(scene, overrides, h=args.h, t_final=args.t_final,
                         solver=args.solver, progress=args.progress, **kw)
    except ValueError as exc:
        print(f"nsmb: error: {exc}", file=sys.stderr)
        return 2
    out = traj.write_dir(args.out)
    if args.plots:
        from nsmb.plots import save_standard_figures

        save_standard_figures(traj, out)
    from nsmb.viz import cli as viz_cli

    rc = viz_cli.after_run(args, out, traj=traj)
    st = traj.stats()
    print(json.dumps({k: st[k] for k in ("steps", "loop_wall_s", "us_per_step",
                                           "unconverged_steps", "n_events")}))
    return rc


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
