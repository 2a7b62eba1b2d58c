"""Spatial serial chains of revolute and prismatic joints (immutable models), thesis (2.32).

A chain is described joint by joint: joint ``i`` has a fixed placement ``X_i`` (4 x 4, parent
link frame -> joint frame), a unit axis ``a_i`` in the joint frame and a type (revolute or
prismatic); link ``i``'s frame is ``X_i · motion(q_i)`` in its parent's frame, and a tool
transform follows the last link. :meth:`SerialChain.from_placements` builds such a chain (the
URDF loader :func:`nsmb.robots.urdf.load_urdf` does), and the Denavit–Hartenberg constructor
``SerialChain(a=..., alpha=..., d=...)`` produces the same description (:func:`dh_joints`),
with a fixed link-frame offset after each standard-DH joint's motion so that link frames stay
the DH frames (:meth:`SerialChain.as_placements` gives the form without it). Both end in one
packed joint table, the ``joints`` array read by the kernels of :mod:`nsmb.robots.kernels`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.robots._checks import as_array, as_vector, check_inertia_tensor
from nsmb.robots.friction import JointFriction
from nsmb.robots.kernels import JOINT_WIDTH, PRISMATIC, REVOLUTE

__all__ = ["SerialChain", "dh_joints", "pack_joints"]

_JOINT_TYPES = {"revolute": REVOLUTE, "prismatic": PRISMATIC}


def _check_transform(name: str, T: NDArray[np.float64]) -> None:
    R = T[:3, :3]
    if not (np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0):
        raise ValueError(f"{name} rotation part must be a proper rotation, got {R.tolist()}")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"{name} last row must be [0, 0, 0, 1], got {T[3].tolist()}")


def _z_to(axis: NDArray[np.float64]) -> NDArray[np.float64]:
    """A rotation ``R`` with ``R @ e_z = axis`` (exact for ``±e_z``)."""
    if axis[0] == 0.0 and axis[1] == 0.0:
        return np.eye(3) if axis[2] > 0 else np.diag([1.0, -1.0, -1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, axis)
    x /= np.linalg.norm(x)
    y = np.cross(axis, x)
    return np.column_stack([x, y, axis])


def _row(X: NDArray[np.float64], F: NDArray[np.float64], jtype: float, offset: float,
         ref_child: bool, axis: NDArray[np.float64], point: NDArray[np.float64]
         ) -> NDArray[np.float64]:
    row = np.zeros(JOINT_WIDTH)
    row[0:12] = X[:3, :4].ravel()
    row[12:24] = F[:3, :4].ravel()
    row[24] = jtype
    row[25] = offset
    row[26] = 1.0 if np.array_equal(X, np.eye(4)) else 0.0
    row[27] = 1.0 if np.array_equal(F, np.eye(4)) else 0.0
    row[28] = 1.0 if ref_child else 0.0
    row[29:32] = axis
    row[32:35] = point
    row[35] = 1.0 if (np.array_equal(axis, [0.0, 0.0, 1.0])
                      and np.array_equal(point, np.zeros(3))) else 0.0
    return row


def pack_joints(placements: ArrayLike, axes: ArrayLike, joint_types: tuple[str, ...],
                offsets: ArrayLike | None = None,
                link_offsets: ArrayLike | None = None) -> NDArray[np.float64]:
    """Pack joint placements into the kernels' ``joints`` table (see :mod:`nsmb.robots.kernels`).

    Link ``i``'s frame is ``U_i = U_{i-1} X_i motion_i(q_i + offset_i) F_i`` with
    ``motion_i`` a rotation about / translation along ``a_i`` (the joint frame's axis);
    ``F_i`` (``link_offsets``, identity by default) lets a DH chain keep its link frames.
    An axis ``a_i ≠ e_z`` is rotated onto ``e_z``: ``X_i R_a`` and ``R_aᵀ F_i`` with
    ``R_a e_z = a_i``, so the kernels only turn about / slide along ``z``.

    Parameters
    ----------
    placements : array_like (n, 4, 4)
        ``X_i``, parent link frame -> joint frame (rigid transforms, validated by the caller).
    axes : array_like (n, 3)
        Unit joint axes in the joint frames.
    joint_types : tuple of {"revolute", "prismatic"}
    offsets : array_like (n,), optional
        Joint-value offsets (rad or m), default 0.
    link_offsets : array_like (n, 4, 4), optional
        ``F_i``, default identity.

    Returns
    -------
    ndarray (n, JOINT_WIDTH)
    """
    X = np.asarray(placements, dtype=np.float64)
    A = np.asarray(axes, dtype=np.float64)
    n = X.shape[0]
    off = np.zeros(n) if offsets is None else np.asarray(offsets, dtype=np.float64)
    F = (np.broadcast_to(np.eye(4), (n, 4, 4)) if link_offsets is None
         else np.asarray(link_offsets, dtype=np.float64))
    rows = np.empty((n, JOINT_WIDTH))
    ez = np.array([0.0, 0.0, 1.0])
    for i in range(n):
        Ra = np.eye(4)
        Ra[:3, :3] = _z_to(A[i])
        Xc = X[i] @ Ra if not np.array_equal(Ra, np.eye(4)) else X[i].copy()
        Fc = Ra.T @ F[i] if not np.array_equal(Ra, np.eye(4)) else F[i].copy()
        jt = _JOINT_TYPES[joint_types[i]]
        if jt == REVOLUTE and np.array_equal(Xc, np.eye(4)):
            # the axis through the parent frame's origin along its z (exact for standard DH)
            rows[i] = _row(Xc, Fc, jt, float(off[i]), False, ez, np.zeros(3))
        else:
            # the axis in link i's own frame U_i = L F: a = Fᵀ e_z, point = -Fᵀ t_F
            Rf = Fc[:3, :3]
            rows[i] = _row(Xc, Fc, jt, float(off[i]), True, Rf.T @ ez, -(Rf.T @ Fc[:3, 3]))
    rows.setflags(write=False)
    return rows


def dh_joints(a: ArrayLike, alpha: ArrayLike, d: ArrayLike, offset: ArrayLike,
              modified: bool) -> NDArray[np.float64]:
    """The packed ``joints`` table of a revolute DH chain (thesis (2.14) kinematics).

    Standard DH, ``T_i = T_{i-1} Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)``: joint ``i`` turns about
    ``z_{i-1}`` (placement ``X_i = 1``) and ``F_i = Tz(d_i) Tx(a_i) Rx(α_i)`` carries the
    fixed part to DH frame ``i``, so link frames (and the centres of mass, inertias and
    points given in them) are the DH frames. Modified (Craig) DH, row ``i`` holding
    ``(a_{i-1}, α_{i-1}, d_i)``: ``X_i = Rx(α_{i-1}) Tx(a_{i-1}) Tz(d_i)``, ``F_i = 1``, joint
    ``i`` turns about ``z_i``. ``θ_i = q_i + offset_i``. The entries are built so that the
    kernels reproduce the DH link transforms bit for bit.
    """
    a, alpha, d, offset = (np.asarray(v, dtype=np.float64) for v in (a, alpha, d, offset))
    n = a.shape[0]
    rows = np.empty((n, JOINT_WIDTH))
    ez = np.array([0.0, 0.0, 1.0])
    for i in range(n):
        ca, sa = math.cos(alpha[i]), math.sin(alpha[i])
        ai, di = float(a[i]), float(d[i])
        if modified:
            X = np.array([[1.0, 0.0, 0.0, ai], [0.0, ca, -sa, -sa * di],
                          [0.0, sa, ca, ca * di], [0.0, 0.0, 0.0, 1.0]])
            rows[i] = _row(X, np.eye(4), REVOLUTE, float(offset[i]), True, ez, np.zeros(3))
        else:
            F = np.array([[1.0, 0.0, 0.0, ai], [0.0, ca, -sa, 0.0], [0.0, sa, ca, di],
                          [0.0, 0.0, 0.0, 1.0]])
            rows[i] = _row(np.eye(4), F, REVOLUTE, float(offset[i]), False, ez, np.zeros(3))
    rows.setflags(write=False)
    return rows


def _frames_of_dh(a: NDArray, alpha: NDArray, d: NDArray, modified: bool
                  ) -> tuple[NDArray, NDArray]:
    """``(X_i, F_i)`` of :func:`dh_joints` as (n, 4, 4) arrays."""
    n = a.shape[0]
    X = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    F = X.copy()
    for i in range(n):
        ca, sa = math.cos(alpha[i]), math.sin(alpha[i])
        if modified:
            X[i] = [[1, 0, 0, a[i]], [0, ca, -sa, -sa * d[i]], [0, sa, ca, ca * d[i]],
                    [0, 0, 0, 1]]
        else:
            F[i] = [[1, 0, 0, a[i]], [0, ca, -sa, 0], [0, sa, ca, d[i]], [0, 0, 0, 1]]
    return X, F


def _optional_vector(name: str, value, n: int, **kw) -> NDArray[np.float64] | None:
    return None if value is None else as_vector(name, value, n, **kw)


def _names(name: str, value, n: int) -> tuple[str, ...] | None:
    if value is None:
        return None
    names = tuple(str(v) for v in value)
    if len(names) != n:
        raise ValueError(f"{name} must have {n} entries, got {len(names)}: {list(names)}")
    return names


_COMMON = ("masses", "com", "inertia", "armature", "friction", "base", "tool", "gravity",
           "torque_limits", "configurations", "inertia_check", "name", "position_limits",
           "velocity_limits", "damping", "static_friction", "joint_names", "link_names",
           "collision")
_DH_FIELDS = ("a", "alpha", "d", "offset", "convention")
_PLACEMENT_FIELDS = ("placements", "axes", "joint_types", "offset", "convention")


@dataclass(frozen=True, eq=False)
class SerialChain:
    """A serial chain of ``n`` revolute / prismatic joints with rigid links, thesis (2.32).

    Built either from DH parameters (``a``, ``alpha``, ``d``, ``convention``) or, with
    ``convention="placements"`` (see :meth:`from_placements`), from joint placements,
    axes and types.

    Parameters
    ----------
    a, alpha, d : array_like (n,)
        DH link length (m), twist (rad) and offset (m). For ``convention="modified"`` row
        ``i`` holds ``a_{i-1}``, ``alpha_{i-1}`` and ``d_i`` (Craig's table layout).
    masses : array_like (n,)
        Link masses (kg), ``>= 0``.
    com : array_like (n, 3)
        Centres of mass in the link frames (m).
    inertia : array_like (n, 3, 3) or (n, 3)
        Centroidal inertia tensors in the link frames (kg m²); an ``(n, 3)`` input is read as
        the diagonals ``(I_xx, I_yy, I_zz)``.
    offset : array_like (n,), optional
        Joint offsets: ``theta_i = q_i + offset_i`` (a prismatic joint's displacement).
    convention : {"standard", "modified", "placements"}
        DH convention (see :func:`dh_joints`), or a chain given by joint placements.
    armature : array_like (n,), optional
        Reflected rotor inertia ``J_m G^2`` per joint (kg m², kg for a prismatic joint),
        added to ``M``'s diagonal.
    friction : JointFriction, optional
        Joint friction map ``tau_f`` of (2.32); ``None`` = frictionless.
    base, tool : array_like (4, 4), optional
        World pose of frame 0; pose of the end-effector frame in frame ``n``.
    gravity : array_like (3,)
        Gravity acceleration in the world frame (m/s²), default ``(0, 0, -9.81)``.
    torque_limits : array_like (n,), optional
        Actuator saturation ``|tau_i| <= tau_max,i`` (N m or N); informational, enforced by
        controllers.
    configurations : dict[str, array_like], optional
        Named joint configurations (e.g. ``qz``, ``qr``, ``qn``).
    inertia_check : {"physical", "psd"}
        ``"physical"`` requires symmetric PSD tensors that satisfy the triangle inequality of
        principal moments; ``"psd"`` drops the triangle inequality (needed for lumped
        published data such as the Puma 560's).
    name : str
        Label.
    placements : array_like (n, 4, 4), optional
        ``X_i``: pose of joint ``i``'s frame in link ``i-1``'s frame (the base frame for
        ``i = 0``); ``convention="placements"`` only.
    axes : array_like (n, 3), optional
        Unit joint axes in the joint frames; ``convention="placements"`` only.
    joint_types : sequence of {"revolute", "prismatic"}, optional
        ``convention="placements"`` only.
    position_limits : array_like (n, 2), optional
        ``[lower, upper]`` joint limits (rad or m; ``±inf`` = none); informational.
    velocity_limits : array_like (n,), optional
        ``|q̇_i|`` limits (rad/s or m/s), ``> 0``; informational.
    damping, static_friction : array_like (n,), optional
        A URDF file's ``<dynamics damping friction>`` per joint (N m s/rad or N s/m; N m or
        N), ``>= 0``; kept as data, the dynamics use ``friction`` (e.g.
        ``JointFriction(viscous=damping, coulomb=static_friction)``).
    joint_names : sequence of str (n), link_names : sequence of str (n + 1), optional
        Names of the joints and of the frames ``0..n`` (base first).
    collision : tuple, optional
        ``n + 1`` tuples of collision primitives (:class:`nsmb.robots.urdf.CollisionShape`),
        one per frame ``0..n``, each placed in that frame; data for contact models.

    Attributes
    ----------
    joints : ndarray (n, JOINT_WIDTH)
        The packed joint table of the kernels.
    links : ndarray (n, 13)
        The packed inertial data of the kernels.
    dh : ndarray (n, 4) or None
        ``[a, alpha, d, offset]`` of a DH chain (``None`` for placements).
    """

    a: NDArray[np.float64] | None = None
    alpha: NDArray[np.float64] | None = None
    d: NDArray[np.float64] | None = None
    masses: NDArray[np.float64] | None = None
    com: NDArray[np.float64] | None = None
    inertia: NDArray[np.float64] | None = None
    offset: NDArray[np.float64] | None = None
    convention: Literal["standard", "modified", "placements"] = "standard"
    armature: NDArray[np.float64] | None = None
    friction: JointFriction | None = None
    base: NDArray[np.float64] | None = None
    tool: NDArray[np.float64] | None = None
    gravity: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    torque_limits: NDArray[np.float64] | None = None
    configurations: dict = field(default_factory=dict, compare=False)
    inertia_check: Literal["physical", "psd"] = "physical"
    name: str = "serial"
    placements: NDArray[np.float64] | None = None
    axes: NDArray[np.float64] | None = None
    joint_types: tuple[str, ...] | None = None
    position_limits: NDArray[np.float64] | None = None
    velocity_limits: NDArray[np.float64] | None = None
    damping: NDArray[np.float64] | None = None
    static_friction: NDArray[np.float64] | None = None
    joint_names: tuple[str, ...] | None = None
    link_names: tuple[str, ...] | None = None
    collision: tuple = field(default=(), compare=False)
    # packed kernel arrays (derived)
    joints: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    dh: NDArray[np.float64] | None = field(init=False, repr=False, compare=False)
    links: NDArray[np.float64] = field(init=False, repr=False, compare=False)

    @classmethod
    def from_placements(cls, placements: ArrayLike, axes: ArrayLike,
                        joint_types: tuple[str, ...] | list[str], masses: ArrayLike,
                        com: ArrayLike, inertia: ArrayLike, **kwargs) -> SerialChain:
        """A chain given by joint placements ``X_i``, axes ``a_i`` and types.

        Link ``i``'s frame is ``X_i · motion(q_i + offset_i)`` in link ``i-1``'s frame, with
        ``motion`` the rotation by ``q`` about ``a_i`` (revolute) or the translation by ``q``
        along it (prismatic). The other keyword arguments are those of :class:`SerialChain`.
        """
        return cls(placements=placements, axes=axes, joint_types=joint_types, masses=masses,
                   com=com, inertia=inertia, convention="placements", **kwargs)

    def __post_init__(self) -> None:
        s = object.__setattr__
        if self.convention not in ("standard", "modified", "placements"):
            raise ValueError(f"convention must be 'standard', 'modified' or 'placements', got "
                             f"{self.convention!r}")
        if self.convention == "placements":
            n = self._init_placements()
        else:
            n = self._init_dh()
        if self.inertia_check not in ("physical", "psd"):
            raise ValueError(f"inertia_check must be 'physical' or 'psd', got "
                             f"{self.inertia_check!r}")
        for nm in ("masses", "com", "inertia"):
            if getattr(self, nm) is None:
                raise ValueError(f"{nm} is required, got None")
        s(self, "masses", as_vector("masses", self.masses, n, nonneg=True))
        s(self, "com", as_array("com", self.com, (n, 3)))
        inertia = np.array(self.inertia, dtype=np.float64)
        if inertia.shape == (n, 3):
            inertia = np.array([np.diag(row) for row in inertia])
        inertia = as_array("inertia", inertia, (n, 3, 3))
        for i in range(n):
            check_inertia_tensor(f"inertia[{i}]", inertia[i],
                                 triangle=self.inertia_check == "physical")
        s(self, "inertia", inertia)
        s(self, "armature", as_vector("armature", np.zeros(n) if self.armature is None else
                                      self.armature, n, nonneg=True))
        if self.friction is not None:
            if not isinstance(self.friction, JointFriction):
                raise ValueError(f"friction must be a JointFriction or None, got "
                                 f"{type(self.friction).__name__}")
            if self.friction.n != n:
                raise ValueError(f"friction has {self.friction.n} joints, chain has {n}")
        for nm in ("base", "tool"):
            val = getattr(self, nm)
            T = as_array(nm, np.eye(4) if val is None else val, (4, 4))
            _check_transform(nm, T)
            s(self, nm, T)
        s(self, "gravity", as_vector("gravity", self.gravity, 3))
        s(self, "torque_limits", _optional_vector("torque_limits", self.torque_limits, n,
                                                  positive=True))
        self._init_joint_data(n)
        confs = {}
        for key, val in dict(self.configurations).items():
            confs[str(key)] = as_vector(f"configurations[{key!r}]", val, n)
        s(self, "configurations", confs)
        links = np.column_stack([self.masses, self.com, self.inertia.reshape(n, 9)])
        links = np.ascontiguousarray(links)
        links.setflags(write=False)
        s(self, "links", links)

    def _init_dh(self) -> int:
        s = object.__setattr__
        for nm in ("placements", "axes", "joint_types"):
            if getattr(self, nm) is not None:
                raise ValueError(f"{nm} needs convention='placements', got convention="
                                 f"{self.convention!r}")
        if self.a is None:
            raise ValueError("a is required for a DH chain, got None")
        a = as_vector("a", self.a)
        n = a.shape[0]
        if n < 1:
            raise ValueError("a must describe at least one link")
        s(self, "a", a)
        s(self, "alpha", as_vector("alpha", self.alpha, n))
        s(self, "d", as_vector("d", self.d, n))
        s(self, "offset", as_vector("offset", np.zeros(n) if self.offset is None else
                                    self.offset, n))
        dh = np.ascontiguousarray(np.column_stack([self.a, self.alpha, self.d, self.offset]))
        dh.setflags(write=False)
        s(self, "dh", dh)
        s(self, "joints", dh_joints(self.a, self.alpha, self.d, self.offset, self.modified))
        return n

    def _init_placements(self) -> int:
        s = object.__setattr__
        for nm in ("a", "alpha", "d"):
            if getattr(self, nm) is not None:
                raise ValueError(f"{nm} is a DH parameter; convention='placements' takes "
                                 f"placements, axes and joint_types, got {nm}="
                                 f"{getattr(self, nm)!r}")
        if self.placements is None:
            raise ValueError("placements is required for convention='placements', got None")
        X = np.array(self.placements, dtype=np.float64)
        if X.ndim != 3 or X.shape[1:] != (4, 4) or X.shape[0] < 1:
            raise ValueError(f"placements must have shape (n, 4, 4) with n >= 1, got "
                             f"{X.shape}")
        n = X.shape[0]
        X = as_array("placements", X, (n, 4, 4))
        for i in range(n):
            _check_transform(f"placements[{i}]", X[i])
        s(self, "placements", X)
        if self.axes is None:
            raise ValueError("axes is required for convention='placements', got None")
        A = as_array("axes", self.axes, (n, 3))
        for i in range(n):
            if abs(np.linalg.norm(A[i]) - 1.0) > 1e-9:
                raise ValueError(f"axes[{i}] must be a unit vector, got {A[i].tolist()}")
        s(self, "axes", A)
        types = () if self.joint_types is None else tuple(self.joint_types)
        if len(types) != n:
            raise ValueError(f"joint_types must have {n} entries, got {self.joint_types!r}")
        for i, t in enumerate(types):
            if t not in _JOINT_TYPES:
                raise ValueError(f"joint_types[{i}] must be 'revolute' or 'prismatic', got "
                                 f"{t!r}")
        s(self, "joint_types", types)
        s(self, "offset", as_vector("offset", np.zeros(n) if self.offset is None else
                                    self.offset, n))
        s(self, "dh", None)
        s(self, "joints", pack_joints(X, A, types, self.offset))
        return n

    def _init_joint_data(self, n: int) -> None:
        s = object.__setattr__
        if self.position_limits is not None:
            lim = np.array(self.position_limits, dtype=np.float64)
            if lim.shape != (n, 2) or np.any(np.isnan(lim)) or np.any(lim[:, 0] > lim[:, 1]):
                raise ValueError(f"position_limits must be (n, 2) rows [lower <= upper], got "
                                 f"{lim.tolist()}")
            lim.setflags(write=False)
            s(self, "position_limits", lim)
        s(self, "velocity_limits", _optional_vector("velocity_limits", self.velocity_limits,
                                                    n, positive=True))
        s(self, "damping", _optional_vector("damping", self.damping, n, nonneg=True))
        s(self, "static_friction", _optional_vector("static_friction", self.static_friction,
                                                    n, nonneg=True))
        s(self, "joint_names", _names("joint_names", self.joint_names, n))
        s(self, "link_names", _names("link_names", self.link_names, n + 1))
        col = tuple(tuple(c) for c in self.collision)
        if col and len(col) != n + 1:
            raise ValueError(f"collision must have {n + 1} entries (frames 0..n), got "
                             f"{len(col)}")
        s(self, "collision", col)

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.joints.shape[0])

    @property
    def modified(self) -> bool:
        """``True`` for modified (Craig) DH."""
        return self.convention == "modified"

    @property
    def prismatic(self) -> NDArray[np.bool_]:
        """``(n,)`` mask of the prismatic joints."""
        return self.joints[:, 24] == PRISMATIC

    def as_placements(self) -> SerialChain:
        """The same mechanism as a chain from placements (``convention="placements"``).

        A DH chain's fixed link parts ``F_i`` (:func:`dh_joints`) move into the next
        placement, the last one into the tool: ``X_i ← F_{i-1} X_i``, ``tool ← F_{n-1}
        tool``, and the centres of mass and inertias are re-expressed in the joints' moving
        frames ``X_i · motion(q_i)``. ``M``, the bias forces and the tool pose are those of
        the original; for standard DH the intermediate link frames are not the DH frames.
        A chain from placements is returned unchanged.
        """
        if self.convention == "placements":
            return self
        X, F = _frames_of_dh(self.a, self.alpha, self.d, self.modified)
        place = X.copy()
        for i in range(1, self.n):
            place[i] = F[i - 1] @ X[i]
        com = np.array([F[i, :3, :3] @ self.com[i] + F[i, :3, 3] for i in range(self.n)])
        inertia = np.array([F[i, :3, :3] @ self.inertia[i] @ F[i, :3, :3].T
                            for i in range(self.n)])
        kw = {k: getattr(self, k) for k in _COMMON}
        kw.update(com=com, inertia=inertia, tool=F[-1] @ self.tool, configurations=dict(
            self.configurations), name=f"{self.name}_placements")
        return SerialChain.from_placements(place, np.tile([0.0, 0.0, 1.0], (self.n, 1)),
                                           ("revolute",) * self.n, offset=self.offset, **kw)

    def configuration(self, name: str) -> NDArray[np.float64]:
        """A copy of the named joint configuration."""
        if name not in self.configurations:
            raise ValueError(f"unknown configuration {name!r}; known: "
                             f"{sorted(self.configurations)}")
        return self.configurations[name].copy()

    def replace(self, **changes) -> SerialChain:
        """A copy with some constructor fields changed (e.g. ``friction=None``)."""
        kind = _PLACEMENT_FIELDS if self.convention == "placements" else _DH_FIELDS
        kw = {k: getattr(self, k) for k in kind + _COMMON}
        kw.update(changes)
        return SerialChain(**kw)

    def saturate(self, tau: ArrayLike) -> NDArray[np.float64]:
        """Clip ``tau`` to ``torque_limits`` (unchanged copy if the chain has none)."""
        tau = np.array(tau, dtype=np.float64)
        if self.torque_limits is None:
            return tau
        return np.clip(tau, -self.torque_limits, self.torque_limits)
