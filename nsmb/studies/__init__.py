"""The scene registry behind ``nsmb problems`` / ``nsmb run NAME``.

A scene module defines ``SCENE = Scene(...)`` (see :mod:`nsmb.studies.base`) and is registered
by **one line** in :data:`SCENES` below (its name and module). :func:`get_scene` imports only
the module of the scene asked for, so ``nsmb run NAME`` does not pay for the other scenes'
dependencies (scipy.signal, matplotlib, the spatial engine). :func:`problem_listing` (the
text of ``nsmb problems``) imports every module once and keeps the result in a cache file
keyed by the hash of nsmb's and contact's sources (:func:`contact.jit_cache.source_hash`),
so later calls import no scene until a source file changes.
"""

from __future__ import annotations

import importlib
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from nsmb.studies.base import Scene, SceneSetup, parse_overrides, run_scene

#: scene name -> module defining ``SCENE`` (one line per scene)
SCENES: dict[str, str] = {
    "bouncing-ball": "nsmb.studies.validation.bouncing_ball",
    "block-incline": "nsmb.studies.validation.block_incline",
    "disk-incline": "nsmb.studies.validation.disk_incline",
    "newtons-cradle": "nsmb.studies.validation.newtons_cradle",
    "ft-impedance-setpoint": "nsmb.studies.ft_impedance.setpoint",
    "ft-impedance-tracking": "nsmb.studies.ft_impedance.tracking",
    "fixed-grasp": "nsmb.studies.fixed_grasp.scene",
    "nonfixed-grasp": "nsmb.studies.nonfixed_grasp.scene",
    "nonfixed-grasp-impact": "nsmb.studies.nonfixed_grasp.impact",
    "teleop-delay": "nsmb.studies.teleop.delay",
    "teleop-robots": "nsmb.studies.teleop.robots",
    "teleop-contact": "nsmb.studies.teleop.contact",
    "disk-pile": "nsmb.studies.disk_pile.scene",
    "compare-grasps": "nsmb.studies.compare_grasps.scene",
}
#: the registered modules, in registry order
SCENE_MODULES: list[str] = list(SCENES.values())

_BASE_NAMES = ("Scene", "SceneSetup", "parse_overrides", "run_scene")
_LISTING_VERSION = 1


def __getattr__(name: str) -> Any:
    if name in _BASE_NAMES:  # the scene API, without importing numpy for the registry
        return getattr(importlib.import_module("nsmb.studies.base"), name)
    raise AttributeError(f"module 'nsmb.studies' has no attribute {name!r}")


def _load(name: str, module: str) -> Scene:
    scene = importlib.import_module(module).SCENE
    if scene.name != name:
        raise ValueError(f"module {module} defines scene {scene.name!r} but is registered "
                         f"as {name!r}")
    return scene


def all_scenes() -> dict[str, Scene]:
    """Every registered scene by name (imports every scene module)."""
    return {name: _load(name, mod) for name, mod in SCENES.items()}


def get_scene(name: str) -> Scene:
    """The scene called ``name`` (imports its module only); ``ValueError`` listing the known
    names otherwise."""
    if name not in SCENES:
        raise ValueError(f"unknown problem {name!r}; known problems: {', '.join(sorted(SCENES))}")
    return _load(name, SCENES[name])


def describe(scene: Scene) -> dict[str, Any]:
    """What ``nsmb problems`` shows of a scene: name, description, ``h``, ``t_final`` and the
    ``--set`` defaults as text."""
    return {"name": scene.name, "description": scene.description, "h": float(scene.h),
            "t_final": float(scene.t_final),
            "set": " ".join(f"{k}={v!r}" for k, v in scene.defaults.items())}


def _listing_cache() -> Path:
    import contact
    import nsmb
    from contact.jit_cache import source_hash

    digest = source_hash([Path(nsmb.__file__).parent, Path(contact.__file__).parent])
    return Path(__file__).parent / "__pycache__" / f"problems-{digest}.json"


def problem_listing(*, use_cache: bool = True) -> list[dict[str, Any]]:
    """:func:`describe` of every scene, sorted by name.

    Read from the cache file of the current sources when there is one (see the module
    docstring); otherwise every scene module is imported and the cache written (silently
    skipped where the package is read-only). ``NSMB_PROBLEMS_CACHE=0`` or
    ``use_cache=False`` always imports.
    """
    use_cache = use_cache and os.environ.get("NSMB_PROBLEMS_CACHE", "1") != "0"
    path = _listing_cache() if use_cache else None
    if path is not None:
        try:
            data = json.loads(path.read_text())
            if data.get("version") == _LISTING_VERSION and \
                    [p["name"] for p in data["problems"]] == sorted(SCENES):
                return data["problems"]
        except (OSError, ValueError, KeyError, TypeError):
            pass
    listing = [describe(sc) for _, sc in sorted(all_scenes().items())]
    if path is not None:
        try:
            from nsmb.outdir import write_text

            path.parent.mkdir(exist_ok=True)
            for old in path.parent.glob("problems-*.json"):  # listings of older sources
                if old != path:
                    old.unlink(missing_ok=True)
            write_text(path, json.dumps({"version": _LISTING_VERSION, "problems": listing}))
        except OSError:
            pass
    return listing


__all__ = ["SCENES", "SCENE_MODULES", "Scene", "SceneSetup", "all_scenes", "describe",
           "get_scene", "parse_overrides", "problem_listing", "run_scene"]
