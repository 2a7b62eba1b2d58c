"""Thesis §3.4.2, Figs. 3.8–3.11 (scenario S1) and App. F, Figs. F.1–F.5 (S2): two RR arms hold
a disk through frictional unilateral contacts.

Usage::

    python problems/nonfixed_grasp.py --out results/nonfixed-grasp [--set mu=0.5 step=0.1 ...]

Runs ``nsmb run nonfixed-grasp`` (S1) and ``nsmb run nonfixed-grasp-impact`` (S2) with the same
``--set`` assignments into ``OUT/S1`` and ``OUT/S2``: ``trajectory.npz``, ``events.json``,
``stats.json``, ``grasp_report.json`` (acceptance checks, event counts, impact energies) and the
thesis-style figures. ``--set scenario=S1`` (or ``S2``) runs one of them; ``h`` and
``t_final`` set the step and the horizon; the other keys are listed by ``nsmb problems``.
"""

from __future__ import annotations

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

PROBLEMS = {"S1": "nonfixed-grasp", "S2": "nonfixed-grasp-impact"}


def main(argv: list[str] | None = None) -> int:
    """One ``nsmb run`` per scenario; returns the first non-zero exit status."""
    from nsmb.cli import main as nsmb

    a = _cli.parser(__doc__, "results/nonfixed-grasp").parse_args(argv)
    sets = _cli.assignments(a.set)
    scenarios = [sets.pop("scenario")] if "scenario" in sets else list(PROBLEMS)
    step = [arg for k in ("h", "t_final") if k in sets
            for arg in (f"--{k.replace('_', '-')}", sets.pop(k))]
    for sc in scenarios:
        if sc not in PROBLEMS:
            raise SystemExit(f"unknown scenario {sc!r}; known: {', '.join(PROBLEMS)}")
        args = ["run", PROBLEMS[sc], "--out", f"{a.out}/{sc}", *step]
        rc = nsmb(args + [arg for k, v in sets.items() for arg in ("--set", f"{k}={v}")])
        if rc:
            return rc
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
