"""Replay geometry of ``ft-impedance-*`` (``visual.json``, :mod:`nsmb.viz.serialize`).

The Puma + wall loop runs on its own arm model, not an engine ``Model`` that
:func:`nsmb.viz.from_model.visual_scene` could draw, so the two registry entries
(:attr:`nsmb.studies.base.Scene.visual`) name :func:`ft_impedance_visual`, called when the run
is written; ``nsmb replay DIR`` then needs only the saved files.
"""

from __future__ import annotations

import numpy as np

from nsmb.viz import scene as sc
from nsmb.viz import shapes as sh
from nsmb.viz.from_model import CHAIN_COLOR, OBSTACLE_COLOR, TIP_COLOR
from nsmb.viz.transforms import from_rp, rot_x


def ft_impedance_visual(traj) -> sc.VisualScene:
    """``ft-impedance-*``: the Puma 560 (:func:`nsmb.robots.puma560`, standard DH, tool =
    frame 6) against the compliant wall ``n·p = −a4``, ``n = +y`` (thesis (2.33), (2.107)).

    Links are capsules between consecutive frame origins; the contact point is the end
    effector's origin. Every pose is a :class:`~nsmb.viz.scene.SerialChainPose` (the DH table
    as data), so the scene serializes.
    """
    from nsmb.robots import puma560
    from nsmb.robots.dynamics import fk

    p = traj.metadata.get("parameters", {}) or {}
    a4 = float(p.get("a4", 0.6))
    q = np.asarray(traj.q)
    chain = puma560(friction=False)
    if q.shape[1] != chain.n:
        raise ValueError(f"ft-impedance run has {q.shape[1]} joints, the Puma 560 has "
                         f"{chain.n}")
    joints = tuple(range(chain.n))
    T0 = fk(chain, q[0])
    bodies = []
    for k in range(chain.n):
        L = float(np.linalg.norm(T0[k + 1, :3, 3] - T0[k, :3, 3]))
        if L < 1e-6:
            continue
        seg = sc.SerialChainPose(chain.dh, chain.base, joints, k, kind="segment",
                                 modified=chain.modified)
        bodies.append(sc.VisualBody(f"link{k + 1}", (sc.Visual(sh.Capsule(0.035, L),
                                                              CHAIN_COLOR),), seg))
    tool = sc.SerialChainPose(chain.dh, chain.base, joints, chain.n, modified=chain.modified,
                              tool=chain.tool)
    bodies.append(sc.VisualBody("tool", (sc.Visual(sh.Sphere(0.03), TIP_COLOR),), tool))
    pe = np.stack([tool.pose(qk)[:3, 3] for qk in q[:: max(1, len(q) // 20)]])
    c = pe.mean(axis=0)
    wall_T = from_rp(rot_x(-np.pi / 2)[:3, :3], (c[0], -a4, c[2]))
    bodies.append(sc.VisualBody("wall", (sc.Visual(sh.Ground(0.8, 0.02, 0.02, spatial=True),
                                                   OBSTACLE_COLOR, opacity=0.6),),
                                sc.FixedPose(wall_T), frame_camera=False))
    contacts = (sc.PointPlaneContact("tool", None, (0.0, 0.0, 0.0), (0.0, -a4, 0.0),
                                     (0.0, 1.0, 0.0)),)
    return sc.VisualScene(traj.metadata.get("problem", "ft-impedance"), tuple(bodies),
                          contacts, planar=False, contact_names=("wall",),
                          camera_dir=(1.6, 0.5, 0.6))
