"""Thesis §3.4.2: two planar arms hold a disk by friction (``nonfixed-grasp``,
``nonfixed-grasp-impact``): model and parameters, kinematics, controller, checks, figures,
solver fixtures."""
