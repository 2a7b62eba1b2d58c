"""The body of the teleoperation studies ``problems/teleop_delay.py`` and ``teleop_robots.py``:
the scene's ``run(params)`` with the ``--set`` assignments, its figures and ``summary.json``
written to ``--out``."""

from __future__ import annotations

from types import ModuleType

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli


def main(scene: ModuleType, doc: str, argv: list[str] | None = None) -> int:
    """Run ``scene.run`` on ``scene.DEFAULTS`` overridden by ``--set``; print the written paths."""
    from nsmb.teleop.problem import parse_sets, write_outputs

    a = _cli.parser(doc, f"results/{scene.NAME}").parse_args(argv)
    try:
        params = parse_sets(a.set, scene.DEFAULTS)
    except ValueError as exc:
        raise SystemExit(f"error: {exc}") from None
    res = scene.run(params)
    for path in write_outputs(a.out, res.figures, res.summary):
        print(path)
    return 0
