"""Frozen, picklable description of a spatial multibody system (generalized coordinates).

A :class:`SpatialModel` holds

* serial chains (:class:`nsmb.robots.SerialChain`, fixed base, revolute and prismatic joints,
  thesis (3.1)–(3.5));
* free rigid bodies (:class:`FreeBody`: position + unit quaternion, spatial Newton–Euler);
* bilateral welds between two frames (:class:`Weld`, 6 rows each — the closed chain of a fixed
  grasp, thesis (3.10)–(3.11));
* Kelvin–Voigt compliant sphere–plane contacts (:class:`KelvinVoigtContact`, thesis
  (3.119)–(3.121): a spring–damper force on the smooth part, zero when separated);
* unilateral frictional sphere–plane point contacts (:class:`PointContact`, Signorini–Coulomb on
  impulse level (D.15)–(D.18), dim 3), rigid or compliant (finite ``k``: an implicit
  Kelvin–Voigt normal row with Coulomb friction, the planar ``Contact(k=, d=)`` design);
* set-valued joint Coulomb friction of the chains' joints (:attr:`SpatialModel.joint_coulomb`,
  thesis §2.8): box rows of the step problem, as the planar
  :attr:`nsmb.model.ChainBody.joint_coulomb`.

Coordinate layout (:meth:`SpatialModel.layout`): ``q = [chain joints..., (x, quat_wxyz) per
body]``, ``u = [chain joint rates..., (v_world, Ω_body) per body]`` — the body's angular velocity
is in **body** coordinates, so its mass matrix ``diag(m I, I_body)`` is constant and the
quaternion is advanced by right multiplication with ``Exp(h Ω)`` (exact on SO(3)).
:meth:`SpatialModel.flatten` packs everything into the arrays the compiled step reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.robots.kernels import JOINT_WIDTH
from nsmb.robots.serial import SerialChain

Array = NDArray[np.float64]

__all__ = [
    "FRAME_BODY",
    "FRAME_CHAIN",
    "FRAME_WORLD",
    "FlatSpatial",
    "Frame",
    "FreeBody",
    "KelvinVoigtContact",
    "PointContact",
    "SpatialModel",
    "SpatialState",
    "Weld",
]

FRAME_WORLD = 0
FRAME_CHAIN = 1
FRAME_BODY = 2
_OWNERS = {"world": FRAME_WORLD, "chain": FRAME_CHAIN, "body": FRAME_BODY}


def _vec(name: str, v: ArrayLike, n: int) -> Array:
    try:
        a = np.array(v, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real vector of length {n}, got {v!r}") from None
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite vector of length {n}, got {v!r}")
    a.setflags(write=False)
    return a


def _rot(name: str, R: ArrayLike | None) -> Array:
    if R is None:
        R = np.eye(3)
    try:
        a = np.array(R, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 3x3 rotation matrix, got {R!r}") from None
    if a.shape != (3, 3) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite 3x3 rotation matrix, got {R!r}")
    if not (np.allclose(a.T @ a, np.eye(3), atol=1e-9) and np.linalg.det(a) > 0):
        raise ValueError(f"{name} must be a proper rotation (RᵀR = I, det R = 1), got {a.tolist()}")
    a.setflags(write=False)
    return a


def _pos(name: str, x: float, *, allow_zero: bool = False) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {x!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"{name} must be a finite number {'>=' if allow_zero else '>'} 0, "
                         f"got {x!r}")
    return v


@dataclass(frozen=True)
class Frame:
    """A frame fixed to the world, to a chain link, or to a free body.

    Parameters
    ----------
    owner : {"world", "chain", "body"}
    index : int
        Chain or body index in the model (ignored for the world).
    link : int
        Chain link ``0..n-1`` (``-1``: the last link, and then ``position``/``rotation`` are
        relative to the chain's **tool** frame, i.e. the end-effector frame of (3.1)).
    position : (3,) array_like
        Origin in the owner's frame (link frame, tool frame, body frame or world).
    rotation : (3, 3) array_like, optional
        Orientation in the owner's frame (default identity).
    """

    owner: str
    index: int = 0
    link: int = -1
    position: Array = field(default_factory=lambda: np.zeros(3))
    rotation: Array | None = None

    def __post_init__(self) -> None:
        if self.owner not in _OWNERS:
            raise ValueError(f"owner must be one of {tuple(_OWNERS)}, got {self.owner!r}")
        for nm in ("index", "link"):
            v = getattr(self, nm)
            if isinstance(v, bool) or not isinstance(v, int | np.integer):
                raise ValueError(f"{nm} must be an integer, got {v!r}")
        object.__setattr__(self, "position", _vec("position", self.position, 3))
        object.__setattr__(self, "rotation", _rot("rotation", self.rotation))

    @classmethod
    def world(cls, position: ArrayLike = (0, 0, 0), rotation: ArrayLike | None = None) -> Frame:
        return cls("world", 0, -1, np.asarray(position, dtype=float), rotation)

    @classmethod
    def chain(cls, index: int, link: int = -1, position: ArrayLike = (0, 0, 0),
              rotation: ArrayLike | None = None) -> Frame:
        return cls("chain", index, link, np.asarray(position, dtype=float), rotation)

    @classmethod
    def body(cls, index: int, position: ArrayLike = (0, 0, 0),
             rotation: ArrayLike | None = None) -> Frame:
        return cls("body", index, -1, np.asarray(position, dtype=float), rotation)


@dataclass(frozen=True)
class FreeBody:
    """A free rigid body: mass (kg) and centroidal inertia tensor in body axes (kg m²)."""

    mass: float
    inertia: Array
    name: str = "body"

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _pos("mass", self.mass))
        try:
            I = np.array(self.inertia, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"inertia must be a 3x3 matrix, got {self.inertia!r}") from None
        if I.shape == (3,):
            I = np.diag(I)
        if I.shape != (3, 3) or not np.all(np.isfinite(I)):
            raise ValueError(f"inertia must be a finite 3x3 matrix, got {self.inertia!r}")
        if np.max(np.abs(I - I.T)) > 1e-12 * max(1.0, float(np.abs(I).max())):
            raise ValueError(f"inertia must be symmetric, got {I.tolist()}")
        if np.linalg.eigvalsh(I)[0] <= 0:
            raise ValueError(f"inertia must be positive definite, got {I.tolist()}")
        I.setflags(write=False)
        object.__setattr__(self, "inertia", I)

    @classmethod
    def solid_sphere(cls, mass: float, radius: float, name: str = "sphere") -> FreeBody:
        """``I = (2/5) m r² I_3``."""
        r = _pos("radius", radius)
        return cls(mass, 0.4 * _pos("mass", mass) * r * r * np.eye(3), name)


@dataclass(frozen=True)
class Weld:
    """Bilateral weld: frame ``b`` coincides with frame ``a`` (6 rows, thesis (3.10)).

    Rows (world frame) ``ξ_B = [v_b(o_b) − v_a(o_a); ω_b − ω_a]``; the impulse ``Λ`` acts on
    ``b`` as a force ``Λ[:3]`` at ``o_b`` plus a moment ``Λ[3:]`` and on ``a`` with the opposite
    sign. Position error ``g = [o_b − o_a; ½ Σ_c c_a × c_b]`` (columns of ``R_a``, ``R_b``;
    ``= sin θ`` times the axis of ``R_b R_aᵀ``, so ``ġ ≈ ξ_B``).
    """

    a: Frame
    b: Frame
    name: str = "weld"


def _unit(name: str, n: ArrayLike) -> Array:
    v = np.array(_vec(name, n, 3))
    nn = float(np.linalg.norm(v))
    if nn < 1e-12:
        raise ValueError(f"{name} must be a non-zero vector, got {n!r}")
    v = v / nn
    v.setflags(write=False)
    return v


@dataclass(frozen=True)
class KelvinVoigtContact:
    """Compliant sphere–plane contact (thesis (3.119)–(3.121)).

    The sphere of ``radius`` is centred at the origin of ``sphere``; the world plane passes
    through ``plane_point`` with outward unit normal ``plane_normal``. Gap
    ``g = n·(c − p_0) − r``; for ``g <= 0`` the normal force on the sphere is
    ``f = −k g − d ġ`` (along ``n``, through the centre, frictionless), zero when separated.
    ``clamp=True`` forbids a pulling damper (``f >= 0``); the thesis model is linear
    (``clamp=False``).
    """

    sphere: Frame
    radius: float
    plane_point: Array
    plane_normal: Array
    stiffness: float
    damping: float = 0.0
    clamp: bool = False
    name: str = "kv"

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _pos("radius", self.radius, allow_zero=True))
        object.__setattr__(self, "plane_point", _vec("plane_point", self.plane_point, 3))
        object.__setattr__(self, "plane_normal", _unit("plane_normal", self.plane_normal))
        object.__setattr__(self, "stiffness", _pos("stiffness", self.stiffness))
        object.__setattr__(self, "damping", _pos("damping", self.damping, allow_zero=True))
        if not isinstance(self.clamp, bool | np.bool_):
            raise ValueError(f"clamp must be a bool, got {self.clamp!r}")


@dataclass(frozen=True)
class PointContact:
    """Unilateral frictional sphere–plane contact (Signorini–Coulomb, dim 3), rigid or
    compliant.

    Same geometry as :class:`KelvinVoigtContact`. Contact point ``c − r n`` on the sphere;
    rows ``[n; t_1; t_2]·v_P`` (tangents fixed from ``n``). Newton restitution ``e_N`` and
    tangential ``e_T`` as in the planar engine, ``ξ = γ_E + e γ_A`` (D.26).

    Parameters
    ----------
    mu : float
        Coulomb coefficient (D.11), ``>= 0``.
    e_N, e_T : float
        Newton normal and tangential restitution (D.14), (D.18), in ``[0, 1]``.
    plane_frame : Frame, optional
        The frame the plane is fixed to (a free body's face, a finger pad on a chain link);
        ``plane_point`` and ``plane_normal`` are then in that frame's coordinates, and the
        rows are the relative velocity of the sphere's contact point and the plane's
        material point under it, ``[n; t_1; t_2]·(v_P − v_plane(P))``, so the impulse acts
        on both (a box on a box, a box between two fingers). ``None``: a world plane.
    face : (3,) array_like, optional
        Bounds the plane to a face: the contact exists only while the sphere's centre lies
        within ``±face[k]`` of ``plane_point`` along each axis ``k`` of the plane's frame
        (the world's for a world plane; ``math.inf`` leaves an axis unbounded, as the
        normal's own axis should be). Outside, its gap is
        :data:`nsmb.model.INACTIVE_GAP` and it never enters the step problem (a pad that
        slides past a box's edge lets go of its corners). ``None``: the unbounded plane.
    k, d : float
        Normal stiffness (N/m) and damping (N s/m) of a *compliant* (Kelvin–Voigt, (3.119))
        contact — the planar :class:`nsmb.model.Contact`'s design. ``k = inf`` (default) is
        the rigid Signorini contact. With a finite ``k`` the force ``max(0, k δ + d δ̇)`` on the
        penetration ``δ = −g_N`` is evaluated at the step's end and the normal row becomes
        ``Λ_N ≥ 0 ⊥ ξ_N + Λ_N/(h s) + k g_N(q_M)/s ≥ 0``, ``s = d + h k / 2`` (one diagonal
        term in ``G``, one gap term in ``c``, :mod:`nsmb.spatial.step`); the tangent rows keep
        the Coulomb law with the bound ``μ Λ_N``. A compliant contact takes its restitution
        from ``d``: ``e_N`` must then be 0; a rigid one has ``d = 0``.
    """

    sphere: Frame
    radius: float
    plane_point: Array
    plane_normal: Array
    mu: float = 0.0
    e_N: float = 0.0
    e_T: float = 0.0
    name: str = "contact"
    k: float = math.inf
    d: float = 0.0
    plane_frame: Frame | None = None
    face: Array | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _pos("radius", self.radius, allow_zero=True))
        object.__setattr__(self, "plane_point", _vec("plane_point", self.plane_point, 3))
        object.__setattr__(self, "plane_normal", _unit("plane_normal", self.plane_normal))
        object.__setattr__(self, "mu", _pos("mu", self.mu, allow_zero=True))
        for nm in ("e_N", "e_T"):
            v = _pos(nm, getattr(self, nm), allow_zero=True)
            if v > 1:
                raise ValueError(f"{nm} must be in [0, 1], got {v!r}")
            object.__setattr__(self, nm, v)
        try:
            k = float(self.k)
        except (TypeError, ValueError):
            raise ValueError(f"k must be a number > 0 (math.inf for a rigid contact), "
                             f"got {self.k!r}") from None
        if not k > 0.0:  # also NaN
            raise ValueError(f"k must be > 0 (math.inf for a rigid contact), got {self.k!r}")
        object.__setattr__(self, "k", k)
        d = self.d
        try:
            d = float(d)
        except (TypeError, ValueError):
            raise ValueError(f"d must be a finite number >= 0, got {self.d!r}") from None
        if not (math.isfinite(d) and d >= 0.0):
            raise ValueError(f"d must be a finite number >= 0, got {self.d!r}")
        object.__setattr__(self, "d", d)
        if math.isinf(k) and d != 0.0:
            raise ValueError(f"d must be 0 for a rigid contact (k = inf), got {self.d!r}")
        if self.face is not None:
            try:
                fc = np.array(self.face, dtype=np.float64).reshape(-1)
            except (TypeError, ValueError):
                raise ValueError(f"face must be 3 numbers > 0 (math.inf: unbounded), got "
                                 f"{self.face!r}") from None
            if fc.shape != (3,) or np.any(np.isnan(fc)) or np.any(fc <= 0.0):
                raise ValueError(f"face must be 3 numbers > 0 (math.inf: unbounded), got "
                                 f"{self.face!r}")
            fc.setflags(write=False)
            object.__setattr__(self, "face", fc)
        if self.plane_frame is not None and not isinstance(self.plane_frame, Frame):
            raise ValueError(f"plane_frame must be a nsmb.spatial.Frame or None, got "
                             f"{self.plane_frame!r}")
        if not math.isinf(k) and self.e_N != 0.0:
            raise ValueError(f"e_N must be 0 for a compliant contact (k = {k!r}): its "
                             f"restitution comes from the damping d, got {self.e_N!r}")

    @property
    def compliant(self) -> bool:
        """True for a Kelvin–Voigt contact (finite ``k``)."""
        return not math.isinf(self.k)

    def tangents(self) -> tuple[Array, Array]:
        """Orthonormal ``t_1, t_2`` with ``t_1 × t_2 = n`` (``t_1`` ⟂ the least-aligned axis)."""
        n = self.plane_normal
        e = np.eye(3)[int(np.argmin(np.abs(n)))]
        t1 = np.cross(e, n)
        t1 /= np.linalg.norm(t1)
        return t1, np.cross(n, t1)


@dataclass(frozen=True)
class SphereContact:
    """Unilateral frictional contact between two spheres (Signorini–Coulomb, dim 3), rigid
    or compliant: the sphere of ``radius_a`` centred at frame ``a``'s origin and the one of
    ``radius_b`` at ``b``'s (a free body, a chain link, or the world: a fixed ball).

    Gap ``g = |c_a − c_b| − r_a − r_b``; normal ``n = (c_a − c_b)/|c_a − c_b|`` (from ``b``
    into ``a``); tangents ``t_1``, ``t_2`` from ``n`` as in :meth:`PointContact.tangents`,
    re-evaluated at every step's midpoint; rows ``[n; t_1; t_2]·(v_P − v_Q)`` with the
    contact points ``P = c_a − r_a n`` on ``a`` and ``Q = c_b + r_b n`` on ``b``. The law's
    parameters are those of :class:`PointContact`.
    """

    a: Frame
    radius_a: float
    b: Frame
    radius_b: float
    mu: float = 0.0
    e_N: float = 0.0
    e_T: float = 0.0
    name: str = "spheres"
    k: float = math.inf
    d: float = 0.0

    def __post_init__(self) -> None:
        for nm in ("a", "b"):
            if not isinstance(getattr(self, nm), Frame):
                raise ValueError(f"{nm} must be a nsmb.spatial.Frame, got {getattr(self, nm)!r}")
        for nm in ("radius_a", "radius_b"):
            object.__setattr__(self, nm, _pos(nm, getattr(self, nm), allow_zero=True))
        # the law: validated as a PointContact's (one place for its rules)
        PointContact(self.a, 0.0, (0, 0, 0), (0, 0, 1), mu=self.mu, e_N=self.e_N,
                     e_T=self.e_T, k=self.k, d=self.d)
        for nm in ("mu", "e_N", "e_T", "k", "d"):
            object.__setattr__(self, nm, float(getattr(self, nm)))

    @property
    def compliant(self) -> bool:
        """True for a Kelvin–Voigt contact (finite ``k``)."""
        return not math.isinf(self.k)


@dataclass
class SpatialState:
    """Mutable state ``(t, q, u)`` in the layout of :meth:`SpatialModel.layout`."""

    t: float
    q: Array
    u: Array

    def copy(self) -> SpatialState:
        return SpatialState(float(self.t), np.array(self.q, dtype=float),
                            np.array(self.u, dtype=float))


class FlatSpatial(NamedTuple):
    """Arrays read by the compiled step (built by :meth:`SpatialModel.flatten`)."""

    n_q: int
    n_u: int
    gravity: Array
    ch_n: NDArray[np.int64]
    ch_qo: NDArray[np.int64]
    ch_uo: NDArray[np.int64]
    ch_off: NDArray[np.int64]  # first link of chain c in the packed link arrays
    ch_joints: Array  # (Σn * JOINT_WIDTH,) packed joint rows (nsmb.robots.kernels)
    ch_links: Array  # (Σn * 13,)
    ch_arm: Array  # (Σn,)
    ch_base: Array  # (n_ch, 4, 4)
    ch_fric: Array  # (Σn, 3) viscous, coulomb, offset
    ch_fsm: Array  # (n_ch, 3) has_friction, smoothing, offset_at_rest
    bd_qo: NDArray[np.int64]
    bd_uo: NDArray[np.int64]
    bd_mass: Array
    bd_I: Array  # (n_b, 3, 3)
    fr_kind: NDArray[np.int64]
    fr_idx: NDArray[np.int64]
    fr_link: NDArray[np.int64]
    fr_pos: Array  # (n_f, 3) in the owner link / body / world frame
    fr_rot: Array  # (n_f, 3, 3)
    wd_a: NDArray[np.int64]
    wd_b: NDArray[np.int64]
    kv_fr: NDArray[np.int64]
    kv_r: Array
    kv_p0: Array
    kv_n: Array
    kv_k: Array
    kv_d: Array
    kv_clamp: NDArray[np.int64]
    ct_fr: NDArray[np.int64]
    ct_pf: NDArray[np.int64]  # the plane's frame, -1: the world (p0, n, t1, t2 in its axes)
    ct_face: Array  # (n_c, 3) half extents of the plane's face in its frame's axes (inf: none)
    ct_pair: NDArray[np.int64]  # 1: sphere–sphere (ct_pf the other sphere's frame), 0: plane
    ct_r2: Array  # the other sphere's radius (sphere–sphere)
    ct_r: Array
    ct_p0: Array
    ct_n: Array
    ct_t1: Array
    ct_t2: Array
    ct_mu: Array
    ct_eN: Array
    ct_eT: Array
    ct_k: Array  # inf: rigid
    ct_d: Array
    #: set-valued joint Coulomb friction (:attr:`SpatialModel.joint_coulomb`): the velocity
    #: columns ``i`` of the joints with ``τ_c > 0`` (the rows ``W_F = e_i``) and their bounds
    jf_dof: NDArray[np.int64]
    jf_tau: Array


def _ints(x) -> NDArray[np.int64]:
    return np.ascontiguousarray(np.array(x, dtype=np.int64).reshape(-1))


def _floats(x, shape) -> Array:
    return np.ascontiguousarray(np.array(x, dtype=np.float64).reshape(shape))


@dataclass(frozen=True, eq=False)
class SpatialModel:
    """Spatial multibody system: chains, free bodies, welds, compliant and rigid contacts.

    Attributes
    ----------
    joint_coulomb : tuple of (tuple of float or None)
        Set-valued Coulomb friction torque (force, for a prismatic joint) bound ``τ_c >= 0``
        of each chain joint (N m or N; thesis §2.8): one entry per chain, ``None`` or one
        bound per joint; empty (default): none. Joint ``i`` carries ``-τ_f,i ∈ τ_c,i
        Sign(u_i)``: it sticks (``u_i = 0``) while the torque it must hold is below
        ``τ_c,i`` and slides against ``τ_c,i`` otherwise. Each joint with ``τ_c > 0`` is a
        box row of the step problem (``W_F = e_i``, bound ``h τ_c``, after the contact rows;
        :mod:`nsmb.spatial.step`), not a smooth force; the chain's smooth
        :class:`nsmb.robots.friction.JointFriction` stays an explicit force either way.

    Raises
    ------
    ValueError
        Naming the field: a wrong element type, a frame pointing at a chain/body/link that
        does not exist, a chain whose gravity differs from the model's, a ``joint_coulomb``
        entry that is not ``None`` or one finite bound ``>= 0`` per joint of its chain.
    """

    chains: tuple[SerialChain, ...] = ()
    bodies: tuple[FreeBody, ...] = ()
    welds: tuple[Weld, ...] = ()
    kelvin_voigt: tuple[KelvinVoigtContact, ...] = ()
    contacts: tuple[PointContact | SphereContact, ...] = ()
    gravity: Array = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    name: str = "spatial"
    joint_coulomb: tuple[tuple[float, ...] | None, ...] = ()

    def __post_init__(self) -> None:
        s = object.__setattr__
        for nm, typ in (("chains", SerialChain), ("bodies", FreeBody), ("welds", Weld),
                        ("kelvin_voigt", KelvinVoigtContact),
                        ("contacts", PointContact | SphereContact)):
            items = tuple(getattr(self, nm))
            for i, it in enumerate(items):
                if not isinstance(it, typ):
                    kind = getattr(typ, "__name__", "PointContact or a SphereContact")
                    raise ValueError(f"{nm}[{i}] must be a {kind}, got {type(it).__name__}")
            s(self, nm, items)
        s(self, "gravity", _vec("gravity", self.gravity, 3))
        for i, c in enumerate(self.chains):
            if not np.allclose(c.gravity, self.gravity):
                raise ValueError(f"chains[{i}].gravity {c.gravity.tolist()} differs from the "
                                 f"model gravity {self.gravity.tolist()}")
        for where, fr in self._frames():
            self._check_frame(where, fr)
        s(self, "joint_coulomb", self._joint_bounds(self.joint_coulomb))
        if self.n_u == 0:
            raise ValueError("model has no degrees of freedom (no chains, no bodies)")

    def _joint_bounds(self, value) -> tuple[tuple[float, ...] | None, ...]:
        """``joint_coulomb`` validated: per chain ``None`` or ``n`` finite bounds ``>= 0``."""
        try:
            entries = tuple(value)
        except TypeError:
            raise ValueError(f"joint_coulomb must be a sequence with one entry per chain, got "
                             f"{value!r}") from None
        if entries and len(entries) != len(self.chains):
            raise ValueError(f"joint_coulomb must have one entry per chain "
                             f"({len(self.chains)}), got {len(entries)}: {value!r}")
        out: list[tuple[float, ...] | None] = []
        for i, e in enumerate(entries):
            if e is None:
                out.append(None)
                continue
            n = self.chains[i].n
            try:
                a = np.array(e, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"joint_coulomb[{i}] must be None or {n} numbers, "
                                 f"got {e!r}") from None
            if a.shape != (n,):
                raise ValueError(f"joint_coulomb[{i}] must have {n} entries (one per joint "
                                 f"of chains[{i}]), got {e!r}")
            if not np.all(np.isfinite(a)) or np.any(a < 0.0):
                raise ValueError(f"joint_coulomb[{i}] must be finite and >= 0, "
                                 f"got {a.tolist()}")
            out.append(tuple(float(x) for x in a))
        return tuple(out)

    @property
    def n_joint_friction(self) -> int:
        """The joint friction rows: joints with a set-valued Coulomb bound ``τ_c > 0``."""
        return sum(1 for b in self.joint_coulomb for tc in (b or ()) if tc > 0.0)

    # ------------------------------------------------------------------ layout
    def _frames(self):
        for i, w in enumerate(self.welds):
            yield f"welds[{i}].a", w.a
            yield f"welds[{i}].b", w.b
        for i, k in enumerate(self.kelvin_voigt):
            yield f"kelvin_voigt[{i}].sphere", k.sphere
        for i, c in enumerate(self.contacts):
            if isinstance(c, SphereContact):
                yield f"contacts[{i}].a", c.a
                yield f"contacts[{i}].b", c.b
                continue
            yield f"contacts[{i}].sphere", c.sphere
            if c.plane_frame is not None:
                yield f"contacts[{i}].plane_frame", c.plane_frame

    def _check_frame(self, where: str, fr: Frame) -> None:
        if fr.owner == "chain":
            if not 0 <= fr.index < len(self.chains):
                raise ValueError(f"{where}.index = {fr.index}: no such chain "
                                 f"(model has {len(self.chains)})")
            n = self.chains[fr.index].n
            if not -1 <= fr.link < n:
                raise ValueError(f"{where}.link = {fr.link}: chain {fr.index} has links 0..{n - 1}")
        elif fr.owner == "body" and not 0 <= fr.index < len(self.bodies):
            raise ValueError(f"{where}.index = {fr.index}: no such body "
                             f"(model has {len(self.bodies)})")

    @property
    def n_q(self) -> int:
        return sum(c.n for c in self.chains) + 7 * len(self.bodies)

    @property
    def n_u(self) -> int:
        return sum(c.n for c in self.chains) + 6 * len(self.bodies)

    @property
    def n_bilateral(self) -> int:
        return 6 * len(self.welds)

    def layout(self) -> dict[str, list[tuple[slice, slice]]]:
        """``{"chains": [(q_slice, u_slice), ...], "bodies": [...]}``."""
        out: dict[str, list[tuple[slice, slice]]] = {"chains": [], "bodies": []}
        qo = uo = 0
        for c in self.chains:
            out["chains"].append((slice(qo, qo + c.n), slice(uo, uo + c.n)))
            qo += c.n
            uo += c.n
        for _ in self.bodies:
            out["bodies"].append((slice(qo, qo + 7), slice(uo, uo + 6)))
            qo += 7
            uo += 6
        return out

    def state(self, t: float = 0.0, *, chain_q=None, chain_u=None, body_x=None,
              body_quat=None, body_v=None, body_omega=None) -> SpatialState:
        """Assemble a state from per-element pieces (defaults: zero, identity quaternion).

        ``body_omega`` is the angular velocity in **body** axes.
        """
        q = np.zeros(self.n_q)
        u = np.zeros(self.n_u)
        lay = self.layout()
        for i, (qs, us) in enumerate(lay["chains"]):
            if chain_q is not None:
                q[qs] = _vec(f"chain_q[{i}]", chain_q[i], qs.stop - qs.start)
            if chain_u is not None:
                u[us] = _vec(f"chain_u[{i}]", chain_u[i], us.stop - us.start)
        for i, (qs, us) in enumerate(lay["bodies"]):
            q[qs.start + 3] = 1.0
            if body_x is not None:
                q[qs.start:qs.start + 3] = _vec(f"body_x[{i}]", body_x[i], 3)
            if body_quat is not None:
                qu = np.array(_vec(f"body_quat[{i}]", body_quat[i], 4))
                nq = np.linalg.norm(qu)
                if abs(nq - 1.0) > 1e-6:
                    raise ValueError(f"body_quat[{i}] must be a unit quaternion, norm {nq}")
                q[qs.start + 3:qs.stop] = qu / nq
            if body_v is not None:
                u[us.start:us.start + 3] = _vec(f"body_v[{i}]", body_v[i], 3)
            if body_omega is not None:
                u[us.start + 3:us.stop] = _vec(f"body_omega[{i}]", body_omega[i], 3)
        return SpatialState(float(t), q, u)

    # ------------------------------------------------------------------ flat arrays
    def flatten(self) -> FlatSpatial:
        """Pack the model into :class:`FlatSpatial` (contiguous arrays for the compiled step)."""
        lay = self.layout()
        nch = len(self.chains)
        ch_n = [c.n for c in self.chains]
        off = np.concatenate([[0], np.cumsum(ch_n)]).astype(int)
        joints = [c.joints for c in self.chains]
        links = [c.links for c in self.chains]
        fric, fsm = [], []
        for c in self.chains:
            f = c.friction
            if f is None:
                fric.append(np.zeros((c.n, 3)))
                fsm.append([0.0, 0.0, 1.0])
            else:
                off_ = np.zeros(c.n) if f.offset is None else f.offset
                fric.append(np.column_stack([f.viscous, f.coulomb, off_]))
                fsm.append([1.0, float(f.smoothing), 1.0 if f.offset_at_rest else 0.0])
        frames: list[Frame] = []
        index: dict[int, int] = {}

        def fidx(fr: Frame) -> int:
            if id(fr) not in index:
                index[id(fr)] = len(frames)
                frames.append(fr)
            return index[id(fr)]

        wd_a = [fidx(w.a) for w in self.welds]
        wd_b = [fidx(w.b) for w in self.welds]
        kv_fr = [fidx(k.sphere) for k in self.kelvin_voigt]
        pair = [isinstance(c, SphereContact) for c in self.contacts]
        ct_fr = [fidx(c.a) if p else fidx(c.sphere) for c, p in zip(self.contacts, pair,
                                                                     strict=True)]
        ct_pf = [fidx(c.b) if p else -1 if c.plane_frame is None else fidx(c.plane_frame)
                 for c, p in zip(self.contacts, pair, strict=True)]
        fr_kind, fr_idx, fr_link, fr_pos, fr_rot = [], [], [], [], []
        for fr in frames:
            kind = _OWNERS[fr.owner]
            pos, rot, link = np.array(fr.position), np.array(fr.rotation), fr.link
            if kind == FRAME_CHAIN and link == -1:  # relative to the tool frame
                ch = self.chains[fr.index]
                link = ch.n - 1
                pos = ch.tool[:3, 3] + ch.tool[:3, :3] @ pos
                rot = ch.tool[:3, :3] @ rot
            fr_kind.append(kind)
            fr_idx.append(fr.index)
            fr_link.append(link)
            fr_pos.append(pos)
            fr_rot.append(rot)
        nf = len(frames)
        kv, ct = self.kelvin_voigt, self.contacts
        jf_dof, jf_tau = [], []
        for i, bounds in enumerate(self.joint_coulomb):
            for j, tc in enumerate(bounds or ()):
                if tc > 0.0:
                    jf_dof.append(lay["chains"][i][1].start + j)
                    jf_tau.append(tc)
        tang = [(np.zeros(3), np.zeros(3)) if p else c.tangents()
                for c, p in zip(ct, pair, strict=True)]
        return FlatSpatial(
            n_q=int(self.n_q), n_u=int(self.n_u), gravity=_floats(self.gravity, 3),
            ch_n=_ints(ch_n), ch_qo=_ints([s[0].start for s in lay["chains"]]),
            ch_uo=_ints([s[1].start for s in lay["chains"]]), ch_off=_ints(off[:-1]),
            ch_joints=_floats(np.concatenate(joints) if nch else np.zeros((0, JOINT_WIDTH)),
                              -1),
            ch_links=_floats(np.concatenate(links) if nch else np.zeros((0, 13)), -1),
            ch_arm=_floats(np.concatenate([c.armature for c in self.chains]) if nch else [], -1),
            ch_base=_floats([c.base for c in self.chains], (nch, 4, 4)),
            ch_fric=_floats(np.concatenate(fric) if nch else np.zeros((0, 3)), (-1, 3)),
            ch_fsm=_floats(fsm, (nch, 3)),
            bd_qo=_ints([s[0].start for s in lay["bodies"]]),
            bd_uo=_ints([s[1].start for s in lay["bodies"]]),
            bd_mass=_floats([b.mass for b in self.bodies], -1),
            bd_I=_floats([b.inertia for b in self.bodies], (len(self.bodies), 3, 3)),
            fr_kind=_ints(fr_kind), fr_idx=_ints(fr_idx), fr_link=_ints(fr_link),
            fr_pos=_floats(fr_pos, (nf, 3)), fr_rot=_floats(fr_rot, (nf, 3, 3)),
            wd_a=_ints(wd_a), wd_b=_ints(wd_b),
            kv_fr=_ints(kv_fr), kv_r=_floats([k.radius for k in kv], -1),
            kv_p0=_floats([k.plane_point for k in kv], (len(kv), 3)),
            kv_n=_floats([k.plane_normal for k in kv], (len(kv), 3)),
            kv_k=_floats([k.stiffness for k in kv], -1), kv_d=_floats([k.damping for k in kv], -1),
            kv_clamp=_ints([1 if k.clamp else 0 for k in kv]),
            ct_fr=_ints(ct_fr), ct_pf=_ints(ct_pf),
            ct_pair=_ints([1 if p else 0 for p in pair]),
            ct_face=_floats([np.full(3, np.inf) if p or c.face is None else c.face
                             for c, p in zip(ct, pair, strict=True)], (len(ct), 3)),
            ct_r=_floats([c.radius_a if p else c.radius for c, p in zip(ct, pair, strict=True)],
                         -1),
            ct_r2=_floats([c.radius_b if p else 0.0 for c, p in zip(ct, pair, strict=True)], -1),
            ct_p0=_floats([np.zeros(3) if p else c.plane_point
                           for c, p in zip(ct, pair, strict=True)], (len(ct), 3)),
            ct_n=_floats([np.zeros(3) if p else c.plane_normal
                          for c, p in zip(ct, pair, strict=True)], (len(ct), 3)),
            ct_t1=_floats([t[0] for t in tang], (len(ct), 3)),
            ct_t2=_floats([t[1] for t in tang], (len(ct), 3)),
            ct_mu=_floats([c.mu for c in ct], -1), ct_eN=_floats([c.e_N for c in ct], -1),
            ct_eT=_floats([c.e_T for c in ct], -1),
            ct_k=_floats([c.k for c in ct], -1), ct_d=_floats([c.d for c in ct], -1),
            jf_dof=_ints(jf_dof), jf_tau=_floats(jf_tau, -1),
        )
