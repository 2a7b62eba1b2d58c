"""``nsmb replay``: replay a saved run as offline HTML, a live meshcat view, or a GIF/MP4.

Wiring: the engine's CLI calls :func:`add_parser` with its subparsers (one
line), and its ``run`` command calls :func:`add_run_options` / :func:`after_run`
for ``nsmb run ... --html``. ``python -m nsmb.viz.cli replay ...`` works on its own.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _positive_float(name):
    def conv(s: str) -> float:
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {s!r}") from None
        if not v > 0:
            raise argparse.ArgumentTypeError(f"{name} must be > 0, got {s!r}")
        return v

    return conv


def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``replay`` arguments (shared by the subcommand and the standalone entry)."""
    p.add_argument("path", help="run directory (from `nsmb run --out DIR`) or its trajectory.npz")
    p.add_argument("--html", metavar="OUT", help="write one self-contained offline HTML file "
                   "(default when no other output is asked for: DIR/replay.html)")
    p.add_argument("--gif", metavar="OUT", help="write a matplotlib animation of a planar "
                   "scene (.gif via pillow; .mp4 when ffmpeg is available)")
    p.add_argument("--live", action="store_true",
                   help="serve the replay with meshcat on 127.0.0.1 until Ctrl-C")
    p.add_argument("--live-seconds", type=_positive_float("--live-seconds"), default=None,
                   metavar="S", help="with --live: stop the server after S seconds")
    p.add_argument("--fps", type=_positive_float("--fps"), default=30.0,
                   help="playback frames per second (default 30)")
    p.add_argument("--speed", type=_positive_float("--speed"), default=None,
                   help="simulated seconds per playback second (default 1, or the scene's "
                        "suggestion for long studies; 0.1 = slow motion)")
    p.add_argument("--t-start", type=float, default=None, help="first simulated time shown")
    p.add_argument("--t-end", type=float, default=None, help="last simulated time shown")
    p.add_argument("--force-scale", type=_positive_float("--force-scale"), default=None,
                   metavar="M_PER_N", help="force-arrow length per newton (default: auto)")
    p.add_argument("--no-normals", action="store_true", help="leave out contact normals")
    p.add_argument("--no-forces", action="store_true", help="leave out contact-force arrows")
    p.add_argument("--no-events", action="store_true", help="leave out stick/slip/impact marks")
    p.set_defaults(func=run_replay)
    return p


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``replay`` on the engine CLI's ``subparsers``."""
    p = subparsers.add_parser("replay", help="replay a saved run (HTML, live meshcat, GIF)",
                              description=__doc__.splitlines()[0])
    return add_arguments(p)


def replay(path, *, html=None, gif=None, live=False, live_seconds=None, fps=30.0, speed=None,
           t_start=None, t_end=None, force_scale=None, normals=True, forces=True, events=True,
           scene=None, out=None) -> dict:
    """Library form of ``nsmb replay``; returns what was written (paths, frames, sizes)."""
    from nsmb.outdir import record_in_manifest, write_text
    from nsmb.viz.frames import sample
    from nsmb.viz.group import is_group, load_group
    from nsmb.viz.replay_data import ReplayData, load_replay
    from nsmb.viz.resolve import resolve_scene

    out = out or sys.stdout
    for opt, target in (("--html", html), ("--gif", gif)):
        if target is not None and not Path(target).resolve().parent.is_dir():
            raise ValueError(f"{opt} {target}: directory {Path(target).parent} does not exist")
    if scene is None and not isinstance(path, ReplayData) and is_group(path):
        data, vscene, message = load_group(path)  # sub-runs: list them, replay the overlay
        print(f"nsmb replay: {message}", file=out)
    else:
        data = path if isinstance(path, ReplayData) else load_replay(path)
        vscene = scene or resolve_scene(data)
    if speed is None:
        speed = vscene.playback_speed or 1.0
    frames = sample(data, fps, speed, t_start=t_start, t_end=t_end)
    result = {"n_frames": frames.n_frames}
    if html is None and gif is None and not live:
        html = Path(data.source) / "replay.html"
    if html is not None or live:
        from nsmb.viz.meshcat_html import ReplayOptions, build_replay, render_html, serve_live

        opts = ReplayOptions(force_scale=force_scale, show_normals=normals, show_forces=forces,
                             show_events=events)
        built = build_replay(vscene, data, frames, opts)
        if html is not None:
            write_text(html, render_html(built, vscene, data, frames))
            if data.source is not None:
                record_in_manifest(data.source, html)
            size = Path(html).stat().st_size
            result.update(html=str(html), html_bytes=size)
            print(f"nsmb replay: wrote {html} ({size / 1e6:.2f} MB, {frames.n_frames} frames, "
                  f"{frames.fps:g} fps, speed {frames.speed:g})", file=out)
        if live:
            result["server_pid"] = serve_live(built, live_seconds, out=out)
    if gif is not None:
        from nsmb.outdir import atomic_path
        from nsmb.viz.animate2d import write_animation

        with atomic_path(gif) as tmp:
            n = write_animation(tmp, vscene, data, frames, force_scale=force_scale)
        if data.source is not None:
            record_in_manifest(data.source, gif)
        result.update(gif=str(gif), gif_frames=n)
        print(f"nsmb replay: wrote {gif} ({n} frames)", file=out)
    return result


def run_replay(args: argparse.Namespace) -> int:
    """Entry for the parsed ``replay`` subcommand; returns the exit code."""
    from nsmb.viz.meshcat_html import MeshcatMissing

    try:
        replay(args.path, html=args.html, gif=args.gif, live=args.live,
               live_seconds=args.live_seconds, fps=args.fps, speed=args.speed,
               t_start=args.t_start, t_end=args.t_end, force_scale=args.force_scale,
               normals=not args.no_normals, forces=not args.no_forces,
               events=not args.no_events)
    except MeshcatMissing as exc:
        print(f"nsmb replay: {exc}", file=sys.stderr)
        return 3
    except (ValueError, OSError) as exc:
        print(f"nsmb replay: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    return 0


# ------------------------------------------------------------------ `nsmb run ... --html`
def add_run_options(run_parser: argparse.ArgumentParser) -> None:
    """Add ``--html [OUT]`` to the engine's ``run`` subcommand."""
    run_parser.add_argument("--html", nargs="?", const="", default=None, metavar="OUT",
                            help="also write the replay as offline HTML "
                                 "(default OUT: DIR/replay.html next to the trajectory)")


def after_run(args: argparse.Namespace, out_dir, scene=None, traj=None) -> int:
    """Called by ``nsmb run`` after the trajectory is saved in ``out_dir``; 0 on success.

    With ``--html`` the replay is written from the saved directory (its ``visual.json``,
    written by :meth:`nsmb.trajectory.Trajectory.write_dir`); a run that cannot be replayed
    reports why and returns 2 (the run itself is kept).
    """
    out_dir = Path(out_dir)
    if getattr(args, "html", None) is None:
        return 0
    from nsmb.viz.meshcat_html import MeshcatMissing

    html = out_dir / "replay.html" if args.html == "" else Path(args.html)
    try:
        replay(out_dir, html=html, scene=scene)
    except MeshcatMissing as exc:
        print(f"nsmb run --html: {exc}", file=sys.stderr)
        return 3
    except ValueError as exc:
        print(f"nsmb run --html: cannot replay this run: {exc}", file=sys.stderr)
        return 2
    return 0


def main(argv: list[str] | None = None) -> int:
    """Standalone entry: ``python -m nsmb.viz.cli replay PATH ...``."""
    parser = argparse.ArgumentParser(prog="nsmb")
    sub = parser.add_subparsers(dest="command", required=True)
    add_parser(sub)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
