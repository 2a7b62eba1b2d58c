"""Robot models: planar revolute chains and spatial serial chains (thesis (2.32), (3.1)–(3.5))."""

from nsmb.robots.friction import JointFriction
from nsmb.robots.planar import PlanarChain, planar_rr

__all__ = ["JointFriction", "PlanarChain", "planar_rr"]
