"""The end-of-run summary of ``nsmb run``: what was written, what the run shows, where to read.

:func:`run_summary` turns a finished run (its :class:`~nsmb.trajectory.Trajectory` and the
files of its manifest) into a few lines for a person: the verdict on the solver (every step
solved, or how many flagged and why the run stopped), the contact states of each contact in
the words of :mod:`nsmb.events` (closed throughout, micro-releases, openings, sliding steps,
impacts), the verdict of the scene's own checks (:func:`scene_checks`: for the non-fixed grasp,
whether the contact laws hold at every step and the grasp held), each file with one line on
what it holds, and the documentation page of the problem. ``nsmb run --json`` prints the
machine-readable line instead.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

#: One line per output file (exact name, or a suffix such as ``.png``).
FILE_NOTES: dict[str, str] = {
    "trajectory.npz": "states q, u and every step's impulses, gaps, velocities, solver record",
    "events.json": "contact events: close, open, micro-release, stick/slip, impact",
    "stats.json": "solver statistics and timing (strict JSON)",
    "manifest.json": "the files of this run",
    "grasp_report.json": "per-step checks of the Signorini and Coulomb laws, contact states",
    "visual.json": "the scene's geometry for `nsmb replay`",
    "contact_steps.npz": "the surface contact's per-step impulses, gap and residual",
    "summary.json": "the study's figures",
    "scene.json": "the scene's geometry and parameters",
    "signals.npz": "controller and force signals for the replay",
    "config.json": "the run's configuration",
    "ft_impedance.npz": "controller-side arrays (references, errors, forces, torques)",
    "robustness.json": "robustness quantities of the controller",
    "robustness.npz": "robustness quantities of the controller (arrays)",
    "compare_table.md": "fixed vs non-fixed grasp, one row per step amplitude",
    "compare_table.csv": "fixed vs non-fixed grasp, one row per step amplitude",
    "compare_summary.json": "the first amplitude at which each symptom appears",
    "teleop_runs.npz": "master/slave signals of every run",
    "whiteboard_log.npz": "controller log of the whiteboard run, one row per sample",
    "joints.png": "reference and actual joint angles θ11, θ12, θ31, θ32 (Fig. 3.8 / F.1)",
    "object.png": "object position x, y and orientation φ (Fig. 3.9 / F.2)",
    "contact_velocities.png": "normal and tangential contact velocities (Fig. 3.10 / F.3)",
    "contact_velocities_zoom.png": "the contact velocities around the bounces (Fig. F.5)",
    "contact_impulses.png": "contact impulses with the friction bounds ±μΛ_N (Fig. 3.11 / F.4)",
    "coordinates.png": "every coordinate and velocity against time, with units (--plots)",
    "contacts.png": "gap, velocities and impulses of every contact (--plots)",
    "solver.png": "iterations and residual of every step, flagged steps marked (--plots)",
    "energy.png": "kinetic, potential and total energy (--plots)",
    "fig_3_6_motion.png": "object orientation and position, commanded and errors (Fig. 3.6)",
    "fig_3_7_forces.png": "internal and external forces, commanded and errors (Fig. 3.7)",
    "fig_compare_grasps.png": "fixed vs non-fixed grasp over the step amplitude",
    ".html": "offline replay: open it in a browser",
    ".gif": "replay animation",
    ".mp4": "replay animation",
    ".png": "figure",
    ".csv": "table",
    ".md": "table",
}

#: The documentation page of each problem (by name prefix), relative to the repository.
DOCS_PAGES: dict[str, str] = {
    "nonfixed-grasp": "docs/nonfixed-grasp.md",
    "compare-grasps": "docs/compare-grasps.md",
    "fixed-grasp": "docs/fixed-grasp.md",
    "ft-impedance": "docs/ft-impedance.md",
    "teleop": "docs/teleop.md",
    "rrr-whiteboard": "docs/rrr-whiteboard.md",
    "disk-pile": "docs/sweeps.md",
    "bouncing-ball": "docs/engine.md",
    "block-incline": "docs/engine.md",
    "disk-incline": "docs/engine.md",
    "newtons-cradle": "docs/engine.md",
}

#: Above this many contacts the summary counts contacts instead of listing them.
MAX_LISTED_CONTACTS = 6


def file_note(name: str) -> str:
    """The one-line description of output file ``name`` ('' if unknown)."""
    base = name.rsplit("/", 1)[-1]
    if base in FILE_NOTES:
        return FILE_NOTES[base]
    for suffix, note in FILE_NOTES.items():
        if suffix.startswith(".") and base.endswith(suffix):
            return note
    return ""


def docs_page(problem: str) -> str:
    """The page that documents ``problem``: a scene file (a path) is documented by
    ``docs/own-system.md``, a built-in problem by its study's page (``docs/index.md`` if none
    is known)."""
    if problem.endswith(".py") or "/" in problem or "\\" in problem:
        return "docs/own-system.md"
    for prefix, page in DOCS_PAGES.items():
        if problem.startswith(prefix):
            return page
    return "docs/index.md"


def solver_verdict(stats: dict[str, Any], stopped: str | None) -> str:
    """One line on the per-step solves: all solved, or the flagged count and the stop."""
    steps = stats.get("steps")
    flagged = stats.get("unconverged_steps")
    res = stats.get("max_residual")
    parts = []
    if flagged is None:
        parts.append(f"{steps} steps (no per-step contact problem to verify)")
    elif flagged == 0:
        parts.append(f"{steps} steps, every step solved"
                     + (f" (max residual {res:.2g})" if isinstance(res, float) else ""))
    else:
        parts.append(f"{steps} steps, {flagged} FLAGGED (status != 0 in trajectory.npz)"
                     + (f", max residual {res:.2g}" if isinstance(res, float) else ""))
    if stopped:
        parts.append(f"STOPPED EARLY: {stopped}")
    return "; ".join(parts)


def contact_verdicts(traj: Any) -> list[str]:
    """One line per contact (or a count for many contacts) in the states of
    :mod:`nsmb.events`, from the run's event log and per-step impulses."""
    from nsmb.events import OPEN, RELEASE_MARGIN, SLIP, contact_modes, slip_speed

    ln = getattr(traj, "lambda_n", None)
    if ln is None or ln.ndim != 2 or ln.shape[1] == 0 or ln.shape[0] == 0:
        return []
    nc = ln.shape[1]
    gap_tol = traj.metadata.get("gap_tol")
    release = None if gap_tol is None else float(gap_tol) + RELEASE_MARGIN
    modes = contact_modes(ln, slip_speed(traj.gamma_t, nc), traj.gap, release_gap=release)
    labels = list(traj.contact_labels) or [str(c) for c in range(nc)]
    impacts = _count_events(traj.events, "impact", nc)
    if nc > MAX_LISTED_CONTACTS:
        ever = int(np.count_nonzero((modes.mode != OPEN).any(axis=0)))
        return [f"{nc} contact pairs, {ever} ever closed; {int(impacts.sum())} impacts, "
                f"{len(modes.micro_releases)} micro-releases"]
    lines = []
    for c in range(nc):
        m = modes.mode[:, c]
        closed = m != OPEN
        n_micro = sum(1 for r in modes.micro_releases if r[0] == c)
        if not closed.any():
            state = "never closed"
        elif closed.all():
            state = "closed throughout"
        else:
            opens = modes.openings(c)
            state = (f"opened {opens} time{'s' if opens != 1 else ''}" if opens
                     else "closed after the start")
        extra = []
        if n_micro:
            extra.append(f"{n_micro} micro-release{'s' if n_micro != 1 else ''}")
        n_slip = int(np.count_nonzero(m == SLIP))
        if n_slip:
            extra.append(f"{n_slip} sliding steps")
        if impacts[c]:
            extra.append(f"{int(impacts[c])} impacts")
        lines.append(f"{labels[c]}: {state}" + (f" ({', '.join(extra)})" if extra else ""))
    return lines


def scene_checks(out: str | Path, files: Iterable[str]) -> list[str]:
    """The verdict of the scene's own checks, read from its report in ``out``.

    For a run with ``grasp_report.json`` (the non-fixed grasp): whether every ``*_viol``
    bound of ``acceptance`` holds (the contact laws at every step, docs/outputs.md) and
    whether every contact was maintained (closed in every step, micro-releases merged).
    Returns no line for a run without a report or with an unreadable one.
    """
    if "grasp_report.json" not in set(files):
        return []
    try:
        rep = json.loads((Path(out) / "grasp_report.json").read_text())
        acc, per = rep["acceptance"], rep["per_contact"]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    bad = sorted(k for k, v in acc.items()
                 if k.endswith("_viol") and isinstance(v, int | float) and v > 0)
    res = acc.get("residual_max")
    law = ("contact laws hold at every step"
           + (f" (recomputed residual <= {res:.2g})" if isinstance(res, float) else "")
           if not bad else f"contact laws VIOLATED: {', '.join(bad)} > 0")
    lost = [label for label, c in per.items() if not c.get("maintained")]
    grasp = ("grasp held: every contact maintained" if not lost
             else f"grasp lost: {', '.join(lost)} opened")
    return [f"checks: {law}", f"{grasp} (grasp_report.json)"]


def _count_events(events: Iterable[dict], kind: str, nc: int) -> np.ndarray:
    out = np.zeros(nc, dtype=np.int64)
    for e in events:
        c = e.get("contact")
        if e.get("type") == kind and isinstance(c, int) and 0 <= c < nc:
            out[c] += 1
    return out


def run_summary(problem: str, out: str, traj: Any, stats: dict[str, Any],
                files: Iterable[str], stopped: str | None) -> str:
    """The end-of-run text of ``nsmb run``."""
    lines = [f"nsmb: {problem} -> {out}", "  " + solver_verdict(stats, stopped)]
    note = getattr(traj, "metadata", {}).get("solver_note")
    if note:  # the scene's own word on how its steps were solved (e.g. a sweep budget)
        lines.append(f"  {note}")
    wall, us = stats.get("loop_wall_s"), stats.get("us_per_step")
    comp = stats.get("compile_s")
    if isinstance(wall, float):
        t = f"  loop {wall:.3g} s" + (f" ({us:.3g} us/step)" if isinstance(us, float) else "")
        if isinstance(comp, float):
            t += f", kernels ready in {comp:.3g} s"
        lines.append(t)
    every = int((getattr(traj, "metadata", None) or {}).get("record_every") or 1)
    verdicts = contact_verdicts(traj) if every == 1 else [
        f"not classified: the contact arrays of one step in {every} are stored "
        f"(--record-every {every}); the event log is empty"]
    if every > 1:
        lines.append(f"  stored: one state in {every} and the last one")
    if verdicts:
        lines.append("  contacts:")
        lines += [f"    {v}" for v in verdicts]
    files = list(files)
    lines += [f"  {v}" for v in scene_checks(out, files)]
    names = sorted(files)
    if names:
        lines.append("  files:")
        width = min(max(len(n) for n in names), 28)
        for n in names:
            note = file_note(n)
            lines.append(f"    {n:<{width}}  {note}".rstrip())
    lines.append(f"  read: {docs_page(problem)} (every output file: docs/outputs.md)")
    return "\n".join(lines)
