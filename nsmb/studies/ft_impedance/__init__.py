"""Thesis §2.7: a Puma 560 under finite-time hybrid impedance control against a compliant wall
(``ft-impedance-setpoint``, ``ft-impedance-tracking``): the Python, compiled and spatial loops,
Table 2.1 metrics, robustness."""
