"""Thesis §4.5, Figs. 4.13–4.25: IMPACT on the identified robot axes, compared with the
scattering-based bilateral controller.

Usage::

    python problems/teleop_robots.py --out results/teleop-robots [--set part=experiment ...]

The keys are those of ``nsmb problems``' ``teleop-robots`` entry (``part=all`` runs every
figure). Writes one PNG per figure and ``summary.json``.
"""

from __future__ import annotations

try:  # imported as problems.NAME or run as a script (problems/ on sys.path)
    from problems import _teleop
except ModuleNotFoundError:
    import _teleop

if __name__ == "__main__":
    from nsmb.studies.teleop import robots as teleop_robots

    raise SystemExit(_teleop.main(teleop_robots, __doc__))
