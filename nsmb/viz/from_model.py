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


def _is_polygon(body) -> bool:
    """True for a rigid body whose shape is a convex polygon (a box)."""
    shape = getattr(body, "shape", None)
    return shape is not None and getattr(shape, "is_polygon", lambda: False)()


def _polygon_contact(a_name: str, a, k: int, pa: tuple, r: float, b_name: str, b,
                     role: int) -> sc.PointPolygonContact:
    """Point ``k`` of ``a`` against the edges of ``b``'s polygon, as the engine expands it."""
    from nsmb.model import CONE_SLACK, EDGE_MARGIN, INACTIVE_GAP

    verts = tuple((float(v[0]), float(v[1]), 0.0) for v, _ in b.shape.points())
    a_verts = (tuple((float(v[0]), float(v[1]), 0.0) for v, _ in a.shape.points())
               if _is_polygon(a) else ())
    return sc.PointPolygonContact(_frame_name(a), _frame_name(b), pa, float(r), verts, a_verts,
                                  k if a_verts else -1, role, EDGE_MARGIN, CONE_SLACK,
                                  INACTIVE_GAP)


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
            if hasattr(shp, "vertices"):
                s.append(2.0 * float(np.linalg.norm(np.asarray(shp.vertices), axis=1).max()))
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
            elif kind == "Polygon":
                vis = sc.Visual(sh.Prism(shp.vertices, depth), color)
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
            elif _is_polygon(by_name[c.b]):
                contacts.append(_polygon_contact(c.a, a, k, pa, r, c.b, by_name[c.b], 0))
            else:
                bb = by_name[c.b]
                (lb, rb), = _feature_points(bb)
                contacts.append(sc.CircleCircleContact(
                    _frame_name(a), _frame_name(bb), pa, float(r),
                    (float(lb[0]), float(lb[1]), 0.0), float(rb)))
            labels.append(f"{c.a}/{c.b}" if len(feats) == 1 else f"{c.a}/{c.b}#{k}")
        if c.b in by_name and _is_polygon(by_name[c.b]) and _is_polygon(a):
            for k, (loc, r) in enumerate(_feature_points(by_name[c.b])):
                contacts.append(_polygon_contact(c.b, by_name[c.b], k,
                                                 (float(loc[0]), float(loc[1]), 0.0), r, c.a,
                                                 a, 1))
                labels.append(f"{c.a}/{c.b}#b{k}")
        elif c.b in by_name and _is_polygon(by_name[c.b]):
            bb = by_name[c.b]
            circles = [(loc, r) for loc, r in feats if r > 0.0]
            for j, (loc, r) in enumerate(circles):
                for k, (vb, _) in enumerate(_feature_points(bb)):
                    contacts.append(sc.CircleCircleContact(
                        _frame_name(bb), _frame_name(a), (float(vb[0]), float(vb[1]), 0.0),
                        0.0, (float(loc[0]), float(loc[1]), 0.0), float(r)))
                    labels.append(f"{c.a}/{c.b}#b{k}" if len(circles) == 1
                                  else f"{c.a}/{c.b}#b{k}.{j}")
    names = list(getattr(model, "contact_labels", labels)) or labels
    if len(names) != len(contacts):
        names = labels
    safe = tuple(s.replace("/", "|") for s in names)  # meshcat paths split on '/'
    return sc.VisualScene(name or getattr(model, "name", "") or "model", tuple(bodies),
                          tuple(contacts), planar=True, contact_names=safe)


def run_visual(traj, name: str | None = None) -> sc.VisualScene:
    """The visual scene of an engine trajectory that carries its ``model``.

    The half-planes are sized to up to 50 recorded configurations; the scene is named
    ``name``, else after the run's ``problem``, else the model.

    Raises
    ------
    ValueError
        The trajectory has no model, or its ``q`` does not match the model's coordinates.
    """
    model = getattr(traj, "model", None)
    if model is None:
        raise ValueError("the trajectory carries no engine model")
    q = np.asarray(traj.q)
    if q.ndim != 2 or q.shape[1] != model.n_q:
        raise ValueError(f"trajectory q has shape {q.shape}, the model has {model.n_q} "
                         "coordinates")
    idx = np.unique(np.linspace(0, len(q) - 1, min(50, len(q))).astype(int))
    meta = getattr(traj, "metadata", {}) or {}
    return visual_scene(model, q[idx], name=name or meta.get("problem", model.name))


def spatial_contacts(model: Any, names: dict[tuple[str, int], str]) -> tuple:
    """The replay contacts of a :class:`nsmb.spatial.SpatialModel`'s point contacts, in its
    order (one per contact column of a run), for a scene that draws the model's frames
    itself.

    ``names`` maps a frame's owner, ``("body", j)`` or ``("chain", i)``, to the visual body
    drawn at that owner's frame (a chain's at its **tool** frame: ``Frame.chain(i)``, the
    only chain frame a contact may use here). A sphere–plane contact is a
    :class:`~nsmb.viz.scene.PointPlaneContact` (the sphere's centre is the frame's position
    in its owner; the plane is the world's or its frame's owner's, with its point and normal
    moved into the owner's axes); a sphere–sphere contact a
    :class:`~nsmb.viz.scene.CircleCircleContact`.
    """
    from nsmb.spatial.model import Frame

    def owner(fr: Frame) -> str:
        if fr.owner == "chain" and fr.link != -1:
            raise ValueError(f"spatial_contacts: chain frames other than the tool "
                             f"(link -1) are not drawn, got link {fr.link}")
        try:
            return names[(fr.owner, fr.index)]
        except KeyError:
            raise ValueError(f"names has no visual body for the frame owner "
                             f"{(fr.owner, fr.index)!r}") from None

    from nsmb.spatial.model import SphereContact

    out = []
    for c in model.contacts:
        if isinstance(c, SphereContact):  # centres in their owners' frames
            b = None if c.b.owner == "world" else owner(c.b)
            out.append(sc.CircleCircleContact(
                owner(c.a), b, tuple(float(x) for x in c.a.position), float(c.radius_a),
                tuple(float(x) for x in c.b.position), float(c.radius_b)))
            continue
        pf = c.plane_frame
        p0, n = np.asarray(c.plane_point, float), np.asarray(c.plane_normal, float)
        b = None
        if pf is not None and pf.owner != "world":
            R = np.eye(3) if pf.rotation is None else np.asarray(pf.rotation)
            p0, n, b = np.asarray(pf.position) + R @ p0, R @ n, owner(pf)
        elif pf is not None:  # a frame fixed in the world
            R = np.eye(3) if pf.rotation is None else np.asarray(pf.rotation)
            p0, n = np.asarray(pf.position) + R @ p0, R @ n
        out.append(sc.PointPlaneContact(owner(c.sphere), b,
                                        tuple(float(x) for x in c.sphere.position),
                                        tuple(float(x) for x in p0),
                                        tuple(float(x) for x in n), float(c.radius)))
    return tuple(out)
