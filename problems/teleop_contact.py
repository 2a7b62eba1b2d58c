"""Thesis ch. 4 beyond its figures: the force wind-up of IMPACT when the teleoperated slave
pushes a wall, and the estimator freeze and saturation options that bound it.

Runs the ``teleop-contact`` scene (engine-simulated RR arm, delayed channel) for plain PERR,
IMPACT, IMPACT with estimator freeze and IMPACT with saturation, on a rigid and on a
Kelvin–Voigt wall, and writes ``windup_rigid.png``, ``windup_compliant.png`` and
``summary.json`` (the figures of ``docs/teleop.md``).

Usage::

    python problems/teleop_contact.py --out results/teleop-contact [--set t_final=30 Td=0.25]

``t_final`` (default 30 s) and ``h`` (5e-4 s) set the horizon and the step; the other keys are
those of ``nsmb problems``' ``teleop-contact`` entry.
"""

from __future__ import annotations

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

VARIANTS = {
    "plain PERR": dict(mode="plain"),
    "IMPACT": {},
    "IMPACT + freeze (0.2 N)": dict(freeze_force=0.2),
    "IMPACT + |d̂| ≤ 0.01 m": dict(dhat_max=0.01),
}


def main(argv: list[str] | None = None) -> int:
    """Every variant on both surfaces; prints the written paths."""
    from nsmb.studies.teleop import contact as tc
    from nsmb.teleop.plots import contact_figure
    from nsmb.teleop.problem import parse_sets, write_outputs

    a = _cli.parser(__doc__, "results/teleop-contact").parse_args(argv)
    sets = _cli.assignments(a.set)
    h, t_final = float(sets.pop("h", 5e-4)), float(sets.pop("t_final", 30.0))
    try:
        base = parse_sets([f"{k}={v}" for k, v in sets.items()], tc.DEFAULTS)
    except ValueError as exc:
        raise SystemExit(f"error: {exc}") from None
    figures, summary = {}, {}
    for surface in ("rigid", "compliant"):
        logs = {}
        for label, kw in VARIANTS.items():
            p = dict(base, surface=surface, **kw)
            tr = tc.run(p, h=h, t_final=t_final)
            logs[label] = {k[4:]: v for k, v in tr.signals.items()}
            summary[f"{surface} / {label}"] = tr.summary
        figures[f"windup_{surface}"] = contact_figure(
            logs, base["gap0"], f"{surface} wall, Td={base['Td']} s: force wind-up and its bounds")
    for path in write_outputs(a.out, figures, summary):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
