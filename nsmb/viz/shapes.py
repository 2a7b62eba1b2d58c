"""Visual shapes: trimesh meshes for meshcat and 2-D outlines for matplotlib.

Each shape is a frozen dataclass in its body's frame. ``mesh()`` builds a
:class:`trimesh.Trimesh` (uploaded to meshcat as a triangular mesh) and
``outline()`` gives the planar drawing (world x–y plane) used by the GIF writer.
Planar shapes are extruded along z so a planar scene reads as a thin 3-D model.
``bounds()`` gives the local axis-aligned box without meshing; trimesh is
imported only when a mesh is built.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    import trimesh

F64 = NDArray[np.float64]
_SECTIONS = 48


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


def _circle(radius: float, n: int = 64, center=(0.0, 0.0)) -> F64:
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)])


def _rect(x0: float, x1: float, y0: float, y1: float) -> F64:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


@dataclass(frozen=True)
class Outline:
    """Planar drawing of a shape in its body frame.

    Attributes
    ----------
    polygon : ndarray (k, 2)
        Closed filled outline.
    lines : tuple of ndarray (m, 2)
        Extra polylines drawn on top (a disk's radius mark shows its rotation).
    """

    polygon: F64
    lines: tuple = ()


@dataclass(frozen=True)
class Sphere:
    """Sphere of ``radius`` centred on the body origin."""

    radius: float

    def __post_init__(self):
        _positive("radius", self.radius)

    def bounds(self) -> F64:
        r = self.radius
        return np.array([[-r, -r, -r], [r, r, r]])

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        return trimesh.creation.icosphere(subdivisions=3, radius=self.radius)

    def outline(self) -> Outline:
        r = self.radius
        return Outline(_circle(r), (np.array([[0.0, 0.0], [r, 0.0]]),))

    def extent(self) -> float:
        return self.radius


@dataclass(frozen=True)
class Disk:
    """Planar disk of ``radius`` in the body x–y plane, extruded ``thickness`` along z.

    ``marked`` draws a radius mark (spoke) so the disk's rotation is visible.
    """

    radius: float
    thickness: float
    marked: bool = True

    def __post_init__(self):
        _positive("radius", self.radius)
        _positive("thickness", self.thickness)

    def bounds(self) -> F64:
        r, h = self.radius, 0.5 * self.thickness
        return np.array([[-r, -r, -h], [r, r, 1.3 * h]])

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        m = trimesh.creation.cylinder(radius=self.radius, height=self.thickness,
                                      sections=_SECTIONS * 2)
        if not self.marked:
            return m
        # a spoke on the front face so the rotation is visible in the 3-D view
        r = self.radius
        spoke = trimesh.creation.box(extents=(0.9 * r, 0.08 * r, 0.2 * self.thickness))
        spoke.apply_translation((0.45 * r, 0.0, 0.5 * self.thickness + 0.1 * self.thickness))
        return trimesh.util.concatenate([m, spoke])

    def outline(self) -> Outline:
        r = self.radius
        return Outline(_circle(r), (np.array([[0.0, 0.0], [r, 0.0]]),) if self.marked else ())

    def extent(self) -> float:
        return self.radius


@dataclass(frozen=True)
class Box:
    """Box with full side lengths ``extents`` centred on the body origin."""

    extents: tuple[float, float, float]

    def __post_init__(self):
        if len(self.extents) != 3:
            raise ValueError(f"extents must have 3 entries, got {self.extents!r}")
        for k, e in enumerate(self.extents):
            _positive(f"extents[{k}]", e)

    def bounds(self) -> F64:
        e = 0.5 * np.asarray(self.extents, dtype=float)
        return np.array([-e, e])

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        return trimesh.creation.box(extents=self.extents)

    def outline(self) -> Outline:
        a, b = 0.5 * self.extents[0], 0.5 * self.extents[1]
        return Outline(_rect(-a, a, -b, b))

    def extent(self) -> float:
        return 0.5 * float(np.linalg.norm(self.extents))


@dataclass(frozen=True)
class Link:
    """Planar link from the body origin along +x: a bar of ``length`` with rounded ends.

    ``width`` is the in-plane width, ``thickness`` the extrusion along z. The joint at
    the origin is drawn as a pin.
    """

    length: float
    width: float
    thickness: float

    def __post_init__(self):
        _positive("length", self.length)
        _positive("width", self.width)
        _positive("thickness", self.thickness)

    def bounds(self) -> F64:
        r, d = 0.5 * self.width, 0.8 * self.thickness
        return np.array([[-r, -r, -d], [self.length + r, r, d]])

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        L, w, d = self.length, self.width, self.thickness
        bar = trimesh.creation.box(extents=(L, w, d))
        bar.apply_translation((0.5 * L, 0.0, 0.0))
        ends = []
        for x in (0.0, L):
            c = trimesh.creation.cylinder(radius=0.5 * w, height=d, sections=_SECTIONS)
            c.apply_translation((x, 0.0, 0.0))
            ends.append(c)
        pin = trimesh.creation.cylinder(radius=0.2 * w, height=1.6 * d, sections=_SECTIONS)
        return trimesh.util.concatenate([bar, *ends, pin])

    def outline(self) -> Outline:
        L, r = self.length, 0.5 * self.width
        a = np.linspace(-0.5 * np.pi, 0.5 * np.pi, 16)
        right = np.column_stack([L + r * np.cos(a), r * np.sin(a)])
        left = np.column_stack([-r * np.cos(a), -r * np.sin(a)])
        return Outline(np.vstack([right, left]), (_circle(0.4 * r, 24),))

    def extent(self) -> float:
        return self.length + 0.5 * self.width


@dataclass(frozen=True)
class Ground:
    """A planar obstacle surface: the line y = 0 of its frame, outward normal +y.

    Drawn as a slab of ``length`` (centred on the origin along x) and ``depth``
    below the surface, extruded ``thickness`` along z (planar scenes) — or, with
    ``spatial=True``, the plane z = 0 (normal +z) as a ``length`` × ``length`` slab.
    """

    length: float
    depth: float
    thickness: float
    spatial: bool = False

    def __post_init__(self):
        _positive("length", self.length)
        _positive("depth", self.depth)
        _positive("thickness", self.thickness)

    def bounds(self) -> F64:
        a = 0.5 * self.length
        if self.spatial:
            return np.array([[-a, -a, -self.depth], [a, a, 0.0]])
        return np.array([[-a, -self.depth, -0.5 * self.thickness], [a, 0.0, 0.5 * self.thickness]])

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        if self.spatial:
            m = trimesh.creation.box(extents=(self.length, self.length, self.depth))
            m.apply_translation((0.0, 0.0, -0.5 * self.depth))
            return m
        m = trimesh.creation.box(extents=(self.length, self.depth, self.thickness))
        m.apply_translation((0.0, -0.5 * self.depth, 0.0))
        return m

    def outline(self) -> Outline:
        a = 0.5 * self.length
        return Outline(_rect(-a, a, -self.depth, 0.0), (np.array([[-a, 0.0], [a, 0.0]]),))

    def extent(self) -> float:
        return 0.5 * self.length


@dataclass(frozen=True)
class Capsule:
    """Spatial capsule of ``radius`` from the body origin along +z to ``length``."""

    radius: float
    length: float

    def __post_init__(self):
        _positive("radius", self.radius)
        _positive("length", self.length)

    def bounds(self) -> F64:
        r = self.radius
        return np.array([[-r, -r, -r], [r, r, self.length + r]])

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        m = trimesh.creation.capsule(height=self.length, radius=self.radius,
                                     count=[_SECTIONS // 2, _SECTIONS // 2])
        # trimesh's capsule is centred on the origin along z
        m.apply_translation((0.0, 0.0, 0.5 * self.length))
        return m

    def outline(self) -> Outline:
        r, L = self.radius, self.length
        return Outline(_rect(-r, r, 0.0, L))

    def extent(self) -> float:
        return self.length + self.radius


@dataclass(frozen=True)
class Arrow:
    """Planar arrow from the body origin along +x: ``length`` overall, shaft ``width``,
    a head 2.5 ``width`` wide and ``head`` long, extruded ``thickness`` along z.

    A schematic glyph (e.g. a delayed signal on a teleoperation channel), not a body.
    """

    length: float
    width: float
    thickness: float
    head: float = 0.0

    def __post_init__(self):
        _positive("length", self.length)
        _positive("width", self.width)
        _positive("thickness", self.thickness)
        if not 0.0 <= float(self.head) < self.length:
            raise ValueError(f"head must be in [0, length), got {self.head!r}")

    def _head(self) -> float:
        return float(self.head) or min(3.0 * self.width, 0.5 * self.length)

    def bounds(self) -> F64:
        w, d = 1.25 * self.width, 0.5 * self.thickness
        return np.array([[0.0, -w, -d], [self.length, w, d]])

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        L, w, d, hl = self.length, self.width, self.thickness, self._head()
        shaft = trimesh.creation.box(extents=(L - hl, w, d))
        shaft.apply_translation((0.5 * (L - hl), 0.0, 0.0))
        tri = np.array([[L - hl, -1.25 * w], [L, 0.0], [L - hl, 1.25 * w]])
        pts = np.vstack([np.column_stack([tri, np.full(3, z)]) for z in (-0.5 * d, 0.5 * d)])
        head = trimesh.convex.convex_hull(pts)
        return trimesh.util.concatenate([shaft, head])

    def outline(self) -> Outline:
        L, w, hl = self.length, 0.5 * self.width, self._head()
        return Outline(np.array([[0.0, -w], [L - hl, -w], [L - hl, -2.5 * w], [L, 0.0],
                                 [L - hl, 2.5 * w], [L - hl, w], [0.0, w]]))

    def extent(self) -> float:
        return self.length


@dataclass(frozen=True)
class Prism:
    """Convex polygon ``vertices`` (body frame, x–y) extruded ``depth`` along z, centred on
    z = 0: the drawing of a planar :class:`nsmb.model.Polygon`."""

    vertices: tuple[tuple[float, float], ...]
    depth: float

    def __post_init__(self):
        v = np.asarray(self.vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
            raise ValueError(f"vertices must be at least 3 finite (x, y) pairs, got "
                             f"{self.vertices!r}")
        object.__setattr__(self, "vertices", tuple((float(x), float(y)) for x, y in v))
        _positive("depth", self.depth)

    def bounds(self) -> F64:
        v = np.asarray(self.vertices)
        d = 0.5 * self.depth
        return np.array([[*v.min(axis=0), -d], [*v.max(axis=0), d]])

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        v = np.asarray(self.vertices)
        d = 0.5 * self.depth
        pts = np.vstack([np.column_stack([v, np.full(len(v), z)]) for z in (-d, d)])
        return trimesh.convex.convex_hull(pts)

    def outline(self) -> Outline:
        return Outline(np.asarray(self.vertices, dtype=float))

    def extent(self) -> float:
        return float(np.linalg.norm(np.asarray(self.vertices), axis=1).max())


Shape = Sphere | Disk | Box | Link | Ground | Capsule | Arrow | Prism

__all__ = ["Arrow", "Box", "Capsule", "Disk", "Ground", "Link", "Outline", "Prism", "Shape",
           "Sphere"]
