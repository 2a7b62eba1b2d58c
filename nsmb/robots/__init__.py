"""Robot models: planar revolute chains and spatial serial chains (thesis (2.32), (3.1)–(3.5))."""

from nsmb.robots.friction import JointFriction
from nsmb.robots.models import coop_arm, coop_arm_pair, puma560
from nsmb.robots.planar import PlanarChain, planar_rr
from nsmb.robots.serial import SerialChain

__all__ = ["JointFriction", "PlanarChain", "SerialChain", "coop_arm", "coop_arm_pair", "planar_rr",
           "puma560"]
