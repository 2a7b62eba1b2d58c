"""Thesis §3.4.1: two 6-DOF arms weld-grasp a sphere against a Kelvin–Voigt surface
(``fixed-grasp``): the arms, object and task, the closed chain on the spatial engine, figures
and replay files."""
