"""Thesis §2.7 study 1 and App. B.1: the Puma 560 approaches a compliant wall, makes contact and
holds a −10 N force set-point, under finite-time (FT-HIC) or linear hybrid impedance control.

Usage::

    python problems/ft_impedance_setpoint.py --out results/sp-ft --set controller=finite-time
    python problems/ft_impedance_setpoint.py --out results/sp-lin-u \\
        --set controller=linear uncertainty=0.5 seed=0

The keys are those of ``nsmb problems``' ``ft-impedance-setpoint`` entry. Writes the figures
and ``metrics.md`` (the Table 2.1 metrics of the run) and prints the metrics.
"""

from __future__ import annotations

try:
    from problems import _ft_impedance
except ModuleNotFoundError:
    import _ft_impedance

if __name__ == "__main__":
    raise SystemExit(_ft_impedance.main("ft-impedance-setpoint", __doc__))
