"""The body of ``problems/ft_impedance_setpoint.py`` and ``ft_impedance_tracking.py``: one run
of :func:`nsmb.studies.ft_impedance.study.run_scene` with the ``--set`` assignments."""

from __future__ import annotations

import sys
from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli


def main(scene: str, doc: str, argv: list[str] | None = None) -> int:
    """Run ``scene`` into ``--out``, print ``metrics.md``; exit status 2 on a bad setting."""
    from nsmb.studies.ft_impedance.study import run_scene

    a = _cli.parser(doc, f"results/{scene}").parse_args(argv)
    try:
        m = run_scene(scene, a.out, _cli.assignments(a.set))
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print((Path(a.out) / "metrics.md").read_text())
    print(f"max |tau| {m['max_tau']:.4g} Nm; outputs in {a.out}")
    return 0
