"""The visual scene of an engine :class:`nsmb.model.Model`.

Every body, obstacle and contact of the model gets a visual counterpart with the
engine's own conventions (nsmb/geometry.py): rigid bodies are ``(x, y, φ)``
frames, chain link ``i`` has its origin at joint ``i`` with angle
``q_1 + … + q_i``, a box or segment contacts with its corners / end circles
(labels ``a/b#k``), the normal points from ``b`` into ``a`` and ``t = R_90 n``.
Planar shapes are extruded along z by a depth scaled to the model.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from nsmb.viz import scene as sc
from nsmb.viz import shapes as sh
from nsmb.viz.transforms import from_rp, planar_pose, translation

PALETTE = (0xE07020, 0x2CA0A0, 0xC0A030, 0x9060C0, 0x60A040, 0xD04060)
CHAIN_COLOR, TIP_COLOR, OBSTACLE_COLOR = 0x4060A0, 0x203060, 0x777777


def _feature_points(body) -> list[tuple[tuple[float, float], float]]:
    """Contact features ``(local point, radius)`` of a model body, as the engine expands them."""
    if hasattr(body, "chain"):
        L = np.asarray(body.chain.lengths, dtype=float)
        tip = body.tip_offset if body.tip_offset is not None else (float(L[-1]), 0.0)
        return [(tuple(tip), float(body.tip_radius))]
    return [] if body.shape is None else list(body.shape.points())


def _frame_name(body) -> str:
    """Visual body carrying the contact features of ``body`` (a chain's last link)."""
    if hasattr(body, "chain"):
        return f"{body.name}_link{len(body.chain.lengths)}"
    return body.name


def _size(model) -> float:
    """A characteristic length of the model's bodies (for depths and obstacle sizes)."""
    s = []
    for b in model.bodies:
        if hasattr(b, "chain"):
            s.append(float(np.sum(b.chain.lengths)))
        elif b.shape is not None:
            shp = b.shape
            s.append(2.0 * float(getattr(shp, "radius", 0.0) or 0.0))
            s.append(2.0 * float(getattr(shp, "half_width", 0.0)))
            s.append(2.0 * float(getattr(shp, "half_length", 0.0)))
    s = [v for v in s if v > 0]
    return max(s) if s else 0.2


def visual_scene(model: Any, q_samples: np.ndarray | None = None, name: str | None = None
                 ) -> sc.VisualScene:
    """Build the :class:`~nsmb.viz.scene.VisualScene` of an engine model.

    Parameters
    ----------
    model : nsmb.model.Model
    q_samples : (k, n_q) array, optional
        Configurations the replay will show; they size the half-planes so the
        ground spans the motion (default: a few body sizes around the origin).
    name : str, optional
        Scene name (default: ``model.name``).
    """
    size = _size(model)
    depth = 0.25 * size
    bodies: list[sc.VisualBody] = []
    off = 0
    k_color = 0
    for b in model.bodies:
        n = int(b.n_dof)
        if hasattr(b, "chain"):
            L = tuple(float(v) for v in np.asarray(b.chain.lengths, dtype=float))
            base = tuple(float(v) for v in np.asarray(b.chain.base, dtype=float))
            width = 0.1 * max(L)
            for link in range(n):
                vis = [sc.Visual(sh.Link(L[link], width, 0.5 * depth), CHAIN_COLOR)]
                if link == n - 1 and b.tip_radius > 0:
                    tip = b.tip_offset if b.tip_offset is not None else (L[-1], 0.0)
                    vis.append(sc.Visual(sh.Disk(b.tip_radius, 0.6 * depth), TIP_COLOR,
                                         translation((tip[0], tip[1], 0.0))))
                bodies.append(sc.VisualBody(
                    f"{b.name}_link{link + 1}", tuple(vis),
                    sc.PlanarChainPose(base, L, tuple(range(off, off + n)), link)))
        else:
            color = PALETTE[k_color % len(PALETTE)]
            k_color += 1
            shp = b.shape
            kind = type(shp).__name__
            if kind == "Disk":
                vis = sc.Visual(sh.Disk(shp.radius, depth), color)
            elif kind == "Box":
                vis = sc.Visual(sh.Box((2 * shp.half_width, 2 * shp.half_height, depth)), color)
            elif kind == "Segment":
                w = max(2.0 * shp.radius, 0.05 * shp.half_length)
                vis = sc.Visual(sh.Link(2 * shp.half_length, w, 0.5 * depth), color,
                                translation((-shp.half_length, 0.0, 0.0)))
            else:  # no contact shape: a small marker at the centre of mass
                vis = sc.Visual(sh.Sphere(0.05 * size), color)
            bodies.append(sc.VisualBody(b.name, (vis,), sc.PlanarPose(off, off + 1, off + 2)))
        off += n

    # obstacles: half-planes sized to the motion, pegs as disks
    centre, span = np.zeros(2), 4.0 * size
    if q_samples is not None and len(q_samples):
        tmp = sc.VisualScene("tmp", tuple(bodies))
        pts = np.vstack([tmp.poses(q)[:, :2, 3] for q in np.asarray(q_samples, dtype=float)])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre, span = 0.5 * (lo + hi), float(np.linalg.norm(hi - lo)) + 3.0 * size
    for o in model.obstacles:
        if type(o).__name__ == "HalfPlane":
            p, nrm = np.asarray(o.point, dtype=float), np.asarray(o.normal, dtype=float)
            tvec = np.array([nrm[1], -nrm[0]])  # local +x along the surface, +y = normal
            R = np.array([[tvec[0], nrm[0], 0.0], [tvec[1], nrm[1], 0.0], [0.0, 0.0, 1.0]])
            # centre the slab on the projection of the scene centre onto the line
            c = p + tvec * float(tvec @ (centre - p))
            T = from_rp(R, (c[0], c[1], 0.0))
            length = 2.0 * span
            bodies.append(sc.VisualBody(
                o.name, (sc.Visual(sh.Ground(length, 0.04 * span, 1.2 * depth), OBSTACLE_COLOR),),
                sc.FixedPose(T), frame_camera=False))
        else:
            bodies.append(sc.VisualBody(
                o.name, (sc.Visual(sh.Disk(max(o.radius, 1e-3), 1.2 * depth), OBSTACLE_COLOR),),
                sc.FixedPose(planar_pose(o.center[0], o.center[1], 0.0))))

    by_name = {b.name: b for b in model.bodies}
    obstacles = {o.name: o for o in model.obstacles}
    contacts: list = []
    labels: list[str] = []
    for c in model.contacts:
        a = by_name[c.a]
        feats = _feature_points(a)
        for k, (loc, r) in enumerate(feats):
            pa = (float(loc[0]), float(loc[1]), 0.0)
            if c.b in obstacles:
                o = obstacles[c.b]
                if type(o).__name__ == "HalfPlane":
                    contacts.append(sc.PointPlaneContact(
                        _frame_name(a), None, pa, (o.point[0], o.point[1], 0.0),
                        (o.normal[0], o.normal[1], 0.0), float(r)))
                else:
                    contacts.append(sc.CircleCircleContact(
                        _frame_name(a), None, pa, float(r), (o.center[0], o.center[1], 0.0),
                        float(o.radius)))
            else:
                bb = by_name[c.b]
                (lb, rb), = _feature_points(bb)
                contacts.append(sc.CircleCircleContact(
                    _frame_name(a), _frame_name(bb), pa, float(r),
                    (float(lb[0]), float(lb[1]), 0.0), float(rb)))
            labels.append(f"{c.a}/{c.b}" if len(feats) == 1 else f"{c.a}/{c.b}#{k}")
    names = list(getattr(model, "contact_labels", labels)) or labels
    if len(names) != len(contacts):
        names = labels
    safe = tuple(s.replace("/", "|") for s in names)  # meshcat paths split on '/'
    return sc.VisualScene(name or getattr(model, "name", "") or "model", tuple(bodies),
                          tuple(contacts), planar=True, contact_names=safe)


def scene_for_run(data) -> sc.VisualScene:
    """Rebuild the model of a saved run from its metadata and convert it.

    ``nsmb run`` records ``problem`` and ``parameters`` in the trajectory
    metadata; the scene registry (:func:`nsmb.scenes.get_scene`) builds the
    model from them (``Scene.build(params).model``).

    Raises
    ------
    ValueError
        If the metadata names no problem, the problem is unknown, or its scene
        has no ``build`` (scenes with a custom ``run`` must write ``visual.json``).
    """
    problem = data.problem
    if problem is None:
        raise ValueError(f"run {str(data.source)!r} has no visual.json and its metadata names "
                         "no problem to rebuild the model from")
    if problem in _NON_MODEL_SCENES:
        return _NON_MODEL_SCENES[problem](data)
    from nsmb.scenes import get_scene

    scene = get_scene(problem)
    if scene.build is None:
        raise ValueError(f"problem {problem!r} has no model builder and its run directory "
                         f"{str(data.source)!r} has no visual.json")
    raw = data.meta.get("parameters", {}) or {}
    params = {k: (tuple(v) if isinstance(v, list) else v) for k, v in raw.items()
              if k in scene.defaults}
    model = scene.build(scene.params(params)).model
    if model.n_q != data.q.shape[1]:
        raise ValueError(f"problem {problem!r} rebuilt with {model.n_q} coordinates but the "
                         f"trajectory has {data.q.shape[1]}")
    idx = np.unique(np.linspace(0, data.t.size - 1, min(50, data.t.size)).astype(int))
    return visual_scene(model, data.q[idx], name=problem)


def _disk_pile_scene(data) -> sc.VisualScene:
    """``disk-pile`` has no engine Model (own sparse step, no contact columns): n disks of
    radius ``r`` in the box of :func:`nsmb.scenes.disk_pile.box_width` (floor y = 0, walls
    x = ±width/2)."""
    from nsmb.scenes.disk_pile import box_width

    p = data.meta.get("parameters", {}) or {}
    n, r = int(p.get("n", data.q.shape[1] // 3)), float(p.get("r", 0.05))
    if 3 * n != data.q.shape[1]:
        raise ValueError(f"disk-pile run has {data.q.shape[1]} coordinates for n={n} disks")
    w = float(box_width(n))
    depth, slab = 0.5 * r, 0.04 * w
    bodies = [sc.VisualBody(f"disk{i}", (sc.Visual(sh.Disk(r, depth),
                                                   PALETTE[i % len(PALETTE)]),),
                            sc.PlanarPose(3 * i, 3 * i + 1, 3 * i + 2)) for i in range(n)]
    height = float(max(data.q[:, 1::3].max() + 2 * r, w))
    walls = (("floor", planar_pose(0.0, 0.0, 0.0), w + 2 * slab),
             ("wall_left", planar_pose(-w / 2, height / 2, -np.pi / 2), height),
             ("wall_right", planar_pose(w / 2, height / 2, np.pi / 2), height))
    for name, T, length in walls:
        bodies.append(sc.VisualBody(name, (sc.Visual(sh.Ground(length, slab, 1.2 * depth),
                                                     OBSTACLE_COLOR),), sc.FixedPose(T)))
    return sc.VisualScene("disk-pile", tuple(bodies))


def _ft_impedance_scene(data) -> sc.VisualScene:
    """``ft-impedance-*``: the Puma 560 (:func:`nsmb.robots.puma560`, standard DH, tool =
    frame 6) against the compliant wall ``n·p = −a4``, ``n = +y`` (spec ch2 (2.33), (2.107)).

    Links are capsules between consecutive frame origins (forward kinematics per frame);
    the contact point is the end-effector origin.
    """
    from nsmb.robots import puma560
    from nsmb.robots.dynamics import fk
    from nsmb.viz.transforms import align_z, rot_x

    p = data.meta.get("parameters", {}) or {}
    a4 = float(p.get("a4", 0.6))
    chain = puma560(friction=False)
    if data.q.shape[1] != chain.n:
        raise ValueError(f"ft-impedance run has {data.q.shape[1]} joints, the Puma 560 has "
                         f"{chain.n}")
    T0 = fk(chain, data.q[0])
    bodies = []
    for k in range(chain.n):
        L = float(np.linalg.norm(T0[k + 1, :3, 3] - T0[k, :3, 3]))
        if L < 1e-6:
            continue

        def seg(q, k=k):
            T = fk(chain, q)
            return from_rp(align_z(T[k + 1, :3, 3] - T[k, :3, 3]), T[k, :3, 3])

        bodies.append(sc.VisualBody(f"link{k + 1}", (sc.Visual(sh.Capsule(0.035, L),
                                                              CHAIN_COLOR),),
                                    sc.FunctionPose(seg)))

    def tool(q):
        return fk(chain, q)[-1] @ chain.tool

    bodies.append(sc.VisualBody("tool", (sc.Visual(sh.Sphere(0.03), TIP_COLOR),),
                                sc.FunctionPose(tool)))
    pe = np.stack([tool(q)[:3, 3] for q in data.q[:: max(1, len(data.q) // 20)]])
    c = pe.mean(axis=0)
    wall_T = from_rp(rot_x(-np.pi / 2)[:3, :3], (c[0], -a4, c[2]))
    bodies.append(sc.VisualBody("wall", (sc.Visual(sh.Ground(0.8, 0.02, 0.02, spatial=True),
                                                   OBSTACLE_COLOR, opacity=0.6),),
                                sc.FixedPose(wall_T), frame_camera=False))
    contacts = (sc.PointPlaneContact("tool", None, (0.0, 0.0, 0.0), (0.0, -a4, 0.0),
                                     (0.0, 1.0, 0.0)),)
    return sc.VisualScene(data.problem, tuple(bodies), contacts, planar=False,
                          contact_names=("wall",), camera_dir=(1.6, 0.5, 0.6))


def _teleop_scene(data) -> sc.VisualScene:
    """``teleop-delay`` / ``teleop-robots``: schematic of the 1-DOF axes
    (:func:`nsmb.viz.teleop.teleop_scene`)."""
    from nsmb.viz.teleop import teleop_scene

    return teleop_scene(data)


_NON_MODEL_SCENES = {"disk-pile": _disk_pile_scene,
                     "ft-impedance-setpoint": _ft_impedance_scene,
                     "ft-impedance-tracking": _ft_impedance_scene,
                     "teleop-delay": _teleop_scene,
                     "teleop-robots": _teleop_scene}
