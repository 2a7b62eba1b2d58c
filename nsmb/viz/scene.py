"""The visual description of a scene: bodies with shapes, poses from q, contact frames.

A :class:`VisualScene` is what the replay needs from a model and nothing more:
for each body its visual shapes (:mod:`nsmb.viz.shapes`) and a *pose source*
that maps the generalized coordinates ``q`` to the body's world pose; for each
contact a *contact geometry* that maps ``q`` to the contact point, the normal
``n`` and the tangent(s). It is built from an engine model by
:func:`nsmb.viz.from_model.visual_scene` and can also be written by hand.

Force convention for the impulse arrows: contact ``k`` between body ``a`` and
body ``b`` has its normal pointing from ``b`` towards ``a``, and the contact
impulse acting on ``a`` is ``Λ_N n + Λ_T t`` (thesis (3.39): ``W_N Λ_N + W_T Λ_T``
restricted to body ``a``); planar tangents are ``t = R_90 n`` (``n`` turned by +90°).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.viz.shapes import Shape
from nsmb.viz.transforms import align_z, from_rp, planar_pose, quat_to_matrix, rot_z

F64 = NDArray[np.float64]


def _idx(name: str, value, nq: int) -> None:
    if value is None:
        return
    for i in np.atleast_1d(value):
        if not (0 <= int(i) < nq):
            raise ValueError(f"{name} index {int(i)} is out of range for q of length {nq}")


# --------------------------------------------------------------------------- poses
@dataclass(frozen=True, eq=False)
class FixedPose:
    """A constant world pose (obstacles, walls, the ceiling)."""

    T: F64 = field(default_factory=lambda: np.eye(4))

    def __post_init__(self):
        T = np.asarray(self.T, dtype=np.float64)
        if T.shape != (4, 4):
            raise ValueError(f"FixedPose.T must be 4x4, got shape {T.shape}")
        object.__setattr__(self, "T", T)

    def pose(self, q: F64) -> F64:
        return self.T

    def check(self, nq: int) -> None:
        return None


@dataclass(frozen=True)
class PlanarPose:
    """Planar rigid body with position ``q[ix], q[iy]`` and angle ``q[iphi]`` (or none)."""

    ix: int
    iy: int
    iphi: int | None = None

    def pose(self, q: F64) -> F64:
        phi = 0.0 if self.iphi is None else q[self.iphi]
        return planar_pose(q[self.ix], q[self.iy], phi)

    def check(self, nq: int) -> None:
        _idx("PlanarPose", [self.ix, self.iy], nq)
        _idx("PlanarPose.iphi", self.iphi, nq)


@dataclass(frozen=True)
class PlanarChainPose:
    """Frame of link ``link`` of a planar revolute chain with relative joint angles.

    The chain starts at ``base`` with the first joint angle measured from +x
    (plus ``base_angle``); ``q_index[j]`` is the coordinate of joint ``j``. The
    link frame sits at joint ``link`` with x along the link (robots contract:
    ``planar_fk``).
    """

    base: tuple[float, float]
    lengths: tuple[float, ...]
    q_index: tuple[int, ...]
    link: int
    base_angle: float = 0.0

    def __post_init__(self):
        if len(self.lengths) != len(self.q_index):
            raise ValueError(f"lengths ({len(self.lengths)}) and q_index ({len(self.q_index)}) "
                             "must have the same length")
        if not 0 <= self.link < len(self.lengths):
            raise ValueError(f"link must be in [0, {len(self.lengths)}), got {self.link}")

    def pose(self, q: F64) -> F64:
        x, y = float(self.base[0]), float(self.base[1])
        th = self.base_angle
        for j in range(self.link):
            th += q[self.q_index[j]]
            x += self.lengths[j] * np.cos(th)
            y += self.lengths[j] * np.sin(th)
        th += q[self.q_index[self.link]]
        return planar_pose(x, y, th)

    def check(self, nq: int) -> None:
        _idx("PlanarChainPose.q_index", list(self.q_index), nq)


@dataclass(frozen=True)
class SpatialPose:
    """Spatial rigid body: position ``q[ipos]`` and unit quaternion ``q[iquat]`` (w, x, y, z)."""

    ipos: tuple[int, int, int]
    iquat: tuple[int, int, int, int] | None = None

    def pose(self, q: F64) -> F64:
        T = np.eye(4)
        T[:3, 3] = q[list(self.ipos)]
        if self.iquat is not None:
            T[:3, :3] = quat_to_matrix(q[list(self.iquat)])
        return T

    def check(self, nq: int) -> None:
        _idx("SpatialPose.ipos", list(self.ipos), nq)
        _idx("SpatialPose.iquat", None if self.iquat is None else list(self.iquat), nq)


@dataclass(frozen=True, eq=False)
class JointPose:
    """A 1-DOF joint: a frame ``T`` moved by ``q[index]`` (times ``scale``).

    ``kind="prismatic"``: translation ``scale·q`` along the frame's x axis;
    ``kind="revolute"``: rotation ``scale·q`` (rad) about the frame's z axis.
    Used for schematics of single-axis devices (teleoperation master/slave axes).
    """

    T: F64
    index: int
    kind: str = "prismatic"
    scale: float = 1.0

    def __post_init__(self):
        T = np.asarray(self.T, dtype=np.float64)
        if T.shape != (4, 4):
            raise ValueError(f"JointPose.T must be 4x4, got shape {T.shape}")
        object.__setattr__(self, "T", T)
        if self.kind not in ("prismatic", "revolute"):
            raise ValueError(f"JointPose.kind must be 'prismatic' or 'revolute', got "
                             f"{self.kind!r}")
        if not np.isfinite(self.scale):
            raise ValueError(f"JointPose.scale must be finite, got {self.scale!r}")

    def pose(self, q: F64) -> F64:
        s = self.scale * float(q[self.index])
        if self.kind == "revolute":
            return self.T @ rot_z(s)
        M = self.T.copy()
        M[:3, 3] += s * self.T[:3, 0]
        return M

    def check(self, nq: int) -> None:
        _idx("JointPose.index", self.index, nq)


def _chain_frame(joints: F64, base: F64, q_index, frame: int, kind: str, tool, q) -> F64:
    """Frame ``frame`` of the chain (times ``tool``), or the ``"segment"`` frame from its
    origin towards the next frame's origin (:class:`SerialChainPose`, :class:`ChainPose`)."""
    from nsmb.robots.kernels import serial_fk

    T = np.empty((joints.shape[0] + 1, 4, 4))
    serial_fk(joints, base, np.asarray(q, dtype=np.float64)[list(q_index)], T)
    if kind == "frame":
        return T[frame] @ tool if tool is not None else T[frame]
    p0, p1 = T[frame, :3, 3], T[frame + 1, :3, 3]
    return from_rp(align_z(p1 - p0), p0)


@dataclass(frozen=True, eq=False)
class SerialChainPose:
    """A frame of a Denavit–Hartenberg serial chain, as data (serializable).

    ``dh`` is the chain's ``(n, 4)`` table ``[a, alpha, d, theta_offset]`` (standard, or
    modified with ``modified=True``), ``base`` its 4×4 base frame, ``q[q_index[j]]`` joint
    ``j``; the frames are those of :func:`nsmb.robots.kernels.serial_fk`
    (``[base, T_1, ..., T_n]``). ``kind="frame"``: frame ``frame`` of the chain, times
    ``tool`` when given (e.g. the end effector ``T_n @ tool``). ``kind="segment"``: a frame
    at the origin of frame ``frame`` whose z axis points at the origin of frame
    ``frame + 1``, so a :class:`~nsmb.viz.shapes.Capsule` of that length draws the link
    between consecutive joint origins.
    """

    dh: F64
    base: F64
    q_index: tuple[int, ...]
    frame: int
    kind: str = "frame"
    modified: bool = False
    tool: F64 | None = None

    def __post_init__(self):
        dh = np.array(self.dh, dtype=np.float64)
        if dh.ndim != 2 or dh.shape[1] != 4:
            raise ValueError(f"SerialChainPose.dh must be (n, 4), got shape {dh.shape}")
        base = np.array(self.base, dtype=np.float64)
        if base.shape != (4, 4):
            raise ValueError(f"SerialChainPose.base must be 4x4, got shape {base.shape}")
        n = dh.shape[0]
        if len(self.q_index) != n:
            raise ValueError(f"SerialChainPose.q_index has {len(self.q_index)} entries for "
                             f"{n} joints")
        if self.kind not in ("frame", "segment"):
            raise ValueError(f"SerialChainPose.kind must be 'frame' or 'segment', got "
                             f"{self.kind!r}")
        top = n - 1 if self.kind == "segment" else n
        if not 0 <= self.frame <= top:
            raise ValueError(f"SerialChainPose.frame must be in [0, {top}] for kind "
                             f"{self.kind!r}, got {self.frame}")
        object.__setattr__(self, "dh", dh)
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "q_index", tuple(int(i) for i in self.q_index))
        if self.tool is not None:
            tool = np.array(self.tool, dtype=np.float64)
            if tool.shape != (4, 4):
                raise ValueError(f"SerialChainPose.tool must be 4x4, got shape {tool.shape}")
            object.__setattr__(self, "tool", tool)

    def pose(self, q: F64) -> F64:
        from nsmb.robots.serial import dh_joints

        dh = self.dh
        joints = np.array(dh_joints(dh[:, 0], dh[:, 1], dh[:, 2], dh[:, 3], self.modified))
        return _chain_frame(joints, self.base, self.q_index, self.frame, self.kind, self.tool, q)

    def check(self, nq: int) -> None:
        _idx("SerialChainPose.q_index", list(self.q_index), nq)


@dataclass(frozen=True, eq=False)
class ChainPose:
    """A frame of any :class:`~nsmb.robots.SerialChain` (DH, placements or URDF), as data.

    ``joints`` is the chain's joint table (:attr:`SerialChain.joints`), ``base`` its 4×4
    base frame, ``q[q_index[j]]`` joint ``j``; ``frame``, ``kind`` and ``tool`` as in
    :class:`SerialChainPose` (frames of :func:`nsmb.robots.kernels.serial_fk`).
    """

    joints: F64
    base: F64
    q_index: tuple[int, ...]
    frame: int
    kind: str = "frame"
    tool: F64 | None = None

    def __post_init__(self):
        from nsmb.robots.serial import JOINT_WIDTH

        joints = np.array(self.joints, dtype=np.float64)
        if joints.ndim != 2 or joints.shape[1] != JOINT_WIDTH:
            raise ValueError(f"ChainPose.joints must be (n, {JOINT_WIDTH}), got shape "
                             f"{joints.shape}")
        base = np.array(self.base, dtype=np.float64)
        if base.shape != (4, 4):
            raise ValueError(f"ChainPose.base must be 4x4, got shape {base.shape}")
        n = joints.shape[0]
        if len(self.q_index) != n:
            raise ValueError(f"ChainPose.q_index has {len(self.q_index)} entries for {n} joints")
        if self.kind not in ("frame", "segment"):
            raise ValueError(f"ChainPose.kind must be 'frame' or 'segment', got {self.kind!r}")
        top = n - 1 if self.kind == "segment" else n
        if not 0 <= self.frame <= top:
            raise ValueError(f"ChainPose.frame must be in [0, {top}] for kind {self.kind!r}, "
                             f"got {self.frame}")
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "q_index", tuple(int(i) for i in self.q_index))
        if self.tool is not None:
            tool = np.array(self.tool, dtype=np.float64)
            if tool.shape != (4, 4):
                raise ValueError(f"ChainPose.tool must be 4x4, got shape {tool.shape}")
            object.__setattr__(self, "tool", tool)

    @classmethod
    def of(cls, chain, q_index, frame: int, kind: str = "frame", tool: bool = False):
        """The pose of ``chain``'s frame ``frame`` (with its tool transform if ``tool``)."""
        return cls(chain.joints, chain.base, tuple(q_index), frame, kind,
                   chain.tool if tool else None)

    def pose(self, q: F64) -> F64:
        return _chain_frame(self.joints, self.base, self.q_index, self.frame, self.kind,
                            self.tool, q)

    def check(self, nq: int) -> None:
        _idx("ChainPose.q_index", list(self.q_index), nq)


@dataclass(frozen=True, eq=False)
class FunctionPose:
    """Any pose map ``fn(q) -> 4×4`` (e.g. forward kinematics of a 6-DOF arm's link)."""

    fn: Callable[[F64], ArrayLike]

    def pose(self, q: F64) -> F64:
        return np.asarray(self.fn(q), dtype=np.float64)

    def check(self, nq: int) -> None:
        return None


PoseSource = (FixedPose | PlanarPose | PlanarChainPose | SpatialPose | JointPose
              | SerialChainPose | ChainPose | FunctionPose)


# --------------------------------------------------------------------------- bodies
@dataclass(frozen=True, eq=False)
class Visual:
    """One shape attached to a body, at ``offset`` (4×4, body frame), with a colour."""

    shape: Shape
    color: int = 0x8899AA
    offset: F64 = field(default_factory=lambda: np.eye(4))
    opacity: float = 1.0

    def __post_init__(self):
        off = np.asarray(self.offset, dtype=np.float64)
        if off.shape != (4, 4):
            raise ValueError(f"Visual.offset must be 4x4, got shape {off.shape}")
        object.__setattr__(self, "offset", off)
        if not 0.0 < self.opacity <= 1.0:
            raise ValueError(f"opacity must be in (0, 1], got {self.opacity}")


@dataclass(frozen=True, eq=False)
class VisualBody:
    """A named body: its visuals and where it is for a given ``q``.

    ``frame_camera=False`` leaves the body out of the camera framing (large
    static surfaces such as the ground).
    """

    name: str
    visuals: tuple[Visual, ...]
    source: PoseSource
    frame_camera: bool = True

    def __post_init__(self):
        if not self.name or "/" in self.name:
            raise ValueError(f"body name must be non-empty and contain no '/', got {self.name!r}")


# --------------------------------------------------------------------------- contacts
@dataclass(frozen=True, eq=False)
class PointPlaneContact:
    """A point (or sphere/disk of ``radius``) on body ``a`` against a plane on body ``b``.

    ``point`` is in ``a``'s frame; ``plane_point`` and ``plane_normal`` in ``b``'s
    frame (``b=None``: the world). Normal: the plane normal (from ``b`` to ``a``).
    """

    a: str
    b: str | None
    point: tuple[float, float, float]
    plane_point: tuple[float, float, float]
    plane_normal: tuple[float, float, float]
    radius: float = 0.0


@dataclass(frozen=True, eq=False)
class CircleCircleContact:
    """Two circles/spheres: centre ``center_a`` (radius ``radius_a``) on ``a`` and one on ``b``.

    Normal from ``b``'s centre to ``a``'s centre; the point is on ``b``'s surface.
    """

    a: str
    b: str | None
    center_a: tuple[float, float, float]
    radius_a: float
    center_b: tuple[float, float, float]
    radius_b: float


@dataclass(frozen=True, eq=False)
class PointPolygonContact:
    """A point (or circle of ``radius``) on body ``a`` against the edges of body ``b``'s
    convex polygon: the engine's vertex–edge contact (:func:`nsmb.geometry.polygon_kinematics`).

    ``point`` is in ``a``'s frame, ``vertices`` (counter-clockwise) in ``b``'s frame.
    ``a_vertices`` is ``a``'s own polygon when ``point`` is its vertex ``vertex`` (its normal
    cone picks the edge), empty for a circle; ``role`` 1 marks ``b``'s corners against
    ``a``'s edges. ``edge_margin``, ``cone_slack`` and ``inactive_gap`` are the engine's
    :data:`nsmb.model.EDGE_MARGIN`, :data:`~nsmb.model.CONE_SLACK`,
    :data:`~nsmb.model.INACTIVE_GAP`.
    """

    a: str
    b: str | None
    point: tuple[float, float, float]
    radius: float
    vertices: tuple
    a_vertices: tuple = ()
    vertex: int = -1
    role: int = 0
    edge_margin: float = 1e-3
    cone_slack: float = 0.3
    inactive_gap: float = 1e3

    def frame(self, Ta: F64, Tb: F64) -> tuple[float, F64, F64]:
        """``(g_N, contact point on b, normal)`` for the world poses ``Ta``, ``Tb`` (4×4);
        an inactive row gives ``inactive_gap``, the point of ``a`` and ``+y``."""
        pa = Ta[:2, :2] @ np.asarray(self.point[:2], float) + Ta[:2, 3]
        V = np.asarray(self.vertices, float)[:, :2] @ Tb[:2, :2].T + Tb[:2, 3]
        cone = None
        if len(self.a_vertices):
            A = np.asarray(self.a_vertices, float)[:, :2]
            k, na = self.vertex, len(A)
            def out_normal(e):
                e = Ta[:2, :2] @ e
                return np.array([e[1], -e[0]]) / np.linalg.norm(e)
            cone = (out_normal(A[k] - A[(k - 1) % na]), out_normal(A[(k + 1) % na] - A[k]))
        best, dmax, pick = -np.inf, -np.inf, None
        for j in range(len(V)):
            e = V[(j + 1) % len(V)] - V[j]
            el = float(np.linalg.norm(e))
            n = np.array([e[1], -e[0]]) / el
            d = float(n @ (pa - V[j]))
            dmax = max(dmax, d)
            if cone is not None:
                c1, c2 = cone
                m = -n
                if (c1[0] * m[1] - c1[1] * m[0] < -self.cone_slack
                        or m[0] * c2[1] - m[1] * c2[0] < -self.cone_slack
                        or m @ (c1 + c2) <= 0.0):
                    continue
            if d > best:
                best, pick = d, (n, V[j], el)
        ok = pick is not None
        if ok:
            n, v, el = pick
            m = self.edge_margin * el
            s = float(np.array([-n[1], n[0]]) @ (pa - v))
            ok = best >= dmax - m and (-m <= s <= el + m if self.role == 0 else m <= s <= el - m)
        if not ok:
            return self.inactive_gap, np.array([pa[0], pa[1], 0.0]), np.array([0.0, 1.0, 0.0])
        p = pa - best * n
        return best - self.radius, np.array([p[0], p[1], 0.0]), np.array([n[0], n[1], 0.0])


ContactGeometry = PointPlaneContact | CircleCircleContact | PointPolygonContact


@dataclass(frozen=True, eq=False)
class VisualScene:
    """Everything the replay draws: bodies, contact geometry, planar or spatial.

    Parameters
    ----------
    name : str
        Scene (problem) name, shown in the viewer.
    bodies : tuple of VisualBody
    contacts : tuple of contact geometries, ordered as the trajectory's contact columns.
    planar : bool
        Planar scenes are drawn in the x–y plane, viewed from +z with y up.
    contact_names : tuple of str, optional
    camera_dir : (3,) tuple, optional
        Spatial scenes: world direction from the scene centre to the camera
        (default ``(1, -1.4, 0.8)``).
    caption : str, optional
        What the drawing is (shown under the title of the HTML legend and the GIF),
        e.g. "schematic of the modelled axes, not CAD".
    playback_speed : float, optional
        Suggested simulated seconds per playback second when the caller gives none
        (long studies such as a 300 s teleoperation run).
    """

    name: str
    bodies: tuple[VisualBody, ...]
    contacts: tuple[ContactGeometry, ...] = ()
    planar: bool = True
    contact_names: tuple[str, ...] = ()
    camera_dir: tuple[float, float, float] | None = None
    caption: str = ""
    playback_speed: float | None = None

    def __post_init__(self):
        if self.playback_speed is not None and not (np.isfinite(self.playback_speed)
                                                    and self.playback_speed > 0):
            raise ValueError(f"playback_speed must be positive, got {self.playback_speed!r}")
        names = [b.name for b in self.bodies]
        if len(set(names)) != len(names):
            raise ValueError(f"body names must be unique, got {names}")
        for k, c in enumerate(self.contacts):
            for end in (c.a, c.b):
                if end is not None and end not in names:
                    raise ValueError(f"contact {k} refers to unknown body {end!r}")
        if self.contact_names and len(self.contact_names) != len(self.contacts):
            raise ValueError(f"contact_names has {len(self.contact_names)} entries for "
                             f"{len(self.contacts)} contacts")
        if not self.contact_names:
            object.__setattr__(self, "contact_names",
                               tuple(f"contact{k}" for k in range(len(self.contacts))))

    @property
    def n_contacts(self) -> int:
        return len(self.contacts)

    def check(self, nq: int) -> None:
        """Raise ``ValueError`` if a pose source indexes outside ``q`` of length ``nq``."""
        for b in self.bodies:
            b.source.check(nq)

    def poses(self, q: ArrayLike) -> F64:
        """World poses (n_bodies, 4, 4) at ``q``."""
        q = np.asarray(q, dtype=np.float64)
        return np.stack([b.source.pose(q) for b in self.bodies]) if self.bodies else \
            np.zeros((0, 4, 4))

    def gaps(self, q: ArrayLike) -> F64:
        """Normal gaps ``g_N`` (n_contacts,) of the visual contact geometry at ``q``.

        Point–plane: ``n·(p_a − p_plane) − r``; circle–circle: ``|c_a − c_b| − r_a − r_b``
        (the engine's gap functions) — the replay's check that it draws the engine's contacts.
        """
        poses = self.poses(q)
        index = {b.name: i for i, b in enumerate(self.bodies)}
        out = np.zeros(len(self.contacts))
        for k, c in enumerate(self.contacts):
            Ta = poses[index[c.a]]
            Tb = np.eye(4) if c.b is None else poses[index[c.b]]
            if isinstance(c, PointPolygonContact):
                out[k] = c.frame(Ta, Tb)[0]
            elif isinstance(c, PointPlaneContact):
                pa = Ta[:3, :3] @ np.asarray(c.point, float) + Ta[:3, 3]
                pb = Tb[:3, :3] @ np.asarray(c.plane_point, float) + Tb[:3, 3]
                n = Tb[:3, :3] @ np.asarray(c.plane_normal, float)
                out[k] = n @ (pa - pb) / np.linalg.norm(n) - c.radius
            else:
                ca = Ta[:3, :3] @ np.asarray(c.center_a, float) + Ta[:3, 3]
                cb = Tb[:3, :3] @ np.asarray(c.center_b, float) + Tb[:3, 3]
                out[k] = np.linalg.norm(ca - cb) - c.radius_a - c.radius_b
        return out

    def contact_frames(self, q: ArrayLike, poses: F64 | None = None) -> tuple[F64, F64, F64]:
        """Contact points, normals and tangents, each (n_contacts, 3), at ``q``.

        Planar tangents are ``R_90 n``; spatial contacts get the tangent
        ``n × e`` with ``e`` the world axis least aligned with ``n`` (the second
        tangent is ``n × t``).
        """
        if poses is None:
            poses = self.poses(q)
        index = {b.name: i for i, b in enumerate(self.bodies)}
        nc = len(self.contacts)
        P, N, T = np.zeros((nc, 3)), np.zeros((nc, 3)), np.zeros((nc, 3))
        eye = np.eye(4)
        for k, c in enumerate(self.contacts):
            Ta = poses[index[c.a]]
            Tb = eye if c.b is None else poses[index[c.b]]
            if isinstance(c, PointPolygonContact):
                _, P[k], n = c.frame(Ta, Tb)
            elif isinstance(c, PointPlaneContact):
                pa = Ta[:3, :3] @ np.asarray(c.point, float) + Ta[:3, 3]
                n = Tb[:3, :3] @ np.asarray(c.plane_normal, float)
                n = n / np.linalg.norm(n)
                P[k] = pa - c.radius * n
            else:
                ca = Ta[:3, :3] @ np.asarray(c.center_a, float) + Ta[:3, 3]
                cb = Tb[:3, :3] @ np.asarray(c.center_b, float) + Tb[:3, 3]
                d = ca - cb
                nd = np.linalg.norm(d)
                n = d / nd if nd > 0 else np.array([0.0, 1.0, 0.0])
                P[k] = cb + c.radius_b * n
            N[k] = n
            if self.planar:
                T[k] = (-n[1], n[0], 0.0)
            else:
                e = np.eye(3)[int(np.argmin(np.abs(n)))]
                t = np.cross(n, e)
                T[k] = t / np.linalg.norm(t)
        return P, N, T


def scene_bounds(scene: VisualScene, poses: F64) -> tuple[F64, F64]:
    """World axis-aligned bounds (lo, hi) of the camera-framed bodies over poses (K, n_b, 4, 4)."""
    pts = []
    signs = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    for j, body in enumerate(scene.bodies):
        if not body.frame_camera:
            continue
        for vis in body.visuals:
            b = vis.shape.bounds()
            corners = np.where(signs == 0, b[0], b[1])
            local = corners @ vis.offset[:3, :3].T + vis.offset[:3, 3]
            P = poses[:, j]
            pts.append((np.einsum("kij,nj->kni", P[:, :3, :3], local)
                        + P[:, None, :3, 3]).reshape(-1, 3))
    if not pts:
        return np.full(3, -1.0), np.full(3, 1.0)
    allp = np.vstack(pts)
    return allp.min(axis=0), allp.max(axis=0)
