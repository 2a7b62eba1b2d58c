"""The scene registry behind ``nsmb problems`` / ``nsmb run NAME``.

A scene module defines ``SCENE = Scene(...)`` (see :mod:`nsmb.studies.base`) and is registered
by **one line** in :data:`SCENES` below (its name and module). :func:`get_scene` imports only
the module of the scene asked for, so ``nsmb run NAME`` does not pay for the other scenes'
dependencies (scipy.signal, matplotlib, the spatial engine). :func:`problem_listing` (the
text of ``nsmb problems``) imports every module once and keeps the result in a cache file
keyed by the hash of nsmb's and contact's sources (:func:`contact.jit_cache.source_hash`),
so later calls import no scene until a source file changes.

A researcher's own scene lives in a Python file anywhere on disk: the file defines
``SCENE = Scene(...)`` exactly as a registered module does, and every command that takes a
problem name takes the file's path instead (:func:`resolve_scene`: a name containing a path
separator or ending in ``.py`` is a path). :func:`load_scene_file` imports the file under a
module name of its own (``sys.path`` is not touched) and records its path and the sha256 of
its contents on the scene (``Scene.source``), which :func:`run_scene` writes into the run's
metadata (``scene_file``). :func:`scene_file_listing` lists the scene files of a directory.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import json
import os
import re
import sys
from pathlib import Path
from types import ModuleType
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
    "rrr-whiteboard": "nsmb.studies.rrr_whiteboard.scene",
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


def is_scene_path(spec: str) -> bool:
    """Whether a problem argument names a scene file: it contains a path separator or ends in
    ``.py`` (no registered name does either)."""
    seps = [os.sep, "/"] + ([os.altsep] if os.altsep else [])
    return spec.endswith(".py") or any(sep in spec for sep in seps)


#: scene files imported in this process, by (resolved path, sha256 of the contents)
_FILE_MODULES: dict[tuple[str, str], tuple[ModuleType, Scene]] = {}


def _file_module(path: str | os.PathLike[str]) -> tuple[ModuleType, Scene]:
    """Import scene file ``path`` once per content; returns the module and its scene."""
    from dataclasses import replace

    from nsmb.studies.base import Scene

    given = str(path)
    p = Path(path)
    if p.suffix != ".py":
        raise ValueError(f"scene file {given!r} is not a .py file")
    if not p.is_file():
        what = "is a directory" if p.is_dir() else "does not exist"
        raise ValueError(f"scene file {given!r} {what}")
    try:
        digest = hashlib.sha256(p.read_bytes()).hexdigest()
    except OSError as exc:
        raise ValueError(f"scene file {given!r} cannot be read: {exc.strerror or exc}") from None
    key = (str(p.resolve()), digest)
    if key in _FILE_MODULES:
        module, scene = _FILE_MODULES[key]
        return module, replace(scene, source={"path": given, "sha256": digest})
    stem = re.sub(r"\W", "_", p.stem)
    where = hashlib.sha256(key[0].encode()).hexdigest()[:12]
    name = f"nsmb_scene_file_{stem}_{where}_{digest[:12]}"
    spec = importlib.util.spec_from_file_location(name, p)
    if spec is None or spec.loader is None:  # pragma: no cover - a .py file always has one
        raise ValueError(f"scene file {given!r} cannot be imported")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses and pickle look a class's module up here
    try:
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as exc:  # the file's own error, reported on one line
        del sys.modules[name]
        detail = " ".join(str(exc).split())
        raise ValueError(f"scene file {given!r} failed to import: {type(exc).__name__}"
                         f"{': ' + detail if detail else ''}") from None
    scene = getattr(module, "SCENE", None)
    if scene is None:
        del sys.modules[name]
        raise ValueError(f"scene file {given!r} defines no SCENE (a module-level "
                         f"SCENE = Scene(...) of nsmb.studies.base)")
    if not isinstance(scene, Scene):
        del sys.modules[name]
        raise ValueError(f"scene file {given!r}: SCENE must be an nsmb.studies.base.Scene, "
                         f"got {type(scene).__name__}")
    if not callable(scene.build) and not callable(scene.run):
        del sys.modules[name]
        raise ValueError(f"scene file {given!r}: SCENE has neither a build nor a run function")
    scene = replace(scene, name=scene.name or p.stem)
    _FILE_MODULES[key] = (module, scene)
    return module, replace(scene, source={"path": given, "sha256": digest})


def load_scene_file(path: str | os.PathLike[str]) -> Scene:
    """The scene a Python file defines as ``SCENE``.

    The file is imported with :func:`importlib.util.spec_from_file_location` under a module
    name made from its resolved path and the sha256 of its contents, so two files of the same
    name never collide, ``sys.path`` is left as it was, and the same contents are imported
    once per process. A scene whose ``name`` is empty takes the file's stem. The returned
    scene's ``source`` holds ``{"path": path as given, "sha256": hex digest}``.

    Raises
    ------
    ValueError
        One line naming the file: it is not a ``.py`` file, does not exist, raised while
        importing (the exception's type and message), defines no ``SCENE``, its ``SCENE`` is
        not a :class:`~nsmb.studies.base.Scene` or has neither ``build`` nor ``run``.
    """
    return _file_module(path)[1]


def scene_file_module(path: str | os.PathLike[str]) -> ModuleType:
    """The imported module of scene file ``path`` (see :func:`load_scene_file`), e.g. for its
    optional ``summarize`` function."""
    return _file_module(path)[0]


def resolve_scene(spec: str) -> Scene:
    """The scene a problem argument names: a scene file for a path (:func:`is_scene_path`,
    :func:`load_scene_file`), else the registered scene of that name (:func:`get_scene`)."""
    return load_scene_file(spec) if is_scene_path(spec) else get_scene(spec)


def scene_file_listing(directory: str | os.PathLike[str]
                       ) -> tuple[list[dict[str, Any]], list[str]]:
    """:func:`describe` of every scene file in ``directory`` (its ``*.py`` files, sorted by
    file name) and one note per file skipped because it defines no scene or fails to import.

    Raises
    ------
    ValueError
        ``directory`` is not a directory.
    """
    d = Path(directory)
    if not d.is_dir():
        raise ValueError(f"problems directory {str(directory)!r} is not a directory")
    listing, notes = [], []
    for f in sorted(d.glob("*.py")):
        try:
            listing.append(describe(load_scene_file(f)))
        except ValueError as exc:
            notes.append(f"skipped {exc}")
    return listing, notes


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
           "get_scene", "is_scene_path", "load_scene_file", "parse_overrides", "problem_listing",
           "resolve_scene", "run_scene", "scene_file_listing", "scene_file_module"]
