"""Replay of a run directory that holds several sub-runs (``DIR/replay_group.json``).

A study such as ``compare-grasps`` writes one engine run per case into
sub-directories (each replayable on its own: ``nsmb replay DIR/pair_3_fixed``) and
an index ``replay_group.json``::

    {"title": "...", "runs": [{"dir": "pair_0_fixed", "label": "..."}, ...],
     "overlay": {"dirs": ["pair_3_contact", "pair_3_fixed"],
                 "labels": ["contact grasp", "fixed grasp"]}}

``nsmb replay DIR`` then lists the sub-runs and replays the ``overlay``: the first
run drawn solid, the others translucent on top of it (same time grid required),
so the difference between, e.g., the welded and the frictional grasp is seen
frame by frame.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from nsmb.viz import scene as sc
from nsmb.viz.replay_data import ReplayData, load_replay

INDEX = "replay_group.json"
GHOST_OPACITY = 0.35


def write_group(out: str | Path, title: str, runs: list[tuple[str, str]],
                overlay: list[str], overlay_labels: list[str]) -> Path:
    """Write ``out/replay_group.json``: ``runs`` as (sub-directory, label) pairs and the
    sub-directories of the default ``overlay`` (first solid, the rest translucent)."""
    if len(overlay) != len(overlay_labels) or not overlay:
        raise ValueError(f"overlay ({overlay!r}) and overlay_labels ({overlay_labels!r}) must "
                         "be non-empty and of equal length")
    p = Path(out) / INDEX
    p.write_text(json.dumps({"title": title, "runs": [{"dir": d, "label": lab}
                                                       for d, lab in runs],
                             "overlay": {"dirs": list(overlay),
                                         "labels": list(overlay_labels)}}, indent=1))
    return p


def is_group(path: str | Path) -> bool:
    """Whether ``path`` is a run directory with a sub-run index."""
    return Path(path).is_dir() and (Path(path) / INDEX).is_file()


def _shift(source, off: int):
    if isinstance(source, sc.PlanarPose):
        return sc.PlanarPose(source.ix + off, source.iy + off,
                             None if source.iphi is None else source.iphi + off)
    if isinstance(source, sc.PlanarChainPose):
        return dataclasses.replace(source, q_index=tuple(i + off for i in source.q_index))
    if isinstance(source, sc.SpatialPose):
        return sc.SpatialPose(tuple(i + off for i in source.ipos),
                              None if source.iquat is None
                              else tuple(i + off for i in source.iquat))
    if isinstance(source, sc.JointPose):
        return sc.JointPose(source.T, source.index + off, source.kind, source.scale)
    if isinstance(source, sc.FixedPose):
        return source
    raise ValueError(f"cannot overlay a body with a {type(source).__name__} pose source")


def load_group(path: str | Path) -> tuple[ReplayData, sc.VisualScene, str]:
    """The overlay of a group directory: merged data (``q`` = the runs' ``q`` side by side,
    contacts of the first run), its scene, and a message listing the sub-runs.

    Raises
    ------
    ValueError
        If the index is malformed, a sub-run is missing, or the runs' time grids differ.
    """
    from nsmb.viz.resolve import resolve_scene

    root = Path(path)
    try:
        index = json.loads((root / INDEX).read_text())
        dirs, labels = index["overlay"]["dirs"], index["overlay"]["labels"]
        runs = index.get("runs", [])
    except (KeyError, TypeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{str(root / INDEX)!r} is not a valid sub-run index ({exc})") from exc
    datas, scenes = [], []
    for d in dirs:
        data = load_replay(root / d)
        datas.append(data)
        scenes.append(resolve_scene(data))
    first = datas[0]
    for d, data in zip(dirs[1:], datas[1:], strict=True):
        if data.t.shape != first.t.shape or not np.allclose(data.t, first.t, rtol=0, atol=1e-12):
            raise ValueError(f"sub-run {d!r} has a different time grid than {dirs[0]!r}; "
                             "an overlay needs equal grids")
    bodies = list(scenes[0].bodies)
    names = {b.name for b in bodies}
    off = first.q.shape[1]
    for tag, data, scene in zip(labels[1:], datas[1:], scenes[1:], strict=True):
        prefix = "".join(c if c.isalnum() else "_" for c in tag)
        for b in scene.bodies:
            if isinstance(b.source, sc.FixedPose) and b.name in names:
                continue  # the same obstacle: drawn once
            vis = tuple(dataclasses.replace(v, opacity=min(v.opacity, GHOST_OPACITY))
                        for v in b.visuals)
            bodies.append(sc.VisualBody(f"{prefix}_{b.name}", vis, _shift(b.source, off),
                                        b.frame_camera))
        off += data.q.shape[1]
    s0 = scenes[0]
    caption = (f"{index.get('title', root.name)}: overlay of {dirs[0]} ({labels[0]}, solid)"
               + "".join(f" and {d} ({lab}, translucent)"
                         for d, lab in zip(dirs[1:], labels[1:], strict=True))
               + ". Each sub-run replays on its own: nsmb replay DIR/<sub-run>.")
    scene = sc.VisualScene(f"{s0.name} overlay", tuple(bodies), s0.contacts, s0.planar,
                           s0.contact_names, s0.camera_dir, caption, s0.playback_speed)
    merged = dataclasses.replace(first, q=np.hstack([d.q for d in datas]),
                                 u=np.hstack([d.u for d in datas]), source=root)
    listing = "\n".join(f"  {r['dir']:<20s} {r.get('label', '')}" for r in runs)
    message = (f"{root} holds {len(runs)} sub-runs (each replayable: nsmb replay "
               f"{root}/<sub-run>):\n{listing}\nreplaying the overlay of "
               + " + ".join(dirs))
    return merged, scene, message
