"""Thesis §2.7 study 2 and Table 2.1: the Puma 560 tracks a sinusoidal force reference in
contact with a compliant wall, under finite-time (FT-HIC) or linear hybrid impedance control.

Usage::

    python problems/ft_impedance_tracking.py --out results/tr-ft-u \\
        --set controller=finite-time uncertainty=0.5

The keys are those of ``nsmb problems``' ``ft-impedance-tracking`` entry. Writes the figures
and ``metrics.md`` (this run's row of Table 2.1) and prints the metrics;
``problems/ft_impedance_table.py`` builds the whole table over a seed ensemble.
"""

from __future__ import annotations

try:
    from problems import _ft_impedance
except ModuleNotFoundError:
    import _ft_impedance

if __name__ == "__main__":
    raise SystemExit(_ft_impedance.main("ft-impedance-tracking", __doc__))
