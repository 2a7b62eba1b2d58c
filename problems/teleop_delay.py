"""Thesis §4.4, Figs. 4.8–4.11 and Table 4.1: IMPACT time-delay compensation against parabolic
and sinusoidal output disturbances, and its robustness margins.

Usage::

    python problems/teleop_delay.py --out results/teleop-delay [--set Td=1.0 eps=0.25 ...]

The keys are those of ``nsmb problems``' ``teleop-delay`` entry (``case=all`` runs every
figure). Writes one PNG per figure and ``summary.json``.
"""

from __future__ import annotations

try:  # imported as problems.NAME or run as a script (problems/ on sys.path)
    from problems import _teleop
except ModuleNotFoundError:
    import _teleop

if __name__ == "__main__":
    from nsmb.studies.teleop import delay as teleop_delay

    raise SystemExit(_teleop.main(teleop_delay, __doc__))
