"""Frozen, picklable descriptions of planar multibody systems with contact.

A :class:`Model` holds bodies (rigid planar bodies and planar serial chains), fixed
obstacles, unilateral contact pairs with Coulomb friction and Newton restitution,
bilateral constraints (pins and welds) and Kelvin–Voigt compliant contacts. It holds
no state; :class:`State` carries ``(t, q, u)``. :meth:`Model.flatten` turns the
description into the flat arrays the compiled step (:mod:`nsmb.stepping`) works on.

Coordinates: a rigid body contributes ``(x, y, phi)`` of its centre of mass in a world
frame with y up; a planar chain contributes its relative joint angles. Gravity acts
along ``-y`` by default (9.81 m/s²; the thesis's arms hang from a ceiling, so ``y`` is up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

WORLD = "world"

#: a polygon vertex (or circle centre) is in contact with an edge of another body's polygon
#: only while its projection onto the edge lies within ``EDGE_MARGIN`` times the edge length
#: of the edge's ends (:func:`nsmb.geometry.polygon_kinematics`)
EDGE_MARGIN = 1.0e-3
#: slack (sine of the angle, ≈ 0.3 rad) with which the pushing direction ``-n`` of an edge
#: must lie inside a vertex's normal cone (between its two edges' outward normals)
CONE_SLACK = 0.3
#: gap reported for a vertex that faces no edge of the other polygon (an inactive contact)
INACTIVE_GAP = 1.0e3


def _check_pos(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")
    return v


def _check_nonneg(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def _check_unit(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and 0.0 <= v <= 1.0):
        raise ValueError(f"{name} must lie in [0, 1], got {value!r}")
    return v


def _vec2(name: str, value: Any) -> tuple[float, float]:
    a = np.asarray(value, dtype=float).reshape(-1)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite 2-vector, got {value!r}")
    return (float(a[0]), float(a[1]))


# --------------------------------------------------------------------------- shapes
@dataclass(frozen=True)
class Disk:
    """A disk (or the circular cross-section of a ball) of radius ``radius`` (m)."""

    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _check_pos("Disk.radius", self.radius))

    def points(self) -> list[tuple[tuple[float, float], float]]:
        """Contact features as ``(local centre, radius)``: the centre with the radius."""
        return [((0.0, 0.0), self.radius)]


@dataclass(frozen=True)
class Box:
    """A rectangle with half extents ``half_width`` (local x) and ``half_height`` (local y).

    Contacts of a box with an obstacle are vertex–surface contacts at its four corners
    (radius 0), exact for a box on flat or convex obstacles. Against another body's box
    the corners of each meet the edges of the other (vertex–edge contacts, see
    :class:`Contact`); a disk against a box meets its edges.
    """

    half_width: float
    half_height: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "half_width", _check_pos("Box.half_width", self.half_width))
        object.__setattr__(self, "half_height", _check_pos("Box.half_height", self.half_height))

    def points(self) -> list[tuple[tuple[float, float], float]]:
        a, b = self.half_width, self.half_height
        return [((-a, -b), 0.0), ((a, -b), 0.0), ((a, b), 0.0), ((-a, b), 0.0)]

    def is_polygon(self) -> bool:
        """True: the corners of :meth:`points` are a convex polygon, counter-clockwise."""
        return True


@dataclass(frozen=True)
class Polygon:
    """A convex polygon with ``vertices`` ``(x, y)`` in the body frame, whose origin is the
    body's centre of mass.

    The vertices are stored counter-clockwise (a clockwise list is reversed). Contacts are
    those of :class:`Box`, which is the rectangle case: vertex–surface contacts at the
    corners against obstacles (radius 0), vertex–edge contacts against another body's
    polygon, circle–edge contacts against its disks (:class:`Contact`).
    :meth:`mass_properties` gives a uniform lamina's centroid and inertia, and
    :meth:`centered` moves the vertices so that the centroid is the origin.
    """

    vertices: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        try:
            v = np.asarray(self.vertices, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"Polygon.vertices must be (x, y) pairs, got "
                             f"{self.vertices!r}") from None
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
            raise ValueError(f"Polygon.vertices must be at least 3 finite (x, y) pairs, got "
                             f"{self.vertices!r}")
        e = np.roll(v, -1, axis=0) - v
        turn = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
        scale = float(np.max(np.abs(v))) ** 2
        if np.all(turn < 0):
            v = v[::-1]
        elif not np.all(turn > 0):
            k = int(np.argmin(np.abs(turn)) if np.any(np.abs(turn) <= 1e-12 * scale)
                    else np.argmin(turn * np.sign(turn.sum())))
            raise ValueError(f"Polygon.vertices must be a strictly convex polygon: the turn at "
                             f"vertex {(k + 1) % len(v)} ({v[(k + 1) % len(v)].tolist()}) "
                             "has the wrong sign or is straight")
        if abs(float(np.sum(turn))) <= 1e-12 * scale:
            raise ValueError("Polygon.vertices enclose no area")
        # every turn left and the edges wind once: convex (a star would wind twice)
        ang = np.arctan2(e[:, 1], e[:, 0])
        wind = np.sum(np.mod(np.diff(np.append(ang, ang[0])) + np.pi, 2 * np.pi) - np.pi)
        if abs(abs(wind) - 2 * np.pi) > 1e-6:
            raise ValueError("Polygon.vertices must be a strictly convex polygon: its edges "
                             f"wind {abs(wind) / (2 * np.pi):.3g} times")
        object.__setattr__(self, "vertices", tuple((float(x), float(y)) for x, y in v))

    @classmethod
    def regular(cls, n: int, circumradius: float, angle: float = 0.0) -> Polygon:
        """The regular ``n``-gon of ``circumradius`` (m) centred on the origin, its first
        vertex at ``angle`` (rad) from local x."""
        if isinstance(n, bool) or int(n) != n or n < 3:
            raise ValueError(f"n must be an integer >= 3, got {n!r}")
        r = _check_pos("circumradius", circumradius)
        a = float(angle) + 2 * np.pi * np.arange(int(n)) / int(n)
        return cls(tuple(zip(r * np.cos(a), r * np.sin(a), strict=True)))

    def mass_properties(self, mass: float) -> tuple[tuple[float, float], float]:
        """``(centroid, inertia)`` of a uniform lamina of ``mass`` (kg) with this outline: the
        centroid in the body frame and the moment of inertia about it (kg m²)."""
        m = _check_pos("mass", mass)
        v = np.asarray(self.vertices)
        x, y = v[:, 0], v[:, 1]
        xn, yn = np.roll(x, -1), np.roll(y, -1)
        cr = x * yn - xn * y
        area = 0.5 * cr.sum()
        cx = ((x + xn) * cr).sum() / (6 * area)
        cy = ((y + yn) * cr).sum() / (6 * area)
        j_origin = (cr * (x * x + x * xn + xn * xn + y * y + y * yn + yn * yn)).sum() / 12
        return (float(cx), float(cy)), float(m * (j_origin / area - cx * cx - cy * cy))

    def centered(self) -> Polygon:
        """The same outline with its centroid (a uniform lamina's centre of mass) at the
        origin."""
        (cx, cy), _ = self.mass_properties(1.0)
        return Polygon(tuple((x - cx, y - cy) for x, y in self.vertices))

    def points(self) -> list[tuple[tuple[float, float], float]]:
        return [((x, y), 0.0) for x, y in self.vertices]

    def is_polygon(self) -> bool:
        """True: the corners of :meth:`points` are a convex polygon, counter-clockwise."""
        return True


@dataclass(frozen=True)
class Segment:
    """A segment of half length ``half_length`` along local x, thickened by ``radius``
    (a capsule; ``radius = 0`` is a thin rod). Contacts act at its two end circles."""

    half_length: float
    radius: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "half_length", _check_pos("Segment.half_length", self.half_length))
        object.__setattr__(self, "radius", _check_nonneg("Segment.radius", self.radius))

    def points(self) -> list[tuple[tuple[float, float], float]]:
        a = self.half_length
        return [((-a, 0.0), self.radius), ((a, 0.0), self.radius)]


Shape = Disk | Box | Polygon | Segment


# --------------------------------------------------------------------------- bodies
@dataclass(frozen=True)
class RigidBody:
    """A planar rigid body with coordinates ``(x, y, phi)`` of its centre of mass.

    Parameters
    ----------
    name : str
        Unique name, used by contacts and constraints.
    mass, inertia : float
        Mass (kg) and centroidal moment of inertia (kg m²); ``M = diag(m, m, I)`` (3.33).
    shape : Disk | Box | Polygon | Segment | None
        Contact geometry (``None``: no contact features).
    """

    name: str
    mass: float
    inertia: float
    shape: Shape | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _check_pos(f"{self.name}.mass", self.mass))
        object.__setattr__(self, "inertia", _check_pos(f"{self.name}.inertia", self.inertia))

    @property
    def n_dof(self) -> int:
        return 3


def _joint_bounds(name: str, value: Any, n: int) -> tuple[float, ...]:
    """``value`` as ``n`` finite torques ``>= 0``; ``ValueError`` naming ``name`` otherwise."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {n} numbers (N m), got {value!r}") from None
    if a.shape != (n,):
        raise ValueError(f"{name} must have {n} entries (one per joint), got {value!r}")
    if not np.all(np.isfinite(a)) or np.any(a < 0.0):
        raise ValueError(f"{name} must be finite and >= 0, got {a.tolist()}")
    return tuple(float(x) for x in a)


@dataclass(frozen=True)
class ChainBody:
    """A planar serial revolute chain (e.g. an RR arm) as a body of the model.

    Its coordinates are the relative joint angles; the dynamics ``M(q)``, ``C(q,u)u + g(q)``
    come from :mod:`nsmb.robots.planar` (thesis (3.33)). A circular fingertip of radius
    ``tip_radius`` centred at ``tip_offset`` in the last link's frame (x along the link,
    origin at the last joint) is its contact feature; the default offset is the link tip.

    Parameters
    ----------
    name : str
    chain : PlanarChain
        Any object with ``lengths, com, masses, inertias, base`` (and optionally
        ``friction``, a :class:`nsmb.robots.friction.JointFriction`), e.g.
        :func:`nsmb.robots.planar.planar_rr`. Its ``gravity`` must match the model's.
    tip_radius : float
        Fingertip radius (m) (0.02 m: a circular fingertip, the thesis leaves the finger
        surface open).
    tip_offset : (float, float) or None
        Fingertip centre in the last link frame; ``None`` = ``(l_n, 0)``.
    joint_coulomb : sequence of float or None
        Set-valued Coulomb friction torque bound ``τ_c >= 0`` of each joint (N m; thesis
        §2.8): joint ``i`` carries ``-τ_f,i ∈ τ_c,i Sign(u_i)``, it sticks (``u_i = 0``) while
        the torque it must hold is below ``τ_c,i`` and slides against ``τ_c,i`` otherwise.
        Each joint with ``τ_c > 0`` is a box row of the step problem (``W_F = e_i``, bound
        ``h τ_c``, :mod:`nsmb.engine`), not a smooth force. ``None`` (default): no such rows;
        the chain's smooth :class:`nsmb.robots.friction.JointFriction` (viscous ``b u`` and
        the smooth Coulomb map) stays a force either way.
    """

    name: str
    chain: Any
    tip_radius: float = 0.0
    tip_offset: tuple[float, float] | None = None
    joint_coulomb: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "tip_radius", _check_nonneg(f"{self.name}.tip_radius",
                                                             self.tip_radius))
        L = np.asarray(self.chain.lengths, dtype=float)
        for attr in ("lengths", "com", "masses", "inertias"):
            a = np.asarray(getattr(self.chain, attr), dtype=float)
            if a.shape != L.shape:
                raise ValueError(f"{self.name}.chain.{attr} must have {L.size} entries, "
                                 f"got shape {a.shape}")
            if attr == "lengths" and not np.all(a > 0):
                raise ValueError(f"{self.name}.chain.lengths must be positive, got {a.tolist()}")
            if attr in ("masses", "inertias") and not np.all(a >= 0):
                raise ValueError(f"{self.name}.chain.{attr} must be >= 0, got {a.tolist()}")
        if self.tip_offset is not None:
            object.__setattr__(self, "tip_offset", _vec2(f"{self.name}.tip_offset",
                                                         self.tip_offset))
        if self.joint_coulomb is not None:
            object.__setattr__(self, "joint_coulomb",
                               _joint_bounds(f"{self.name}.joint_coulomb", self.joint_coulomb,
                                             L.size))

    @property
    def n_dof(self) -> int:
        return int(np.asarray(self.chain.lengths).size)

    def friction_arrays(self) -> tuple[NDArray, NDArray, NDArray, float, bool]:
        """``(viscous, coulomb, offset, smoothing, offset_at_rest)`` of the chain's
        :class:`nsmb.robots.friction.JointFriction` (zeros if frictionless)."""
        n = self.n_dof
        fr = getattr(self.chain, "friction", None)
        if fr is None:
            return np.zeros(n), np.zeros(n), np.zeros(n), 0.0, True
        off = np.zeros(n) if fr.offset is None else np.asarray(fr.offset, dtype=float)
        return (np.asarray(fr.viscous, dtype=float), np.asarray(fr.coulomb, dtype=float),
                off, float(fr.smoothing), bool(fr.offset_at_rest))


Body = RigidBody | ChainBody


# --------------------------------------------------------------------------- obstacles
@dataclass(frozen=True)
class HalfPlane:
    """The half-plane ``{x : n·(x - p(t)) <= 0}``; ``normal`` is its outward normal.

    Its material moves on the prescribed path

        ``p(t) = point + v t + a sin(ω t + φ)``,  ``ṗ(t) = v + a ω cos(ω t + φ)``

    (``velocity`` ``v``, ``amplitude`` ``a``, ``angular_frequency`` ``ω`` in rad/s, ``phase``
    ``φ``): only the normal part ``n·ṗ`` moves the boundary (a moving wall, a table shaken
    up and down) and its surface slides at the tangential part (a conveyor belt, a table
    shaken sideways). A contact on it sees the relative velocity ``γ = Wᵀu − (n·ṗ, t·ṗ)``
    (``t = (−n_y, n_x)``), entering the step problem as the known term of ``c`` (rigid rows:
    ``c = (W^T u_free − v_E) + e (W^T u_A − v_A)``), with the boundary at ``p(t_M)``. The
    plane's velocities are its secants over the midpoint steps, ``v_E = (p(t_M + h) −
    p(t_M))/h`` and ``v_A = (p(t_M) − p(t_M − h))/h`` (``ṗ`` at the step's ends to
    ``O(h²)``; ``v`` itself without an amplitude): a body resting on the plane then moves
    from midpoint to midpoint exactly as the boundary does. Defaults: fixed. The replay
    draws a half-plane at its rest position.
    """

    name: str
    point: tuple[float, float] = (0.0, 0.0)
    normal: tuple[float, float] = (0.0, 1.0)
    velocity: tuple[float, float] = (0.0, 0.0)
    amplitude: tuple[float, float] = (0.0, 0.0)
    angular_frequency: float = 0.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", _vec2(f"{self.name}.point", self.point))
        object.__setattr__(self, "velocity", _vec2(f"{self.name}.velocity", self.velocity))
        object.__setattr__(self, "amplitude", _vec2(f"{self.name}.amplitude", self.amplitude))
        for nm in ("angular_frequency", "phase"):
            v = getattr(self, nm)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"{self.name}.{nm} must be a finite number, got {v!r}")
            object.__setattr__(self, nm, float(v))
        if self.amplitude != (0.0, 0.0) and self.angular_frequency <= 0.0:
            raise ValueError(f"{self.name}.angular_frequency must be > 0 with an amplitude, "
                             f"got {self.angular_frequency!r}")
        n = np.asarray(_vec2(f"{self.name}.normal", self.normal))
        nn = float(np.linalg.norm(n))
        if nn == 0.0:
            raise ValueError(f"{self.name}.normal must be nonzero, got {self.normal!r}")
        object.__setattr__(self, "normal", (float(n[0] / nn), float(n[1] / nn)))

    @staticmethod
    def incline(name: str, theta: float) -> HalfPlane:
        """Ground through the origin rising at angle ``theta`` (rad) in +x."""
        return HalfPlane(name, (0.0, 0.0), (-math.sin(theta), math.cos(theta)))


@dataclass(frozen=True)
class FixedCircle:
    """A fixed solid circle (a peg) of centre ``center`` and radius ``radius``."""

    name: str
    center: tuple[float, float]
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec2(f"{self.name}.center", self.center))
        object.__setattr__(self, "radius", _check_nonneg(f"{self.name}.radius", self.radius))


Obstacle = HalfPlane | FixedCircle


# --------------------------------------------------------------------------- interactions
@dataclass(frozen=True)
class Contact:
    """A unilateral frictional contact pair between ``a`` and ``b`` (names).

    ``a`` must be a body; ``b`` a body or an obstacle. The normal points from ``b`` into
    ``a`` (the outward normal of ``b``, thesis after (3.17)), so ``Lambda_N > 0`` pushes ``a``
    away from ``b``. A box
    or segment expands into one contact point per corner / end circle.

    When ``b`` is a body with a :class:`Box`, each contact point of ``a`` (a corner, a disk
    centre, an end circle, a fingertip) meets the edges of ``b``'s box: the gap is its signed
    distance along the outward normal of the edge of least penetration (minus its radius),
    and the rows carry both bodies' motion (:func:`nsmb.geometry.polygon_kinematics`). If
    ``a`` is a box too, ``b``'s corners also meet ``a``'s edges (those rows' normals point
    from ``a`` into ``b``): a face resting on a face gives two contacts, the corners of the
    shorter touching side. If ``a`` touches with circles (a disk, a fingertip, a capsule's
    ends), ``b``'s corners also meet each circle (circle–point rows, normal from the
    circle's centre into the corner), so a disk striking a corner is caught. A point is in
    contact with an edge only while it projects onto the edge within :data:`EDGE_MARGIN`
    (0.1 %) of the edge length; otherwise that row is inactive (gap :data:`INACTIVE_GAP`).
    Labels: ``a/b#k`` for point ``k`` of ``a``, ``a/b#bk`` for corner ``k`` of ``b``
    (``a/b#bk.j`` against circle ``j`` of a capsule).

    Parameters
    ----------
    mu : float
        Coulomb coefficient (D.11), >= 0.
    e_N, e_T : float
        Newton normal and tangential restitution (D.14), (D.18), in [0, 1].
    k, d : float
        Normal stiffness [N/m] and damping [N s/m] of a *compliant* (Kelvin–Voigt) contact.
        ``k = inf`` (default) is the rigid Signorini contact. With a finite ``k`` the normal
        force ``max(0, k δ + d δ̇)`` on the penetration ``δ = -g_N`` is evaluated implicitly
        at the end of the step and enters the same step problem as a compliant normal row
        (``G_NN += 1/(h s)``, ``s = d + θ h k``), so Coulomb friction with bound
        ``μ Λ_N`` acts on it exactly as on a rigid contact (see ``docs/engine.md``).
        A compliant contact takes its restitution from ``d``: ``e_N`` must then be 0.
    """

    a: str
    b: str
    mu: float = 0.0
    e_N: float = 0.0
    e_T: float = 0.0
    k: float = math.inf
    d: float = 0.0

    def __post_init__(self) -> None:
        tag = f"contact {self.a}/{self.b}"
        object.__setattr__(self, "mu", _check_nonneg(f"{tag} mu", self.mu))
        object.__setattr__(self, "e_N", _check_unit(f"{tag} e_N", self.e_N))
        object.__setattr__(self, "e_T", _check_unit(f"{tag} e_T", self.e_T))
        k = float(self.k)
        if not (k > 0.0) or math.isnan(k):
            raise ValueError(f"{tag} k must be > 0 (math.inf for a rigid contact), got {self.k!r}")
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "d", _check_nonneg(f"{tag} d", self.d))
        if math.isinf(k) and self.d != 0.0:
            raise ValueError(f"{tag} d must be 0 for a rigid contact (k = inf), got {self.d!r}")
        if not math.isinf(k) and self.e_N != 0.0:
            raise ValueError(f"{tag} e_N must be 0 for a compliant contact (k = {k!r}): "
                             f"its restitution comes from the damping d, got {self.e_N!r}")

    @property
    def compliant(self) -> bool:
        """True for a Kelvin–Voigt contact (finite ``k``)."""
        return not math.isinf(self.k)


@dataclass(frozen=True)
class ContactGroup:
    """Many-body contact: every pair of the rigid disks ``bodies`` and each disk against each
    half-plane ``planes`` is a candidate contact, found per step by a grid broad phase (no
    list of pairs) and solved on the engine's sparse path (:mod:`nsmb.engine.sparse`).

    A contact's normal points from the partner into the disk (as :class:`Contact`); it is in
    the step's index set when ``g_N(q_M) <= 0`` (thesis (D.12)), with Coulomb friction
    ``mu`` (D.17) and Newton restitution ``e`` (D.16, normal only). A model with a group holds
    rigid bodies and half-planes only (no other interactions).

    Parameters
    ----------
    bodies : tuple of str
        Names of :class:`RigidBody` bodies with a :class:`Disk` shape (at least one).
    planes : tuple of str
        Names of fixed :class:`HalfPlane` obstacles.
    mu : float
        Coulomb coefficient, >= 0.
    e : float
        Newton restitution, in [0, 1].
    grid : (x_min, y_min, x_max, y_max), optional
        Region of the broad phase's grid (m); default the disks' bounding box at the start.
        A disk outside it is binned into the nearest edge cell: still found, at more cost.
    """

    bodies: tuple[str, ...]
    planes: tuple[str, ...] = ()
    mu: float = 0.0
    e: float = 0.0
    grid: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        for f in ("bodies", "planes"):
            v = getattr(self, f)
            if isinstance(v, str) or not all(isinstance(x, str) for x in v):
                raise ValueError(f"ContactGroup {f} must be a tuple of names, got {v!r}")
            object.__setattr__(self, f, tuple(v))
        if not self.bodies or len(set(self.bodies)) != len(self.bodies):
            raise ValueError(f"ContactGroup bodies must be distinct names, at least one, got "
                             f"{self.bodies!r}")
        object.__setattr__(self, "mu", _check_nonneg("ContactGroup mu", self.mu))
        object.__setattr__(self, "e", _check_unit("ContactGroup e", self.e))
        if self.grid is not None:
            g = np.asarray(self.grid, dtype=float).reshape(-1)
            if g.shape != (4,) or not np.all(np.isfinite(g)) or not (g[2] > g[0]
                                                                     and g[3] > g[1]):
                raise ValueError(f"ContactGroup grid must be finite (x_min, y_min, x_max, "
                                 f"y_max) with max > min, got {self.grid!r}")
            object.__setattr__(self, "grid", tuple(float(x) for x in g))


@dataclass(frozen=True)
class CompliantContact:
    """A Kelvin–Voigt contact: normal force ``max(0, k δ + d δ̇)`` on the penetration
    ``δ = -g_N`` (a smooth force in the step, added to ``h``), between ``a`` and ``b``
    with the geometry of :class:`Contact`."""

    a: str
    b: str
    k: float
    d: float = 0.0

    def __post_init__(self) -> None:
        tag = f"compliant contact {self.a}/{self.b}"
        object.__setattr__(self, "k", _check_nonneg(f"{tag} k", self.k))
        object.__setattr__(self, "d", _check_nonneg(f"{tag} d", self.d))


@dataclass(frozen=True)
class Pin:
    """A revolute joint: point ``a_point`` of ``a`` coincides with ``b_point`` of ``b``.

    Points are in each body's frame (rigid body: centre of mass frame; chain: last link
    frame with origin at the last joint; ``"world"``: world coordinates). Two bilateral rows.
    """

    a: str
    b: str
    a_point: tuple[float, float] = (0.0, 0.0)
    b_point: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "a_point", _vec2("Pin.a_point", self.a_point))
        object.__setattr__(self, "b_point", _vec2("Pin.b_point", self.b_point))


@dataclass(frozen=True)
class Weld(Pin):
    """A weld (the fixed grasp): a :class:`Pin` plus ``phi_a - phi_b = angle``. Three rows."""

    angle: float = 0.0


Constraint = Pin | Weld


# --------------------------------------------------------------------------- force elements
@dataclass(frozen=True)
class Spring:
    """A linear spring–damper between point ``a_point`` of ``a`` and ``b_point`` of ``b``.

    Points are in each body's frame as for :class:`Pin` (rigid body: centre of mass frame;
    chain: last link frame with origin at the last joint; ``"world"``: world coordinates).
    With ``ℓ = |p_b - p_a|`` and the unit vector ``n = (p_b - p_a)/ℓ`` the tension is
    ``f = k (ℓ - rest_length) + d ℓ̇`` (``ℓ̇ = nᵀ (v_b - v_a)``); it pulls ``a`` by ``+f n``
    and ``b`` by ``-f n``, i.e. the smooth force ``h += f (W_a - W_b)ᵀ n`` with the points'
    Jacobians ``W`` (a force element of ``h(q, u)``, thesis (3.33)). At ``ℓ = 0`` the
    direction is undefined and the spring exerts no force.

    Parameters
    ----------
    a, b : str
        Body names or ``"world"`` (not both, not the same body).
    a_point, b_point : (float, float)
        Attachment points (m).
    k : float
        Stiffness (N/m), ``>= 0``.
    d : float
        Damping along the line of the points (N s/m), ``>= 0``.
    rest_length : float
        Unstretched length (m), ``>= 0``.
    """

    a: str
    b: str
    a_point: tuple[float, float] = (0.0, 0.0)
    b_point: tuple[float, float] = (0.0, 0.0)
    k: float = 0.0
    d: float = 0.0
    rest_length: float = 0.0

    def __post_init__(self) -> None:
        tag = f"Spring {self.a}/{self.b}"
        object.__setattr__(self, "a_point", _vec2(f"{tag} a_point", self.a_point))
        object.__setattr__(self, "b_point", _vec2(f"{tag} b_point", self.b_point))
        object.__setattr__(self, "k", _check_nonneg(f"{tag} k", self.k))
        object.__setattr__(self, "d", _check_nonneg(f"{tag} d", self.d))
        object.__setattr__(self, "rest_length", _check_nonneg(f"{tag} rest_length",
                                                              self.rest_length))
        if self.a == self.b:
            raise ValueError(f"{tag}: a and b must differ, got a=b={self.a!r}")


@dataclass(frozen=True)
class JointSpring:
    """A torsional spring–damper on joint ``joint`` (0-based) of chain ``body``.

    It adds ``-k (q_j - q0) - d u_j`` to the joint's generalized force (a force element of
    ``h(q, u)``, thesis (3.33)); ``q_j`` is the relative joint angle.

    Parameters
    ----------
    body : str
        Name of a :class:`ChainBody`.
    joint : int
        Joint index, ``0 <= joint < n_dof``.
    k : float
        Stiffness (N m/rad), ``>= 0``.
    d : float
        Damping (N m s/rad), ``>= 0``.
    q0 : float
        Rest angle (rad).
    """

    body: str
    joint: int
    k: float = 0.0
    d: float = 0.0
    q0: float = 0.0

    def __post_init__(self) -> None:
        tag = f"JointSpring {self.body}"
        if isinstance(self.joint, bool) or not isinstance(self.joint, (int, np.integer)) \
                or self.joint < 0:
            raise ValueError(f"{tag} joint must be an integer >= 0, got {self.joint!r}")
        object.__setattr__(self, "joint", int(self.joint))
        object.__setattr__(self, "k", _check_nonneg(f"{tag} k", self.k))
        object.__setattr__(self, "d", _check_nonneg(f"{tag} d", self.d))
        q0 = float(self.q0)
        if not math.isfinite(q0):
            raise ValueError(f"{tag} q0 must be finite, got {self.q0!r}")
        object.__setattr__(self, "q0", q0)


ForceElement = Spring | JointSpring


# --------------------------------------------------------------------------- state
@dataclass(frozen=True)
class State:
    """The state ``(t, q, u)``; ``u = dq/dt`` almost everywhere (``u`` of bounded
    variation with jumps at impacts, thesis App. D.3)."""

    t: float
    q: NDArray[np.float64]
    u: NDArray[np.float64]

    def __post_init__(self) -> None:
        q = np.array(self.q, dtype=float).reshape(-1)
        u = np.array(self.u, dtype=float).reshape(-1)
        object.__setattr__(self, "t", float(self.t))
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "u", u)
        if not math.isfinite(self.t):
            raise ValueError(f"State.t must be finite, got {self.t!r}")
        if not np.all(np.isfinite(q)):
            raise ValueError(f"State.q must be finite, got {q.tolist()}")
        if not np.all(np.isfinite(u)):
            raise ValueError(f"State.u must be finite, got {u.tolist()}")


# --------------------------------------------------------------------------- flat model
class FlatModel(NamedTuple):
    """The model as flat arrays for the compiled kernels (see :mod:`nsmb.geometry`).

    Frames: kind 0 = rigid body (owner = body row), kind 1 = chain link (owner = chain
    row, link index). Points: a frame index (-1 = world) with a local offset and radius.
    Contacts: kind 0 = point vs half-plane, kind 1 = point vs point (circle–circle),
    kind 2 = point vs the edges of a body's polygon (``ct_b`` a row of ``pg``; ``ct_pg`` the
    row ``(polygon of the vertex ct_a or -1 for a circle, role)``, role 1 for the second
    body's corners). Polygons ``pg`` rows ``(frame, first point, number of vertices)``: their
    vertices are consecutive points, counter-clockwise.
    """

    n_u: int
    rb_off: NDArray[np.int64]
    rb_mass: NDArray[np.float64]
    rb_inertia: NDArray[np.float64]
    ch_off: NDArray[np.int64]
    ch_n: NDArray[np.int64]
    ch_len: NDArray[np.float64]
    ch_com: NDArray[np.float64]
    ch_mass: NDArray[np.float64]
    ch_inertia: NDArray[np.float64]
    ch_base: NDArray[np.float64]
    ch_visc: NDArray[np.float64]
    ch_coul: NDArray[np.float64]
    ch_fofs: NDArray[np.float64]
    ch_smooth: NDArray[np.float64]
    ch_rest: NDArray[np.int64]
    fr_kind: NDArray[np.int64]
    fr_owner: NDArray[np.int64]
    fr_link: NDArray[np.int64]
    pt_frame: NDArray[np.int64]
    pt_local: NDArray[np.float64]
    pt_radius: NDArray[np.float64]
    hp_point: NDArray[np.float64]
    hp_normal: NDArray[np.float64]
    ct_kind: NDArray[np.int64]
    ct_a: NDArray[np.int64]
    ct_b: NDArray[np.int64]
    ct_mu: NDArray[np.float64]
    ct_eN: NDArray[np.float64]
    ct_eT: NDArray[np.float64]
    ct_k: NDArray[np.float64]
    ct_d: NDArray[np.float64]
    kv_kind: NDArray[np.int64]
    kv_a: NDArray[np.int64]
    kv_b: NDArray[np.int64]
    kv_k: NDArray[np.float64]
    kv_d: NDArray[np.float64]
    pin_a: NDArray[np.int64]
    pin_b: NDArray[np.int64]
    ang_a: NDArray[np.int64]
    ang_b: NDArray[np.int64]
    ang_val: NDArray[np.float64]
    gravity: NDArray[np.float64]
    #: set-valued joint Coulomb friction (:attr:`ChainBody.joint_coulomb`): the generalised
    #: velocity index of each box row and its torque bound ``τ_c > 0`` (N m)
    jf_dof: NDArray[np.int64]
    jf_tau: NDArray[np.float64]
    #: prescribed velocity of each half-plane (n_hp, 2) and, per contact, its normal and
    #: tangential components ``n·v``, ``t·v`` (0 for contacts not on a half-plane)
    hp_vel: NDArray[np.float64]
    ct_vN: NDArray[np.float64]
    ct_vT: NDArray[np.float64]
    #: harmonic part of each half-plane's path (:class:`HalfPlane`): amplitude (n_hp, 2) and
    #: ``(ω, φ)`` (n_hp, 2)
    hp_amp: NDArray[np.float64]
    hp_wave: NDArray[np.float64]
    #: springs (:class:`Spring`): the two points (rows of ``pt_*``), ``k``, ``d``, rest length
    sp_a: NDArray[np.int64]
    sp_b: NDArray[np.int64]
    sp_k: NDArray[np.float64]
    sp_d: NDArray[np.float64]
    sp_l0: NDArray[np.float64]
    #: joint springs (:class:`JointSpring`): generalized coordinate index, ``k``, ``d``, ``q0``
    js_dof: NDArray[np.int64]
    js_k: NDArray[np.float64]
    js_d: NDArray[np.float64]
    js_q0: NDArray[np.float64]
    #: convex polygons of the bodies (n_pg, 3), and the polygon row of each contact and
    #: compliant contact (n, 2); see the class docstring
    pg: NDArray[np.int64]
    ct_pg: NDArray[np.int64]
    kv_pg: NDArray[np.int64]
    #: the contact group (:class:`ContactGroup`; empty without one): each disk's coordinate
    #: offset and ``(1/m, 1/I, r/I, r)``, the half-planes' points and normals, and
    #: ``(mu, e, x_min, y_min, x_max, y_max)`` of the grid (NaN: the disks' bounding box)
    cg_off: NDArray[np.int64]
    cg_bd: NDArray[np.float64]
    cg_pp: NDArray[np.float64]
    cg_pn: NDArray[np.float64]
    cg_par: NDArray[np.float64]


def _i(a: list) -> NDArray[np.int64]:
    return np.asarray(a, dtype=np.int64).reshape(-1)


def _f(a: list, cols: int = 0) -> NDArray[np.float64]:
    arr = np.asarray(a, dtype=np.float64)
    if cols:
        arr = arr.reshape(-1, cols)
    return arr.reshape(-1) if not cols else arr


@dataclass(frozen=True)
class Model:
    """A planar multibody system with contacts (frozen, picklable; no state).

    Parameters
    ----------
    bodies : tuple of RigidBody | ChainBody
        In coordinate order.
    obstacles : tuple of HalfPlane | FixedCircle
    contacts : tuple of Contact
    compliant : tuple of CompliantContact
    constraints : tuple of Pin | Weld
    forces : tuple of Spring | JointSpring
        Force elements, compiled into the smooth forces ``h(q, u)`` (and, by the
        θ-method's differences, into its Jacobians).
    group : ContactGroup, optional
        Many-body contact among rigid disks and half-planes, run on the engine's sparse
        path; the model then has rigid bodies and half-planes only.
    gravity : (float, float)
        Gravitational acceleration vector (m/s²), default ``(0, -9.81)``.
    name : str
        Free-form label recorded in trajectory metadata.
    """

    bodies: tuple[Body, ...]
    obstacles: tuple[Obstacle, ...] = ()
    contacts: tuple[Contact, ...] = ()
    compliant: tuple[CompliantContact, ...] = ()
    constraints: tuple[Constraint, ...] = ()
    forces: tuple[ForceElement, ...] = ()
    gravity: tuple[float, float] = (0.0, -9.81)
    name: str = ""
    group: ContactGroup | None = None
    _flat: Any = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        for attr in ("bodies", "obstacles", "contacts", "compliant", "constraints", "forces"):
            object.__setattr__(self, attr, tuple(getattr(self, attr)))
        object.__setattr__(self, "gravity", _vec2("gravity", self.gravity))
        if not self.bodies:
            raise ValueError("bodies must contain at least one body, got ()")
        names = [b.name for b in self.bodies] + [o.name for o in self.obstacles]
        seen: set[str] = set()
        for n in names:
            if n in seen or n == WORLD:
                raise ValueError(f"body/obstacle name {n!r} is duplicated or reserved")
            seen.add(n)
        object.__setattr__(self, "_flat", self._build_flat())

    def __getstate__(self) -> dict:
        d = dict(self.__dict__)
        d["_flat"] = None
        return d

    def __setstate__(self, d: dict) -> None:
        self.__dict__.update(d)
        object.__setattr__(self, "_flat", self._build_flat())

    # ----------------------------------------------------------------- layout queries
    @property
    def n_q(self) -> int:
        """Number of generalized coordinates (= number of velocities, planar)."""
        return sum(b.n_dof for b in self.bodies)

    n_u = n_q

    def body_slice(self, name: str) -> slice:
        """Slice of ``q`` (and ``u``) holding the coordinates of body ``name``."""
        off = 0
        for b in self.bodies:
            if b.name == name:
                return slice(off, off + b.n_dof)
            off += b.n_dof
        raise ValueError(f"unknown body name {name!r}")

    @property
    def coordinate_names(self) -> list[str]:
        """One name per coordinate of ``q``: ``body.x``, ``body.y``, ``body.phi`` for a rigid
        body (its centre of mass and angle), ``chain.q1`` … ``chain.qn`` for a chain's
        relative joint angles."""
        names: list[str] = []
        for b in self.bodies:
            if isinstance(b, RigidBody):
                names += [f"{b.name}.x", f"{b.name}.y", f"{b.name}.phi"]
            else:
                names += [f"{b.name}.q{i + 1}" for i in range(b.n_dof)]
        return names

    @property
    def coordinate_units(self) -> list[str]:
        """The unit of each coordinate of ``q`` (``m`` or ``rad``); velocities per second."""
        units: list[str] = []
        for b in self.bodies:
            units += ["m", "m", "rad"] if isinstance(b, RigidBody) else ["rad"] * b.n_dof
        return units

    def body(self, name: str) -> Body:
        for b in self.bodies:
            if b.name == name:
                return b
        raise ValueError(f"unknown body name {name!r}")

    @property
    def contact_labels(self) -> list[str]:
        """One label per contact point (``a/b#k`` for expanded box/segment corners)."""
        return list(self._labels)

    @property
    def n_contacts(self) -> int:
        return len(self._labels)

    @property
    def n_bilateral(self) -> int:
        return sum(3 if isinstance(c, Weld) else 2 for c in self.constraints)

    @property
    def n_joint_friction(self) -> int:
        """Box rows of set-valued joint Coulomb friction (joints with ``τ_c > 0``)."""
        return int(self._flat.jf_dof.shape[0])

    @property
    def joint_friction_dofs(self) -> list[int]:
        """The generalised velocity index of each joint friction row (its column order)."""
        return [int(i) for i in self._flat.jf_dof]

    def flatten(self) -> FlatModel:
        """The flat-array form used by the compiled kernels."""
        return self._flat

    # ----------------------------------------------------------------- flattening
    def _build_flat(self) -> FlatModel:
        rb_off, rb_mass, rb_inertia = [], [], []
        ch_rows: list[ChainBody] = []
        ch_off = []
        fr_kind, fr_owner, fr_link = [], [], []
        body_frame: dict[str, int] = {}
        body_points: dict[str, list[int]] = {}
        body_poly: dict[str, int] = {}
        pg_rows: list[tuple[int, int, int]] = []
        pt_frame, pt_local, pt_radius = [], [], []

        def add_point(frame: int, local: tuple[float, float], radius: float) -> int:
            pt_frame.append(frame)
            pt_local.append(local)
            pt_radius.append(radius)
            return len(pt_frame) - 1

        off = 0
        for b in self.bodies:
            if isinstance(b, RigidBody):
                rb_off.append(off)
                rb_mass.append(b.mass)
                rb_inertia.append(b.inertia)
                fr_kind.append(0)
                fr_owner.append(len(rb_off) - 1)
                fr_link.append(0)
                f = len(fr_kind) - 1
                body_frame[b.name] = f
                body_points[b.name] = ([add_point(f, loc, r) for loc, r in b.shape.points()]
                                       if b.shape is not None else [])
                if b.shape is not None and getattr(b.shape, "is_polygon", lambda: False)():
                    body_poly[b.name] = len(pg_rows)
                    pg_rows.append((f, body_points[b.name][0], len(body_points[b.name])))
            elif isinstance(b, ChainBody):
                ch_rows.append(b)
                ch_off.append(off)
                n = b.n_dof
                for link in range(n):
                    fr_kind.append(1)
                    fr_owner.append(len(ch_rows) - 1)
                    fr_link.append(link)
                f = len(fr_kind) - 1
                body_frame[b.name] = f
                L = np.asarray(b.chain.lengths, dtype=float)
                tip = b.tip_offset if b.tip_offset is not None else (float(L[-1]), 0.0)
                body_points[b.name] = [add_point(f, tip, b.tip_radius)]
            else:
                raise ValueError(f"unsupported body type {type(b).__name__} for {b!r}")
            off += b.n_dof

        nmax = max([b.n_dof for b in ch_rows], default=1)
        ch_len = np.zeros((len(ch_rows), nmax))
        ch_com = np.zeros_like(ch_len)
        ch_mass = np.zeros_like(ch_len)
        ch_inertia = np.zeros_like(ch_len)
        ch_visc = np.zeros_like(ch_len)
        ch_coul = np.zeros_like(ch_len)
        ch_fofs = np.zeros_like(ch_len)
        ch_smooth = np.zeros(len(ch_rows))
        ch_rest = np.ones(len(ch_rows), dtype=np.int64)
        ch_base = np.zeros((len(ch_rows), 2))
        jf_dof, jf_tau = [], []
        for i, b in enumerate(ch_rows):
            n = b.n_dof
            for j, tc in enumerate(b.joint_coulomb or ()):
                if tc > 0.0:
                    jf_dof.append(ch_off[i] + j)
                    jf_tau.append(tc)
            ch_len[i, :n] = np.asarray(b.chain.lengths, dtype=float)
            ch_com[i, :n] = np.asarray(b.chain.com, dtype=float)
            ch_mass[i, :n] = np.asarray(b.chain.masses, dtype=float)
            ch_inertia[i, :n] = np.asarray(b.chain.inertias, dtype=float)
            v, cu, of, sm, rest = b.friction_arrays()
            ch_visc[i, :n], ch_coul[i, :n], ch_fofs[i, :n] = v, cu, of
            ch_smooth[i], ch_rest[i] = sm, int(rest)
            cg = getattr(b.chain, "gravity", None)
            if cg is not None and (abs(float(cg) + self.gravity[1]) > 1e-12
                                   or self.gravity[0] != 0.0):
                raise ValueError(f"{b.name}.chain.gravity={cg!r} differs from the model "
                                 f"gravity {self.gravity!r} (chains use the model's gravity)")
            ch_base[i] = _vec2(f"{b.name}.chain.base", b.chain.base)

        hp_point, hp_normal, hp_vel, hp_amp, hp_wave = [], [], [], [], []
        obstacle_ref: dict[str, tuple[str, int]] = {}
        for o in self.obstacles:
            if isinstance(o, HalfPlane):
                hp_point.append(o.point)
                hp_normal.append(o.normal)
                hp_vel.append(o.velocity)
                hp_amp.append(o.amplitude)
                hp_wave.append((o.angular_frequency, o.phase))
                obstacle_ref[o.name] = ("plane", len(hp_point) - 1)
            elif isinstance(o, FixedCircle):
                obstacle_ref[o.name] = ("point", add_point(-1, o.center, o.radius))
            else:
                raise ValueError(f"unsupported obstacle type {type(o).__name__}")

        def pairs(a: str, b: str, what: str) -> list[tuple[int, int, int, str, int, int]]:
            if a not in body_points:
                raise ValueError(f"{what} {a}/{b}: a={a!r} is not a body name")
            pa = body_points[a]
            if not pa:
                raise ValueError(f"{what} {a}/{b}: body {a!r} has no contact shape")
            if b in obstacle_ref:
                kind_s, idx = obstacle_ref[b]
                kind = 0 if kind_s == "plane" else 1
                pbs = [idx]
            elif b in body_points:
                if b == a:
                    raise ValueError(f"{what} {a}/{b}: a body cannot contact itself")
                if b in body_poly:
                    # points of a vs the edges of b; corners of b vs the edges of a
                    va = body_poly.get(a, -1)
                    out2 = []
                    for k, p in enumerate(pa):
                        label = f"{a}/{b}" if len(pa) == 1 else f"{a}/{b}#{k}"
                        out2.append((2, p, body_poly[b], label, va, 0))
                    if a in body_poly:
                        for k, p in enumerate(body_points[b]):
                            out2.append((2, p, body_poly[a], f"{a}/{b}#b{k}", body_poly[b], 1))
                    else:
                        # the corners of b against the circles of a (circle–corner)
                        circles = [p for p in pa if pt_radius[p] > 0.0]
                        for j, c in enumerate(circles):
                            for k, p in enumerate(body_points[b]):
                                tag = f"#b{k}" if len(circles) == 1 else f"#b{k}.{j}"
                                out2.append((1, p, c, f"{a}/{b}{tag}", -1, 0))
                    return out2
                kind = 1
                pbs = body_points[b]
                if len(pbs) != 1 or pt_radius[pbs[0]] <= 0.0:
                    raise ValueError(f"{what} {a}/{b}: b={b!r} must be a box, a "
                                     "disk/fingertip (circle–circle) or an obstacle")
            else:
                raise ValueError(f"{what} {a}/{b}: b={b!r} is not a body or obstacle name")
            out = []
            for k, p in enumerate(pa):
                for q in pbs:
                    label = f"{a}/{b}" if len(pa) == 1 else f"{a}/{b}#{k}"
                    out.append((kind, p, q, label, -1, 0))
            return out

        ct_kind, ct_a, ct_b, ct_mu, ct_eN, ct_eT, labels = [], [], [], [], [], [], []
        ct_k, ct_d, ct_pg, ct_vN, ct_vT = [], [], [], [], []
        for c in self.contacts:
            for kind, p, q, label, vpg, role in pairs(c.a, c.b, "contact"):
                vn = vt = 0.0
                if kind == 0:
                    (nx, ny), (vx, vy) = hp_normal[q], hp_vel[q]
                    vn, vt = nx * vx + ny * vy, -ny * vx + nx * vy
                ct_vN.append(vn)
                ct_vT.append(vt)
                ct_pg.append((vpg, role))
                ct_kind.append(kind)
                ct_a.append(p)
                ct_b.append(q)
                ct_mu.append(c.mu)
                ct_eN.append(c.e_N)
                ct_eT.append(c.e_T)
                ct_k.append(c.k)
                ct_d.append(c.d)
                labels.append(label)
        object.__setattr__(self, "_labels", tuple(labels))

        kv_kind, kv_a, kv_b, kv_k, kv_d, kv_labels, kv_pg = [], [], [], [], [], [], []
        for c in self.compliant:
            for kind, p, q, label, vpg, role in pairs(c.a, c.b, "compliant contact"):
                if kind == 0 and (hp_vel[q] != (0.0, 0.0) or hp_amp[q] != (0.0, 0.0)):
                    raise ValueError(f"compliant contact {c.a}/{c.b}: b={c.b!r} moves "
                                     f"(velocity {hp_vel[q]!r}, amplitude {hp_amp[q]!r}); a "
                                     "CompliantContact needs a fixed obstacle (use "
                                     "Contact(..., k=..., d=...))")
                kv_pg.append((vpg, role))
                kv_kind.append(kind)
                kv_a.append(p)
                kv_b.append(q)
                kv_k.append(c.k)
                kv_d.append(c.d)
                kv_labels.append(label)
        object.__setattr__(self, "_kv_labels", tuple(kv_labels))

        def frame_of(name: str) -> int:
            if name == WORLD:
                return -1
            if name not in body_frame:
                raise ValueError(f"constraint body {name!r} is not a body name (or 'world')")
            return body_frame[name]

        pin_a, pin_b, ang_a, ang_b, ang_val = [], [], [], [], []
        for c in self.constraints:
            fa, fb = frame_of(c.a), frame_of(c.b)
            if fa == fb:
                raise ValueError(f"constraint {c.a}/{c.b} joins a body to itself")
            pin_a.append(add_point(fa, c.a_point, 0.0))
            pin_b.append(add_point(fb, c.b_point, 0.0))
            if isinstance(c, Weld):
                ang_a.append(fa)
                ang_b.append(fb)
                ang_val.append(float(c.angle))

        sp_a, sp_b, sp_k, sp_d, sp_l0 = [], [], [], [], []
        js_dof, js_k, js_d, js_q0 = [], [], [], []
        for e in self.forces:
            if isinstance(e, Spring):
                if e.a == WORLD and e.b == WORLD:
                    raise ValueError(f"Spring {e.a}/{e.b}: a and b cannot both be 'world'")
                for nm, fld in ((e.a, "a"), (e.b, "b")):
                    if nm != WORLD and nm not in body_frame:
                        raise ValueError(f"Spring {e.a}/{e.b}: {fld}={nm!r} is not a body "
                                         "name (or 'world')")
                sp_a.append(add_point(frame_of(e.a), e.a_point, 0.0))
                sp_b.append(add_point(frame_of(e.b), e.b_point, 0.0))
                sp_k.append(e.k)
                sp_d.append(e.d)
                sp_l0.append(e.rest_length)
            elif isinstance(e, JointSpring):
                body = next((b for b in self.bodies if b.name == e.body), None)
                if not isinstance(body, ChainBody):
                    raise ValueError(f"JointSpring body={e.body!r} is not a chain body name")
                if e.joint >= body.n_dof:
                    raise ValueError(f"JointSpring {e.body} joint must be < {body.n_dof}, "
                                     f"got {e.joint!r}")
                js_dof.append(self.body_slice(e.body).start + e.joint)
                js_k.append(e.k)
                js_d.append(e.d)
                js_q0.append(e.q0)
            else:
                raise ValueError(f"unsupported force element {type(e).__name__}: {e!r}")

        return FlatModel(
            n_u=int(off),
            rb_off=_i(rb_off), rb_mass=_f(rb_mass), rb_inertia=_f(rb_inertia),
            ch_off=_i(ch_off), ch_n=_i([b.n_dof for b in ch_rows]),
            ch_len=ch_len, ch_com=ch_com, ch_mass=ch_mass, ch_inertia=ch_inertia,
            ch_base=ch_base, ch_visc=ch_visc, ch_coul=ch_coul, ch_fofs=ch_fofs,
            ch_smooth=ch_smooth, ch_rest=ch_rest,
            fr_kind=_i(fr_kind), fr_owner=_i(fr_owner), fr_link=_i(fr_link),
            pt_frame=_i(pt_frame), pt_local=_f(pt_local, 2), pt_radius=_f(pt_radius),
            hp_point=_f(hp_point, 2), hp_normal=_f(hp_normal, 2),
            hp_vel=_f(hp_vel, 2), ct_vN=_f(ct_vN), ct_vT=_f(ct_vT), hp_amp=_f(hp_amp, 2),
            hp_wave=_f(hp_wave, 2),
            ct_kind=_i(ct_kind), ct_a=_i(ct_a), ct_b=_i(ct_b),
            ct_mu=_f(ct_mu), ct_eN=_f(ct_eN), ct_eT=_f(ct_eT), ct_k=_f(ct_k), ct_d=_f(ct_d),
            kv_kind=_i(kv_kind), kv_a=_i(kv_a), kv_b=_i(kv_b), kv_k=_f(kv_k), kv_d=_f(kv_d),
            pin_a=_i(pin_a), pin_b=_i(pin_b),
            ang_a=_i(ang_a), ang_b=_i(ang_b), ang_val=_f(ang_val),
            gravity=np.asarray(self.gravity, dtype=np.float64),
            jf_dof=_i(jf_dof), jf_tau=_f(jf_tau),
            sp_a=_i(sp_a), sp_b=_i(sp_b), sp_k=_f(sp_k), sp_d=_f(sp_d), sp_l0=_f(sp_l0),
            js_dof=_i(js_dof), js_k=_f(js_k), js_d=_f(js_d), js_q0=_f(js_q0),
            pg=np.asarray(pg_rows, dtype=np.int64).reshape(-1, 3),
            ct_pg=np.asarray(ct_pg, dtype=np.int64).reshape(-1, 2),
            kv_pg=np.asarray(kv_pg, dtype=np.int64).reshape(-1, 2),
            **self._flat_group(),
        )

    def _flat_group(self) -> dict[str, NDArray]:
        """The ``cg_*`` arrays of :class:`FlatModel` (validates the group)."""
        g = self.group
        if g is None:
            return {"cg_off": _i([]), "cg_bd": _f([], 4), "cg_pp": _f([], 2),
                    "cg_pn": _f([], 2), "cg_par": _f([])}
        if not isinstance(g, ContactGroup):
            raise ValueError(f"group must be a ContactGroup, got {type(g).__name__}")
        for f in ("contacts", "compliant", "constraints", "forces"):
            if getattr(self, f):
                raise ValueError(f"a model with a ContactGroup (the sparse path) has rigid "
                                 f"bodies and half-planes only, got {f}={getattr(self, f)!r}")
        for b in self.bodies:
            if not isinstance(b, RigidBody):
                raise ValueError(f"the sparse path of a ContactGroup needs rigid bodies, got "
                                 f"the {type(b).__name__} {b.name!r}")
        off, bd, pp, pn = [], [], [], []
        starts = np.cumsum([0] + [b.n_dof for b in self.bodies])
        by_name = {b.name: (b, int(o)) for b, o in zip(self.bodies, starts, strict=False)}
        for name in g.bodies:
            b, start = by_name.get(name, (None, 0))
            if b is None or not isinstance(b.shape, Disk):
                raise ValueError(f"ContactGroup bodies must be RigidBody names with a Disk "
                                 f"shape, got {name!r}")
            r = b.shape.radius
            if not r > 0.0:
                raise ValueError(f"ContactGroup bodies need a disk radius > 0, got {name!r} "
                                 f"with radius {r!r}")
            off.append(start)
            bd.append((1.0 / b.mass, 1.0 / b.inertia, r / b.inertia, r))
        planes = {o.name: o for o in self.obstacles if isinstance(o, HalfPlane)}
        for name in g.planes:
            o = planes.get(name)
            if o is None or o.velocity != (0.0, 0.0) or o.amplitude != (0.0, 0.0):
                raise ValueError(f"ContactGroup planes must be names of fixed HalfPlanes, "
                                 f"got {name!r}")
            pp.append(o.point)
            pn.append(o.normal)
        box = g.grid if g.grid is not None else (math.nan,) * 4
        return {"cg_off": _i(off), "cg_bd": _f(bd, 4), "cg_pp": _f(pp, 2), "cg_pn": _f(pn, 2),
                "cg_par": _f([g.mu, g.e, *box])}

    # ----------------------------------------------------------------- convenience
    def validate_state(self, state: State) -> None:
        """Raise ``ValueError`` if ``state`` does not fit this model."""
        if state.q.shape != (self.n_q,):
            raise ValueError(f"State.q must have {self.n_q} entries, got {state.q.size}")
        if state.u.shape != (self.n_u,):
            raise ValueError(f"State.u must have {self.n_u} entries, got {state.u.size}")
