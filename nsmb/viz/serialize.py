"""JSON form of a :class:`~nsmb.viz.scene.VisualScene` (``DIR/visual.json``).

A run directory may carry its visual description, so ``nsmb replay`` can draw
it without rebuilding the model. Only data pose sources serialize
(:class:`FunctionPose` holds code and raises ``ValueError``).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from nsmb.viz import scene as sc
from nsmb.viz import shapes as sh

_SHAPES = {c.__name__: c for c in (sh.Sphere, sh.Disk, sh.Box, sh.Link, sh.Ground, sh.Capsule,
                                   sh.Arrow, sh.Prism)}
_SOURCES = {c.__name__: c for c in (sc.FixedPose, sc.PlanarPose, sc.PlanarChainPose,
                                    sc.SpatialPose, sc.JointPose, sc.SerialChainPose,
                                    sc.ChainPose)}
_CONTACTS = {c.__name__: c for c in (sc.PointPlaneContact, sc.CircleCircleContact,
                                     sc.PointPolygonContact)}


def _plain(obj) -> dict:
    out = {"type": type(obj).__name__}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        out[f.name] = v.tolist() if isinstance(v, np.ndarray) else v
    return out


def _build(table: dict, d: dict):
    d = dict(d)
    kind = d.pop("type", None)
    if kind not in table:
        raise ValueError(f"unknown visual element type {kind!r}; expected one of {sorted(table)}")
    cls = table[kind]
    for f in dataclasses.fields(cls):
        if isinstance(d.get(f.name), list) and f.name not in ("T",):
            d[f.name] = tuple(d[f.name])
    return cls(**d)


def scene_to_dict(scene: sc.VisualScene) -> dict:
    """Plain-JSON dictionary of ``scene``."""
    bodies = []
    for b in scene.bodies:
        if isinstance(b.source, sc.FunctionPose):
            raise ValueError(f"body {b.name!r} has a FunctionPose, which cannot be serialized")
        bodies.append({
            "name": b.name, "frame_camera": b.frame_camera, "source": _plain(b.source),
            "visuals": [{"shape": _plain(v.shape), "color": v.color, "opacity": v.opacity,
                         "offset": v.offset.tolist()} for v in b.visuals]})
    return {"name": scene.name, "planar": scene.planar, "bodies": bodies,
            "contacts": [_plain(c) for c in scene.contacts],
            "contact_names": list(scene.contact_names),
            "camera_dir": None if scene.camera_dir is None else list(scene.camera_dir),
            "caption": scene.caption, "playback_speed": scene.playback_speed}


def scene_from_dict(d: dict) -> sc.VisualScene:
    """Inverse of :func:`scene_to_dict`; raises ``ValueError`` on unknown element types."""
    bodies = []
    for b in d["bodies"]:
        visuals = tuple(sc.Visual(shape=_build(_SHAPES, v["shape"]), color=int(v["color"]),
                                  opacity=float(v.get("opacity", 1.0)),
                                  offset=np.asarray(v.get("offset", np.eye(4)), dtype=float))
                        for v in b["visuals"])
        src = dict(b["source"])
        if src.get("type") == "FixedPose":
            source = sc.FixedPose(np.asarray(src["T"], dtype=float))
        else:
            source = _build(_SOURCES, src)
        bodies.append(sc.VisualBody(name=b["name"], visuals=visuals, source=source,
                                    frame_camera=bool(b.get("frame_camera", True))))
    return sc.VisualScene(name=d["name"], bodies=tuple(bodies),
                          contacts=tuple(_build(_CONTACTS, c) for c in d.get("contacts", [])),
                          planar=bool(d.get("planar", True)),
                          contact_names=tuple(d.get("contact_names", ())),
                          camera_dir=(None if d.get("camera_dir") is None
                                      else tuple(d["camera_dir"])),
                          caption=str(d.get("caption", "")),
                          playback_speed=d.get("playback_speed"))


def save_run_visual(traj, out_dir: str | Path, name: str | None = None) -> Path | None:
    """Write ``out_dir/visual.json`` for an engine trajectory that carries its ``model``
    (:func:`nsmb.viz.from_model.run_visual`); None when it has no model (nothing written)."""
    from nsmb.viz.from_model import run_visual

    if getattr(traj, "model", None) is None:
        return None
    return save_scene(run_visual(traj, name=name), Path(out_dir) / "visual.json")


def save_scene(scene: sc.VisualScene, path: str | Path) -> Path:
    """Write ``scene`` as JSON to ``path``."""
    p = Path(path)
    p.write_text(json.dumps(scene_to_dict(scene), indent=1))
    return p


def load_scene(path: str | Path) -> sc.VisualScene:
    """Read a scene written by :func:`save_scene`."""
    return scene_from_dict(json.loads(Path(path).read_text()))
