"""Replay geometry of ``disk-pile`` (``visual.json``, :mod:`nsmb.viz.serialize`).

The pile's trajectory carries no model (its per-contact arrays have no columns), so its
registry entry (:attr:`nsmb.studies.base.Scene.visual`) names :func:`disk_pile_visual`, called
when the run is written; ``nsmb replay DIR`` then needs only the saved files.
"""

from __future__ import annotations

import numpy as np

from nsmb.viz import scene as sc
from nsmb.viz import shapes as sh
from nsmb.viz.from_model import OBSTACLE_COLOR, PALETTE
from nsmb.viz.transforms import planar_pose


def disk_pile_visual(traj) -> sc.VisualScene:
    """``disk-pile``: ``n`` disks of radius ``r`` in the box of
    :func:`nsmb.studies.disk_pile.scene.box_width` (floor y = 0, walls x = ±width/2)."""
    from nsmb.studies.disk_pile.scene import box_width

    p = traj.metadata.get("parameters", {}) or {}
    q = np.asarray(traj.q)
    n, r = int(p.get("n", q.shape[1] // 3)), float(p.get("r", 0.05))
    if 3 * n != q.shape[1]:
        raise ValueError(f"disk-pile run has {q.shape[1]} coordinates for n={n} disks")
    w = float(box_width(n))
    depth, slab = 0.5 * r, 0.04 * w
    bodies = [sc.VisualBody(f"disk{i}", (sc.Visual(sh.Disk(r, depth),
                                                   PALETTE[i % len(PALETTE)]),),
                            sc.PlanarPose(3 * i, 3 * i + 1, 3 * i + 2)) for i in range(n)]
    height = float(max(q[:, 1::3].max() + 2 * r, w))
    walls = (("floor", planar_pose(0.0, 0.0, 0.0), w + 2 * slab),
             ("wall_left", planar_pose(-w / 2, height / 2, -np.pi / 2), height),
             ("wall_right", planar_pose(w / 2, height / 2, np.pi / 2), height))
    for name, T, length in walls:
        bodies.append(sc.VisualBody(name, (sc.Visual(sh.Ground(length, slab, 1.2 * depth),
                                                     OBSTACLE_COLOR),), sc.FixedPose(T)))
    return sc.VisualScene("disk-pile", tuple(bodies))
