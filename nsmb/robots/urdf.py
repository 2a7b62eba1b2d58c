"""Serial chains from URDF files (:func:`load_urdf`), parsed by ``yourdfpy``.

The chain runs from ``base_link`` to ``tip_link`` along the URDF kinematic tree. Every
``revolute``, ``continuous`` (a revolute joint without position limits) and ``prismatic``
joint on that path becomes a joint of the :class:`~nsmb.robots.serial.SerialChain`, with
the URDF joint's origin as its placement ``X_i`` and its axis; link ``i``'s frame is the
URDF child link's frame. ``fixed`` joints on the path are folded into the next placement
(or, after the last movable joint, into the chain's ``tool``, whose frame is then
``tip_link``'s). Everything else attached to the links of the path — subtrees behind fixed
joints and behind movable joints off the path (e.g. a gripper's fingers), held at their
zero position clipped into their limits — is rigidly merged into the link it hangs from:
masses add up, centres of mass and inertia tensors are combined about the merged centre
(parallel-axis theorem) and expressed in the link frame. The URDF's joint limits,
``<dynamics damping friction>``, joint and link names, and the collision primitives of each
frame are kept on the chain as data.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.robots.serial import SerialChain

__all__ = ["CollisionShape", "load_urdf"]

_MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True, eq=False)
class CollisionShape:
    """One collision primitive of a URDF link, placed in a chain frame.

    Attributes
    ----------
    kind : {"box", "cylinder", "sphere", "mesh"}
    pose : ndarray (4, 4)
        Pose of the primitive's own frame in the chain frame it belongs to (a URDF
        cylinder's axis is its frame's ``z``).
    size : tuple of float
        ``box``: edge lengths ``(x, y, z)``; ``cylinder``: ``(radius, length)``;
        ``sphere``: ``(radius,)``; ``mesh``: the scale ``(s_x, s_y, s_z)``.
    filename : str or None
        The mesh's URI as written in the file (``mesh`` only; not loaded).
    link : str
        The URDF link it came from.
    """

    kind: str
    pose: NDArray[np.float64]
    size: tuple[float, ...]
    filename: str | None = None
    link: str = ""


def _origin(T: Any) -> NDArray[np.float64]:
    return np.eye(4) if T is None else np.array(T, dtype=np.float64)


def _float(v: Any, default: float = 0.0) -> float:
    return default if v is None else float(v)


def _collisions(link: Any, T: NDArray[np.float64]) -> list[CollisionShape]:
    """The link's collision primitives, placed by ``T`` (chain frame -> link frame)."""
    out = []
    for c in link.collisions:
        g = c.geometry
        pose = T @ _origin(c.origin)
        if g.box is not None:
            out.append(CollisionShape("box", pose, tuple(float(s) for s in g.box.size),
                                      link=link.name))
        elif g.cylinder is not None:
            out.append(CollisionShape("cylinder", pose, (float(g.cylinder.radius),
                                                         float(g.cylinder.length)),
                                      link=link.name))
        elif g.sphere is not None:
            out.append(CollisionShape("sphere", pose, (float(g.sphere.radius),),
                                      link=link.name))
        elif g.mesh is not None:
            s = g.mesh.scale
            scale = (1.0, 1.0, 1.0) if s is None else tuple(
                float(v) for v in np.broadcast_to(np.asarray(s, dtype=float), (3,)))
            out.append(CollisionShape("mesh", pose, scale, filename=str(g.mesh.filename),
                                      link=link.name))
    return out


class _Body:
    """Accumulated rigid content of one chain frame: inertial parts and collisions."""

    def __init__(self) -> None:
        self.parts: list[tuple[float, NDArray, NDArray]] = []  # (m, c, I about c), frame axes
        self.shapes: list[CollisionShape] = []

    def add(self, link: Any, T: NDArray[np.float64]) -> None:
        inl = link.inertial
        if inl is not None and _float(inl.mass) != 0.0:
            m = float(inl.mass)
            if not (np.isfinite(m) and m > 0):
                raise ValueError(f"link {link.name!r}: inertial mass must be > 0, got {m!r}")
            To = T @ _origin(inl.origin)
            Ic = np.zeros((3, 3)) if inl.inertia is None else np.array(inl.inertia, float)
            R = To[:3, :3]
            self.parts.append((m, To[:3, 3].copy(), R @ Ic @ R.T))
        self.shapes.extend(_collisions(link, T))

    def inertial(self) -> tuple[float, NDArray, NDArray]:
        """Total mass, centre of mass and centroidal inertia (parallel-axis theorem)."""
        m = sum(p[0] for p in self.parts)
        if m == 0.0:
            return 0.0, np.zeros(3), np.zeros((3, 3))
        c = sum(p[0] * p[1] for p in self.parts) / m
        Ic = np.zeros((3, 3))
        for mk, ck, Ik in self.parts:
            d = ck - c
            Ic += Ik + mk * (d @ d * np.eye(3) - np.outer(d, d))
        return m, c, 0.5 * (Ic + Ic.T)


def _rest_value(joint: Any) -> float:
    """Where an off-path movable joint is held: 0 clipped into its limits."""
    lim = joint.limit
    if joint.type == "continuous" or lim is None:
        return 0.0
    lo = -np.inf if lim.lower is None else float(lim.lower)
    hi = np.inf if lim.upper is None else float(lim.upper)
    return float(np.clip(0.0, lo, hi))


def _unit_axis(joint: Any) -> NDArray[np.float64]:
    a = np.array([1.0, 0.0, 0.0] if joint.axis is None else joint.axis, dtype=np.float64)
    nrm = float(np.linalg.norm(a))
    if not (np.all(np.isfinite(a)) and nrm > 1e-12):
        raise ValueError(f"joint {joint.name!r}: axis must be a nonzero vector, got "
                         f"{a.tolist()}")
    return a / nrm


def _motion(joint: Any, value: float) -> NDArray[np.float64]:
    from scipy.spatial.transform import Rotation

    M = np.eye(4)
    a = _unit_axis(joint)
    if joint.type == "prismatic":
        M[:3, 3] = value * a
    elif value != 0.0:
        M[:3, :3] = Rotation.from_rotvec(value * a).as_matrix()
    return M


def _check_type(joint: Any) -> None:
    if joint.type in ("floating", "planar"):
        raise ValueError(f"joint {joint.name!r} is {joint.type}; a serial chain supports "
                         f"revolute, continuous, prismatic and fixed joints")
    if joint.type not in _MOVABLE + ("fixed",):
        raise ValueError(f"joint {joint.name!r} has unknown type {joint.type!r}")


def load_urdf(path: str | Path, *, base_link: str | None = None, tip_link: str | None = None,
              gravity: ArrayLike = (0.0, 0.0, -9.81),
              inertia_check: Literal["physical", "psd"] = "physical",
              name: str | None = None) -> SerialChain:
    """The serial chain from ``base_link`` to ``tip_link`` of a URDF file.

    Parameters
    ----------
    path : str or Path
        The URDF file. Meshes are not loaded (their file names are kept).
    base_link : str, optional
        The chain's fixed base (frame 0, placed at the world origin; move it with
        ``chain.replace(base=...)``). Default: the tree's root link.
    tip_link : str, optional
        The end-effector link (the chain's tool frame). Default: the only leaf below
        ``base_link``; required when the tree has several.
    gravity : array_like (3,)
        Gravity in the world frame (m/s²).
    inertia_check : {"physical", "psd"}
        As in :class:`~nsmb.robots.serial.SerialChain` (``"psd"`` accepts merged or
        published inertias that break the triangle inequality).
    name : str, optional
        Chain label, default the URDF robot's name.

    Returns
    -------
    SerialChain
        ``convention="placements"``, one joint per movable URDF joint on the path, with
        ``position_limits`` (``±inf`` for continuous joints), ``velocity_limits`` and
        ``torque_limits`` (when every joint gives a positive one), ``damping`` and
        ``static_friction`` (0 where the file gives none; not part of ``friction``),
        ``joint_names``, ``link_names`` (frames ``0..n``) and ``collision`` (one tuple of
        :class:`CollisionShape` per frame ``0..n``).

    Raises
    ------
    ValueError
        For a missing file or link, a file without a serial path from ``base_link`` to
        ``tip_link``, a floating or planar (or mimic) joint on the path, a path without
        movable joints, or non-physical inertial data.
    """
    import yourdfpy

    p = Path(path)
    if not p.is_file():
        raise ValueError(f"path must be an existing URDF file, got {str(path)!r}")
    try:
        urdf = yourdfpy.URDF.load(str(p), build_scene_graph=False, load_meshes=False,
                                  load_collision_meshes=False)
    except Exception as exc:  # yourdfpy raises lxml / its own errors for malformed files
        raise ValueError(f"path {str(path)!r} is not a readable URDF file: {exc}") from exc
    robot = urdf.robot
    links = {lk.name: lk for lk in robot.links}
    if not links:
        raise ValueError(f"path {str(path)!r} has no links")
    parent_joint = {j.child: j for j in robot.joints}
    children: dict[str, list[Any]] = {}
    for j in robot.joints:
        children.setdefault(j.parent, []).append(j)
    roots = [nm for nm in links if nm not in parent_joint]
    if base_link is None:
        if len(roots) != 1:
            raise ValueError(f"base_link must be given: the file has roots {roots}")
        base_link = roots[0]
    for arg, val in (("base_link", base_link), ("tip_link", tip_link)):
        if val is not None and val not in links:
            raise ValueError(f"{arg} {val!r} is not a link of {str(path)!r}; links: "
                             f"{sorted(links)}")
    if tip_link is None:
        leaves, stack = [], [base_link]
        while stack:
            lk = stack.pop()
            kids = children.get(lk, [])
            if not kids:
                leaves.append(lk)
            stack.extend(j.child for j in kids)
        if len(leaves) != 1:
            raise ValueError(f"tip_link must be given: below {base_link!r} the tree has "
                             f"leaves {sorted(leaves)}")
        tip_link = leaves[0]
    # the path, tip -> base
    path_joints: list[Any] = []
    lk = tip_link
    while lk != base_link:
        if lk not in parent_joint:
            raise ValueError(f"no serial path from base_link {base_link!r} to tip_link "
                             f"{tip_link!r}: {base_link!r} is not an ancestor of "
                             f"{tip_link!r}")
        j = parent_joint[lk]
        path_joints.append(j)
        lk = j.parent
    path_joints.reverse()
    on_path = {j.name for j in path_joints}
    for j in path_joints:
        _check_type(j)
        if j.type in _MOVABLE and j.mimic is not None:
            raise ValueError(f"joint {j.name!r} mimics {j.mimic.joint!r}; mimic joints are "
                             f"not supported on the chain's path")
    movable = [j for j in path_joints if j.type in _MOVABLE]
    if not movable:
        raise ValueError(f"no movable joint on the path from {base_link!r} to {tip_link!r}")

    def fold(body: _Body, link_name: str, T: NDArray[np.float64]) -> None:
        """Add ``link_name`` (at ``T`` in the frame of ``body``) and its off-path subtree."""
        body.add(links[link_name], T)
        for j in children.get(link_name, []):
            if j.name in on_path:
                continue
            _check_type(j)
            Tj = T @ _origin(j.origin)
            if j.type in _MOVABLE:
                Tj = Tj @ _motion(j, _rest_value(j))
            fold(body, j.child, Tj)

    bodies = [_Body()]
    acc = np.eye(4)  # current chain frame -> current URDF link frame
    placements, axes, types = [], [], []
    fold(bodies[0], base_link, acc)
    for j in path_joints:
        if j.type == "fixed":
            acc = acc @ _origin(j.origin)
        else:
            placements.append(acc @ _origin(j.origin))
            axes.append(_unit_axis(j))
            types.append("prismatic" if j.type == "prismatic" else "revolute")
            bodies.append(_Body())
            acc = np.eye(4)
        fold(bodies[-1], j.child, acc)
    tool = acc
    n = len(movable)
    masses, com, inertia = np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3, 3))
    for k in range(n):
        masses[k], com[k], inertia[k] = bodies[k + 1].inertial()
    lower, upper, vel, eff, damp, fric = ([] for _ in range(6))
    for j in movable:
        lim = j.limit
        cont = j.type == "continuous" or lim is None
        lower.append(-np.inf if cont or lim.lower is None else float(lim.lower))
        upper.append(np.inf if cont or lim.upper is None else float(lim.upper))
        vel.append(0.0 if lim is None else _float(lim.velocity))
        eff.append(0.0 if lim is None else _float(lim.effort))
        dyn = j.dynamics
        damp.append(0.0 if dyn is None else _float(dyn.damping))
        fric.append(0.0 if dyn is None else _float(dyn.friction))
    vel_a, eff_a = np.array(vel), np.array(eff)
    link_names = (base_link,) + tuple(j.child for j in movable)
    try:
        return SerialChain.from_placements(
            np.array(placements), np.array(axes), tuple(types), masses=masses, com=com,
            inertia=inertia, tool=tool, gravity=gravity,
            torque_limits=eff_a if np.all(eff_a > 0) else None,
            position_limits=np.column_stack([lower, upper]),
            velocity_limits=vel_a if np.all(vel_a > 0) else None,
            damping=damp, static_friction=fric, joint_names=tuple(j.name for j in movable),
            link_names=link_names, collision=tuple(tuple(b.shapes) for b in bodies),
            inertia_check=inertia_check, name=name or robot.name or p.stem)
    except ValueError as exc:
        raise ValueError(f"{str(path)!r}, chain {base_link!r} -> {tip_link!r} (links "
                         f"{list(link_names[1:])} are chain links 0..{n - 1}): {exc}") from exc
