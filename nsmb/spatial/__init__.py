"""Spatial multibody time stepping in generalized coordinates (thesis (3.1)–(3.11), (3.39)–(3.41)).

* :mod:`nsmb.spatial.model` — frozen, picklable :class:`SpatialModel` (serial chains, free
  bodies with quaternions, welds, Kelvin–Voigt and frictional sphere–plane contacts) and the
  mutable :class:`SpatialState`;
* :mod:`nsmb.spatial.shapes` — boxes and capsules as the point contacts of their corners
  and end spheres (:func:`plane_contacts`: multi-point patches on a plane);
* :mod:`nsmb.spatial.kinematics` — compiled frames, Jacobians, ``M``, ``h`` (numba);
* :mod:`nsmb.spatial.step` — the kernels of the midpoint Moreau step the engine's loop
  (:func:`nsmb.engine.run_steps`) runs for this family: welds and active contacts in one
  ``contact.ContactProblem`` (dim 3, bilateral rows first), solved by
  :func:`contact.kernels.prox_spatial`;
* :mod:`nsmb.spatial.simulate` — :func:`simulate` (validation, controller hook, solver choice).
"""

from nsmb.spatial.model import (
    Frame,
    FreeBody,
    KelvinVoigtContact,
    PointContact,
    SpatialModel,
    SpatialState,
    SphereContact,
    Weld,
)
from nsmb.spatial.shapes import (
    Box,
    Capsule,
    ConvexHull,
    Sphere,
    chain_plane_contacts,
    collision_shapes,
    plane_contacts,
)
from nsmb.spatial.simulate import (
    SPATIAL_SOLVERS,
    SpatialResult,
    StopSimulation,
    check_solver,
    simulate,
)

__all__ = [
    "SPATIAL_SOLVERS",
    "Box",
    "Capsule",
    "ConvexHull",
    "Frame",
    "FreeBody",
    "KelvinVoigtContact",
    "PointContact",
    "SpatialModel",
    "SpatialResult",
    "SpatialState",
    "Sphere",
    "SphereContact",
    "StopSimulation",
    "Weld",
    "chain_plane_contacts",
    "check_solver",
    "collision_shapes",
    "plane_contacts",
    "simulate",
]
