"""Grasp algebra shared by the cooperative controllers and simulators (thesis §3.1–§3.2).

* :mod:`nsmb.grasp.so3` — skew matrix, angle/axis errors (3.44), (3.62), ZYX Euler maps
  (3.113)–(3.117);
* :mod:`nsmb.grasp.kinematics` — grasp Jacobians (3.7), the grasp matrix and the
  internal/external wrench decomposition (3.15)–(3.16);
* :mod:`nsmb.grasp.arm` — what a controller or simulator needs from an arm (:class:`ArmModel`,
  :class:`ArmEval`, (3.1)–(3.5)).

This layer imports only numpy: the controllers (:mod:`nsmb.control`) and the studies
(:mod:`nsmb.studies.fixed_grasp`) both build on it, so neither imports the other's internals.
"""
