"""Robot models: planar revolute chains and spatial serial chains (thesis (2.32), (3.1)–(3.5)).

* :mod:`nsmb.robots.planar` — n-link planar chains (numba kernels, :class:`PlanarChain`,
  :func:`planar_rr`), the arms of the non-fixed grasp.
* :mod:`nsmb.robots.serial` / :mod:`nsmb.robots.dynamics` — serial chains of revolute and
  prismatic joints given by DH parameters or joint placements (:class:`SerialChain`) and
  the textbook algorithms as free functions (:func:`fk`, :func:`jacobian`,
  :func:`jdot_qdot`, :func:`rnea`, :func:`crba`, :func:`forward_dynamics`,
  :func:`operational_space_inertia`, ...); compiled kernels in :mod:`nsmb.robots.kernels`.
* :mod:`nsmb.robots.models` — :func:`puma560` and the fixed-grasp pair :func:`coop_arm_pair`.
* :mod:`nsmb.robots.urdf` — :func:`load_urdf`: the serial chain between two links of a URDF
  file (joint placements, merged inertias, limits, collision primitives).
"""

from nsmb.robots.dynamics import (
    bias,
    coriolis,
    crba,
    ee_pose,
    fk,
    forward_dynamics,
    friction_torque,
    gravity_torque,
    jacobian,
    jdot_qdot,
    kinetic_energy,
    mass_bias,
    operational_space_inertia,
    potential_energy,
    rnea,
)
from nsmb.robots.friction import JointFriction
from nsmb.robots.models import coop_arm, coop_arm_pair, perturb, puma560
from nsmb.robots.planar import PlanarChain, planar_rr
from nsmb.robots.serial import SerialChain
from nsmb.robots.urdf import CollisionShape, load_urdf

__all__ = [
    "CollisionShape",
    "JointFriction",
    "PlanarChain",
    "SerialChain",
    "bias",
    "coop_arm",
    "coop_arm_pair",
    "coriolis",
    "crba",
    "ee_pose",
    "fk",
    "forward_dynamics",
    "friction_torque",
    "gravity_torque",
    "jacobian",
    "jdot_qdot",
    "kinetic_energy",
    "load_urdf",
    "mass_bias",
    "operational_space_inertia",
    "perturb",
    "planar_rr",
    "potential_energy",
    "puma560",
    "rnea",
]
