"""Shapes on frames, as the point contacts of the spatial step.

A shape is a set of spheres on one frame (a body's, a chain link's or the tool's), and its
contact with a world plane is one :class:`~nsmb.spatial.model.PointContact` per sphere: the
same frictional unilateral rows (Signorini–Coulomb–Newton, thesis (D.11)–(D.14), or the
Kelvin–Voigt compliant row (3.119)) the step already solves. A face resting on the plane is
then a contact patch of several points, each with its own normal and friction impulses:

* :class:`Box` — a cuboid, optionally with rounded edges (``radius``): its eight corners,
  so a box resting on a face has four closed contacts (the corners of the patch), on an
  edge two, on a corner one;
* :class:`Capsule` — a segment swept by a sphere: its two end spheres, so a capsule lying
  on the plane has a two-point patch and one standing on an end a single point;
* :class:`ConvexHull` — a convex polyhedron (the hull of any mesh trimesh reads): its
  vertices, so a resting face is the patch of its corners.

Only the contacts whose gap at the step's midpoint is within the engine's ``gap_tol`` enter
the step problem; a corner in the air costs one gap evaluation per step. Four coplanar rigid
contacts under a resting body make the normal impulses non-unique (any split of the weight
with the same total force and moment is a solution: the Delassus matrix is singular); the
step's prox iteration converges to one of them and its residual is measured as for every
other step, and the motion, which depends only on the total wrench, is the same for all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import product
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.spatial.model import Frame, FreeBody, PointContact, _pos

Array = NDArray[np.float64]

__all__ = ["Box", "Capsule", "ConvexHull", "Sphere", "chain_plane_contacts", "collision_shapes",
           "plane_contacts"]


def _frame(frame: Frame) -> Frame:
    if not isinstance(frame, Frame):
        raise ValueError(f"frame must be a nsmb.spatial.Frame, got {frame!r}")
    return frame


def _on_frame(frame: Frame, local: Array) -> Frame:
    """The frame at ``local`` (coordinates in ``frame``) with ``frame``'s orientation."""
    R = np.eye(3) if frame.rotation is None else np.asarray(frame.rotation)
    return Frame(frame.owner, frame.index, frame.link,
                 np.asarray(frame.position) + R @ np.asarray(local), frame.rotation)


@dataclass(frozen=True)
class Box:
    """A cuboid of half extents ``(a, b, c)`` centred at the origin of ``frame``, along its
    axes; ``radius > 0`` rounds its edges (the box of half extents ``(a, b, c)`` swept by a
    sphere of that radius, so its outer size is ``2 (a + r, b + r, c + r)``).

    Parameters
    ----------
    frame : Frame
        The box's frame (for a free body usually ``Frame.body(i)``).
    half_extents : (3,) array_like
        ``(a, b, c)`` in m, each ``> 0``.
    radius : float
        Edge rounding in m, ``>= 0``.
    """

    frame: Frame
    half_extents: Array
    radius: float = 0.0

    def __post_init__(self) -> None:
        _frame(self.frame)
        try:
            e = np.array(self.half_extents, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"half_extents must be 3 numbers > 0, got "
                             f"{self.half_extents!r}") from None
        if e.shape != (3,) or not np.all(np.isfinite(e)) or np.any(e <= 0.0):
            raise ValueError(f"half_extents must be 3 finite numbers > 0, got "
                             f"{self.half_extents!r}")
        e.setflags(write=False)
        object.__setattr__(self, "half_extents", e)
        object.__setattr__(self, "radius", _pos("radius", self.radius, allow_zero=True))

    def spheres(self) -> list[tuple[Frame, float]]:
        """The corner spheres ``(frame, radius)``, in the order of the signs
        ``(±a, ±b, ±c)`` with ``-`` first (x slowest)."""
        return [(_on_frame(self.frame, np.array(s) * self.half_extents), self.radius)
                for s in product((-1.0, 1.0), repeat=3)]

    def body(self, mass: float, name: str = "box") -> FreeBody:
        """A free body of uniform density filling the (sharp-edged) box:
        ``I = m/3 diag(b² + c², a² + c², a² + b²)``."""
        a, b, c = self.half_extents
        m = _pos("mass", mass)
        return FreeBody(m, m / 3.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b]),
                        name)


@dataclass(frozen=True)
class Sphere:
    """A sphere of ``radius`` centred at the origin of ``frame`` (one point contact)."""

    frame: Frame
    radius: float

    def __post_init__(self) -> None:
        _frame(self.frame)
        object.__setattr__(self, "radius", _pos("radius", self.radius))

    def spheres(self) -> list[tuple[Frame, float]]:
        """The sphere itself."""
        return [(self.frame, self.radius)]


@dataclass(frozen=True)
class Capsule:
    """A segment from ``-half_length`` to ``+half_length`` along ``axis`` of ``frame``,
    swept by a sphere of ``radius``.

    Parameters
    ----------
    frame : Frame
    half_length : float
        Half the segment's length in m, ``> 0``.
    radius : float
        The sweeping sphere's radius in m, ``> 0``.
    axis : int
        The frame axis the segment lies along (0, 1 or 2).
    """

    frame: Frame
    half_length: float
    radius: float
    axis: int = 2

    def __post_init__(self) -> None:
        _frame(self.frame)
        object.__setattr__(self, "half_length", _pos("half_length", self.half_length))
        object.__setattr__(self, "radius", _pos("radius", self.radius))
        if isinstance(self.axis, bool) or self.axis not in (0, 1, 2):
            raise ValueError(f"axis must be 0, 1 or 2, got {self.axis!r}")

    def spheres(self) -> list[tuple[Frame, float]]:
        """The two end spheres ``(frame, radius)``, the ``-`` end first."""
        out = []
        for s in (-1.0, 1.0):
            p = np.zeros(3)
            p[self.axis] = s * self.half_length
            out.append((_on_frame(self.frame, p), self.radius))
        return out


@dataclass(frozen=True)
class ConvexHull:
    """A convex polyhedron on ``frame``, given by its vertices (frame coordinates, m): its
    contact with a plane is one point per vertex (``radius`` rounds them), so a resting face
    is a patch of its corners, as for a :class:`Box`.

    :meth:`from_mesh` takes any mesh (a file trimesh reads, or a ``trimesh.Trimesh``) and
    keeps the vertices of its convex hull, moved so that the hull's centre of mass is the
    frame's origin (the body frame of a :class:`~nsmb.spatial.model.FreeBody` is its
    centre of mass); :meth:`body` gives the uniform-density free body of the hull.
    """

    frame: Frame
    vertices: Array
    radius: float = 0.0

    def __post_init__(self) -> None:
        _frame(self.frame)
        try:
            v = np.array(self.vertices, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"vertices must be an (n, 3) array, got {self.vertices!r}") from None
        if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] < 4 or not np.all(np.isfinite(v)):
            raise ValueError(f"vertices must be a finite (n, 3) array with n >= 4, got shape "
                             f"{v.shape}")
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "radius", _pos("radius", self.radius, allow_zero=True))

    @classmethod
    def from_mesh(cls, frame: Frame, mesh, *, scale: ArrayLike = 1.0, radius: float = 0.0,
                  center: bool = True) -> ConvexHull:
        """The convex hull of ``mesh`` (a path trimesh loads, or a ``trimesh.Trimesh``),
        scaled by ``scale`` (one factor or one per axis) and, with ``center``, moved so
        that its centre of mass is the frame's origin (``center=False`` keeps the mesh's
        own coordinates: a robot link's collision mesh in its link frame)."""
        hull = _hull(mesh, scale)
        v = np.asarray(hull.vertices)
        return cls(frame, v - np.asarray(hull.center_mass) if center else v, radius)

    def spheres(self) -> list[tuple[Frame, float]]:
        """One sphere ``(frame, radius)`` per vertex, in the vertices' order."""
        return [(_on_frame(self.frame, v), self.radius) for v in self.vertices]

    def body(self, mass: float, name: str = "hull") -> FreeBody:
        """The free body of uniform density filling the hull (inertia about its centre of
        mass, which :meth:`from_mesh` puts at the frame's origin)."""
        hull = _hull(self.vertices, 1.0)
        m = _pos("mass", mass)
        off = np.asarray(hull.center_mass)
        if np.linalg.norm(off) > 1e-9 * max(1.0, float(np.abs(self.vertices).max())):
            raise ValueError(f"the hull's centre of mass is at {off.tolist()}, not the frame's "
                             f"origin: build it with ConvexHull.from_mesh")
        return FreeBody(m, m * np.asarray(hull.moment_inertia) / float(hull.mass), name)


def _hull(mesh, scale: ArrayLike):
    """The convex hull (a ``trimesh.Trimesh``) of a mesh, a mesh file or a vertex array."""
    import trimesh

    if not isinstance(mesh, np.ndarray | trimesh.Trimesh):
        try:
            mesh = trimesh.load(mesh, force="mesh")
        except Exception as exc:  # trimesh raises many kinds for unreadable files
            raise ValueError(f"mesh {mesh!r} could not be read: {exc}") from None
    # trimesh divides by the volume of a flat hull (refused below)
    with np.errstate(divide="ignore", invalid="ignore"):
        m = (trimesh.Trimesh(vertices=mesh) if isinstance(mesh, np.ndarray) else mesh).convex_hull
        sc = np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,))
        if not (np.all(np.isfinite(sc)) and np.all(sc > 0.0)):
            raise ValueError(f"scale must be one or three numbers > 0, got {scale!r}")
        if np.any(sc != 1.0):
            m = m.copy()
            m.apply_transform(np.diag([*sc, 1.0]))
        volume = float(m.volume)
    if not volume > 0.0:
        raise ValueError("the mesh has no volume (a flat or degenerate hull)")
    return m


def plane_contacts(shape: Shape, plane_point: ArrayLike,
                   plane_normal: ArrayLike, *, mu: float = 0.0, e_N: float = 0.0,
                   e_T: float = 0.0, k: float = math.inf, d: float = 0.0,
                   name: str = "shape", plane_frame: Frame | None = None,
                   face: ArrayLike | None = None) -> tuple[PointContact, ...]:
    """The contacts of ``shape`` with the plane through ``plane_point`` with outward unit
    normal ``plane_normal``: one :class:`PointContact` per sphere of the shape, named
    ``name[i]``, all with the same law (``mu``, ``e_N``, ``e_T``, ``k``, ``d`` as in
    :class:`PointContact`). The plane is the world's, or fixed to ``plane_frame`` (a face of
    another body, a finger pad on a chain link; point and normal in that frame's axes), and
    unbounded, or bounded to ``face`` (half extents about ``plane_point`` in the plane
    frame's axes, ``math.inf`` for the normal's axis: the corners touch only while above
    the face).

    Examples
    --------
    >>> from nsmb.spatial import Frame, SpatialModel
    >>> box = Box(Frame.body(0), (0.1, 0.05, 0.02))
    >>> model = SpatialModel(bodies=(box.body(1.0),),
    ...                      contacts=plane_contacts(box, (0, 0, 0), (0, 0, 1), mu=0.5))
    >>> len(model.contacts)
    8
    """
    if not isinstance(shape, Sphere | Box | Capsule | ConvexHull):
        raise ValueError(f"shape must be a Sphere, a Box, a Capsule or a ConvexHull, got "
                         f"{shape!r}")
    return tuple(PointContact(f, r, plane_point, plane_normal, mu=mu, e_N=e_N, e_T=e_T,
                              name=f"{name}[{i}]", k=k, d=d, plane_frame=plane_frame,
                              face=face)
                 for i, (f, r) in enumerate(shape.spheres()))


Shape = Sphere | Box | Capsule | ConvexHull


def collision_shapes(chain, index: int, *, mesh_dir: str | Path | None = None,
                     cylinder_sections: int = 16) -> list[Shape]:
    """The collision primitives of a URDF chain (:attr:`SerialChain.collision`, from
    :func:`nsmb.robots.load_urdf`) as shapes on the frames of chain ``index`` of a model.

    A primitive of chain frame ``k >= 1`` is on ``Frame.chain(index, k - 1, ...)`` at its
    pose; one of the base frame (``k = 0``) on the world frame at ``chain.base`` times its
    pose. ``sphere`` → :class:`Sphere`; ``box`` → :class:`Box`; ``cylinder`` → the
    :class:`ConvexHull` of a prism of ``cylinder_sections`` sides inscribed in it (its two
    rims' points); ``mesh`` → the :class:`ConvexHull` of the mesh file (``package://`` and
    relative URIs resolved under ``mesh_dir``, :func:`_mesh_path`), in the link's
    coordinates.
    """
    import trimesh

    shapes_of = getattr(chain, "collision", None)
    if not shapes_of:
        raise ValueError("the chain has no collision primitives (load it with "
                         "nsmb.robots.load_urdf from a file with <collision> elements)")
    if isinstance(cylinder_sections, bool) or int(cylinder_sections) < 3:
        raise ValueError(f"cylinder_sections must be an integer >= 3, got "
                         f"{cylinder_sections!r}")
    out: list[Shape] = []
    for k, prims in enumerate(shapes_of):
        for c in prims:
            pose = np.asarray(c.pose, dtype=np.float64)
            if k == 0:
                pose = np.asarray(chain.base) @ pose
                frame = Frame.world(pose[:3, 3], pose[:3, :3])
            else:
                frame = Frame.chain(int(index), k - 1, pose[:3, 3], pose[:3, :3])
            if c.kind == "sphere":
                out.append(Sphere(frame, c.size[0]))
            elif c.kind == "box":
                out.append(Box(frame, 0.5 * np.asarray(c.size)))
            elif c.kind == "cylinder":
                cyl = trimesh.creation.cylinder(radius=c.size[0], height=c.size[1],
                                                sections=int(cylinder_sections))
                out.append(ConvexHull.from_mesh(frame, cyl, center=False))
            elif c.kind == "mesh":
                out.append(ConvexHull.from_mesh(frame, _mesh_path(c.filename, mesh_dir),
                                                scale=c.size, center=False))
            else:
                raise ValueError(f"unknown collision primitive {c.kind!r} of link {c.link!r}")
    return out


def _mesh_path(uri: str, mesh_dir: str | Path | None) -> Path:
    """A mesh URI of a URDF file as a path: ``file://`` as is; ``package://pkg/a/b.stl`` and
    relative names under ``mesh_dir`` (the working directory by default), trying the whole
    name, then without its leading components one by one (``a/b.stl``, ``b.stl``), so
    ``mesh_dir`` may be the package's directory or any directory inside it."""
    if uri.startswith("file://"):
        return Path(uri[len("file://"):])
    rest = uri[len("package://"):] if uri.startswith("package://") else uri
    parts = Path(rest).parts
    base = Path(mesh_dir) if mesh_dir is not None else Path.cwd()
    for i in range(len(parts)):
        p = base.joinpath(*parts[i:])
        if p.is_file():
            return p
    raise ValueError(f"collision mesh {uri!r} not found under {str(base)!r} (pass mesh_dir)")


def chain_plane_contacts(chain, index: int, plane_point: ArrayLike, plane_normal: ArrayLike,
                         *, mesh_dir: str | Path | None = None, name: str | None = None,
                         **law) -> tuple[PointContact, ...]:
    """Every collision primitive of chain ``index`` against one plane
    (:func:`collision_shapes`, then :func:`plane_contacts` with the contact law ``law``:
    ``mu``, ``e_N``, ``e_T``, ``k``, ``d``, ``plane_frame``, ``face``), named
    ``name/link[i]`` (``name``: the chain's name)."""
    label = name or getattr(chain, "name", "") or f"chain{index}"
    out: list[PointContact] = []
    links = getattr(chain, "link_names", None)
    shapes = collision_shapes(chain, index, mesh_dir=mesh_dir)
    for j, shape in enumerate(shapes):
        f = shape.frame
        link = (links[f.link + 1] if links and f.owner == "chain" else
                "base" if f.owner == "world" else str(f.link))
        out += plane_contacts(shape, plane_point, plane_normal, name=f"{label}/{link}#{j}",
                              **law)
    return tuple(out)
