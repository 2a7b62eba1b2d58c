"""Thesis §3.4.1, Figs. 3.6–3.7: two 6-DOF arms squeeze a sphere, carry it onto a compliant
surface and press it with 5 N (the cascade impedance controller of §3.3 on a fixed grasp).

Usage::

    python problems/fixed_grasp.py --out results/fixed-grasp [--set h=2e-5 t_final=1 ...]

Any key of ``nsmb problems``' ``fixed-grasp`` entry, plus ``h`` and ``t_final``, may be set;
``--set internal_force_sign=thesis`` runs the literal sign of (3.61), which diverges. Writes the
trajectory, ``visual.json`` (for ``nsmb replay``), ``fig_3_6_motion.png``,
``fig_3_7_forces.png`` and ``summary.json`` (the settling figures compared in
``docs/fixed-grasp.md``). Exit status 1 when the run does not finish.
"""

from __future__ import annotations

import json

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli


def main(argv: list[str] | None = None) -> int:
    """Run the scene through :func:`nsmb.studies.fixed_grasp.scene.run` and print its summary."""
    from nsmb.studies.fixed_grasp.scene import run

    a = _cli.parser(__doc__, "results/fixed-grasp").parse_args(argv)
    summary = run(a.out, **_cli.assignments(a.set))
    print(json.dumps({k: v for k, v in summary.items() if k not in ("params", "lemma35")},
                     indent=1))
    return 0 if summary["status"] == "ok" else 1


if __name__ == "__main__":
    raise SystemExit(main())
