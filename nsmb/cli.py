"""The ``nsmb`` command line: ``nsmb problems [DIR]`` and ``nsmb run PROBLEM --out DIR ...``.

``PROBLEM`` is a registered name (``nsmb problems``) or the path of a scene file, a Python
file defining ``SCENE = Scene(...)`` (recognised by a path separator or the ``.py`` ending,
:func:`nsmb.studies.resolve_scene`); both run through the same code. ``nsmb problems DIR``
lists the scene files of a directory.

``nsmb run`` writes ``DIR/trajectory.npz`` (the arrays of :mod:`nsmb.trajectory`),
``DIR/events.json`` (the event log), ``DIR/stats.json`` (``steps``, ``loop_wall_s``,
``us_per_step`` — the stepping loop only, no start-up — solver statistics and
``stopped_early``) and ``DIR/manifest.json`` (the files of the run, :mod:`nsmb.outdir`).
``DIR`` is checked before the run starts and every file is written atomically.

Exit status: 0 the run finished with every step solved; 2 nothing was run or written (bad
input, unusable ``--out``, a refused run size, a failure while writing: one ``nsmb: error:``
line); 3 the run is saved but steps were flagged (``status != 0``) or it stopped early
(non-finite state, non-SPD mass matrix); 130 / 143 interrupted by SIGINT / SIGTERM (the steps
done are saved, ``stopped_early`` says so; a run stopped before its first step, e.g. while
its kernels compile, saves nothing and leaves ``DIR`` as it was, which the one line says).
A signal that arrives while numba compiles is acted on when that compile returns
(:mod:`nsmb.interrupt`).

Output: a progress line on stderr while the kernels compile and the run simulates (by default
when stderr is a terminal; ``--progress`` forces it, ``--quiet`` silences it), then a summary
on stdout (:mod:`nsmb.summary`: the solver verdict, each contact's states, the files written
with one line each, the page to read). ``--json`` prints one JSON line instead (steps, timing,
flagged-step count, ``stopped_early``, exit status).
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    import argparse

EXIT_OK, EXIT_ERROR, EXIT_FLAGGED = 0, 2, 3


def _parser() -> argparse.ArgumentParser:
    import argparse

    p = argparse.ArgumentParser(
        prog="nsmb",
        description="Nonsmooth multibody simulation (Moreau time-stepping with impacts and "
                    "Coulomb friction).",
        epilog="exit status of `nsmb run`: 0 ok, 2 error (nothing written), 3 saved with "
               "flagged steps or stopped early, 130/143 interrupted (steps done saved)")
    sub = p.add_subparsers(dest="command", required=True)
    pr = sub.add_parser("problems", help="list the runnable problems and their parameters")
    pr.add_argument("path", nargs="?", default=None, metavar="DIR",
                    help="list the scene files (*.py defining SCENE) in DIR instead of the "
                         "built-in problems")
    r = sub.add_parser("run", help="run a problem and write trajectory.npz, events.json, "
                                   "stats.json, manifest.json",
                       epilog="exit status: 0 ok, 2 error (nothing written), 3 saved with "
                              "flagged steps or stopped early, 130/143 interrupted by "
                              "SIGINT/SIGTERM (the steps done are saved)")
    r.add_argument("problem", help="problem name (see `nsmb problems`) or the path of a scene "
                                   "file (a .py file defining SCENE = Scene(...))")
    r.add_argument("--out", required=True,
                   help="output directory: new, empty, or written by an earlier nsmb run "
                        "(whose files are replaced)")
    r.add_argument("--h", type=float, default=None, help="time step (s)")
    r.add_argument("--t-final", type=float, default=None, help="duration (s)")
    r.add_argument("--set", action="extend", nargs="+", default=[], metavar="KEY=VALUE",
                   help="override problem parameters: --set a=1 b=2 (repeatable)")
    r.add_argument("--solver", default=None,
                   help="per-step solver: prox (default), lemke, osqp, osqp-desaxce, "
                        "clarabel (Anitescu CCP: flagged in slip), clarabel-desaxce; "
                        "spatial scenes (fixed-grasp): prox, cholesky (weld-only steps), "
                        "clarabel, clarabel-desaxce")
    r.add_argument("--scheme", default=None, choices=["midpoint", "theta"],
                   help="time-stepping scheme (default: the problem's, normally midpoint)")
    r.add_argument("--record-every", default=None, metavar="N",
                   help="store every N-th state and the last one (default 1: every state), "
                        "for long runs; the solver record (flagged steps, residuals) still "
                        "covers every step, the event log is not detected; problems on the "
                        "generic engine path only (bouncing-ball, block-incline, "
                        "disk-incline, newtons-cradle, scene files with a build function)")
    r.add_argument("--progress", action="store_true",
                   help="show the progress line even when stderr is not a terminal")
    r.add_argument("--quiet", action="store_true",
                   help="no progress line and no summary (errors only)")
    r.add_argument("--json", action="store_true",
                   help="print one machine-readable JSON line instead of the summary")
    r.add_argument("--plots", action="store_true", help="also write PNG figures")
    from nsmb.viz import cli as viz_cli

    viz_cli.add_run_options(r)
    viz_cli.add_parser(sub)
    from nsmb.sweep import cli as sweep_cli

    sweep_cli.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``nsmb`` console script; returns the exit status.

    The signal handlers are installed before anything heavier than the standard library is
    imported (this module imports only ``sys``; numpy, numba and the problem's modules are
    loaded inside), so Ctrl-C while the command is still starting prints one line and exits
    130 like Ctrl-C anywhere else.
    """
    from nsmb import interrupt

    with interrupt.installed():
        try:
            return _main(argv)
        except interrupt.Interrupted as exc:
            print(f"nsmb: interrupted by {exc.name}", file=sys.stderr)
            return exc.exit_status
        except KeyboardInterrupt:
            print("nsmb: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:  # the reader of stdout left (`nsmb problems | head -3`)
            import os

            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no flush error
            return 141  # 128 + SIGPIPE, as a shell reports a command killed by the pipe


def console_main() -> int:
    """The ``nsmb`` console script and ``python -m nsmb``: :func:`main` on ``sys.argv``.

    SIGINT and SIGTERM are ignored from the start of the process, then handled by :func:`main`
    (its handlers restore the ignored state when the command ends), so a signal that arrives
    after the command finished, while the interpreter shuts down, cannot turn a finished run
    into a death by signal (exit -2). In-process callers use :func:`main`, which leaves their
    own handlers as it found them.
    """
    import signal

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    return main()


def _main(argv: list[str] | None) -> int:
    args = _parser().parse_args(argv)
    if args.command in ("replay", "sweep"):
        return args.func(args)
    if args.command == "problems":
        return problems_command(args)
    return run_command(args)


def problems_command(args: argparse.Namespace) -> int:
    """``nsmb problems [DIR]``: the built-in problems, or the scene files of ``DIR`` (a file
    without a scene is skipped with a note on stderr); returns the exit status."""
    from nsmb.studies import problem_listing, scene_file_listing

    if args.path is None:
        listing, notes = problem_listing(), []
    else:
        try:
            listing, notes = scene_file_listing(args.path)
        except ValueError as exc:
            print(f"nsmb: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_ERROR
    for sc in listing:
        print(f"{sc['name']:24s} {sc['description']}")
        print(f"{'':24s}   h={sc['h']:g} t_final={sc['t_final']:g}; --set {sc['set']}")
    for note in notes:
        print(f"nsmb problems: {note}", file=sys.stderr)
    if args.path is not None and not listing:
        print(f"nsmb problems: no scene file in {args.path}", file=sys.stderr)
    return EXIT_OK


def _given_options(args: argparse.Namespace) -> list[str]:
    given = [o for o in ("h", "t_final", "solver", "scheme", "record_every")
             if getattr(args, o) is not None]
    return given + (["progress"] if args.progress else [])


def _record_every(value: str | None) -> int | None:
    """``--record-every`` as an int >= 1 (``None`` when not given)."""
    if value is None:
        return None
    text = value.strip().lstrip("+")
    if not (text.isdigit() and text.isascii() and int(text) >= 1):
        raise ValueError(f"--record-every must be an integer >= 1, got {value!r}")
    return int(text)


def run_command(args: argparse.Namespace) -> int:
    """``nsmb run``: validate, simulate, write the run directory; returns the exit status.

    A problem whose run directory holds figures starts its figure workers first
    (:mod:`nsmb.figpool`): they import matplotlib while this process simulates.
    """
    from nsmb import figpool

    with figpool.started(args.problem in figpool.FIGURE_PROBLEMS):
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from nsmb import interrupt
    from nsmb.outdir import RunDir
    from nsmb.progress import Ticker

    # on a terminal a line within a second: importing the problem, compiling its kernels on a
    # first run, simulating; the engine's progress bar replaces it when its loop starts
    ticker = Ticker(f"{args.problem}: running (a first run compiles first, about a minute)",
                    enabled=args.progress or _terminal(args), delay=0.3)
    run_dir = None
    try:
        with ticker:
            from nsmb.studies import parse_overrides, resolve_scene, run_scene

            every = _record_every(args.record_every)
            scene = resolve_scene(args.problem)
            overrides = parse_overrides(scene, args.set)
            scene.check_options(_given_options(args))
            run_dir = RunDir.open(args.out)
            kw = {} if args.scheme is None else {"scheme": args.scheme}
            if every is not None:
                kw["record_every"] = every
            traj = run_scene(scene, overrides, h=args.h, t_final=args.t_final,
                             solver=args.solver, progress=_show_progress(args, scene),
                             **kw)
    except (ValueError, MemoryError) as exc:
        print(f"nsmb: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_ERROR
    except interrupt.Interrupted as exc:
        # before the stepping loop (importing, compiling, setting up): no step to save
        kept = ""
        if run_dir is not None:
            run_dir.discard()
            if run_dir.old is not None:
                kept = " (it keeps its earlier run)"
        print(f"nsmb: interrupted by {exc.name} before the first step; nothing to save, "
              f"nothing written to {args.out}{kept}", file=sys.stderr)
        return exc.exit_status
    if interrupt.requested() is not None and not traj.metadata.get("stopped_early"):
        traj.metadata["stopped_early"] = interrupt.reason()
    try:
        summary, rc, stats = _write_run(args, run_dir, scene.name, traj, scene.source)
    except interrupt.Interrupted as exc:
        print(f"nsmb: interrupted by {exc.name} while writing {args.out}; the directory keeps "
              f"its earlier contents", file=sys.stderr)
        return exc.exit_status
    except (OSError, ValueError) as exc:
        print(f"nsmb: error: cannot write the results into {args.out}: {_one_line(exc)}; "
              f"the directory keeps its earlier contents", file=sys.stderr)
        return EXIT_ERROR
    stopped, flagged = summary["stopped_early"], summary["unconverged_steps"]
    if stopped:
        print(f"nsmb: run stopped early ({stopped}) after {summary['steps']} steps; the steps "
              f"done are saved in {args.out}", file=sys.stderr)
    if flagged:
        print(f"nsmb: {flagged} of {summary['steps']} steps flagged (status != 0, see "
              f"trajectory.npz 'status')", file=sys.stderr)
    if args.json:
        import json

        print(json.dumps(summary))
    elif not args.quiet:
        from nsmb.outdir import read_manifest
        from nsmb.summary import run_summary

        manifest = read_manifest(run_dir.path) or {}
        # a scene file is named by its path, so the summary points to docs/own-system.md
        name = scene.source["path"] if scene.source is not None else scene.name
        print(run_summary(name, str(args.out), traj, stats,
                          [*manifest.get("files", {}), "manifest.json"], stopped))
    return rc


def _terminal(args: argparse.Namespace) -> bool:
    """A progress line by default: stderr is a terminal and neither --quiet nor --json."""
    return not (args.quiet or args.json) and sys.stderr.isatty()


def _show_progress(args: argparse.Namespace, scene) -> bool:
    """``--progress``, or by default a terminal on stderr, for scenes that report progress."""
    if args.progress:
        return True
    return "progress" in scene.uses() and _terminal(args)


def _write_run(args: argparse.Namespace, run_dir, problem: str, traj, source=None
               ) -> tuple[dict, int, dict]:
    """Stage every file of the run, commit it; returns the summary line, the exit status and
    the run's statistics (``stats.json``). ``source`` (a scene file's path and sha256) goes
    into the manifest as ``scene_file``."""
    from nsmb import interrupt
    from nsmb.outdir import strict_json
    from nsmb.viz import cli as viz_cli

    st = traj.stats()
    stopped = traj.metadata.get("stopped_early") or None
    flagged = int(st.get("unconverged_steps") or 0)  # None: the scene flags no steps
    rc = interrupt.exit_status() or (EXIT_FLAGGED if (flagged or stopped) else EXIT_OK)
    with run_dir.staging() as stage:
        traj.write_dir(stage)
        if args.plots:
            from nsmb.plots import save_standard_figures

            save_standard_figures(traj, stage)
        html = getattr(args, "html", None)
        if html:  # a replay file inside the run directory is staged with the rest
            from pathlib import Path

            target = Path(html).resolve()
            root = run_dir.path.resolve()
            if target.is_relative_to(root):
                args.html = str(stage / target.relative_to(root))
                Path(args.html).parent.mkdir(parents=True, exist_ok=True)
        viz_rc = viz_cli.after_run(args, stage, traj=traj)
        if rc == EXIT_OK:
            rc = viz_rc
        info = {"command": "run", "problem": problem, "complete": not stopped,
                "stopped_early": stopped, "flagged_steps": flagged, "exit_status": rc}
        if source is not None:
            info["scene_file"] = dict(source)
        run_dir.commit(stage, info)
    keys = ("steps", "loop_wall_s", "us_per_step", "unconverged_steps", "n_events")
    summary = strict_json({k: st.get(k) for k in keys})
    summary.update(stopped_early=stopped, exit_status=rc)
    return summary, rc, st


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
