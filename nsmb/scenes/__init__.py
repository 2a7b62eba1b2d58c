"""The scene registry behind ``nsmb problems`` / ``nsmb run NAME``.

A scene module defines ``SCENE = Scene(...)`` (see :mod:`nsmb.scenes.base`) and is registered
by **one line** in :data:`SCENE_MODULES` below. Modules are imported lazily, so a broken or
slow scene does not slow down the others.
"""

from __future__ import annotations

from nsmb.scenes.base import Scene, SceneSetup, parse_overrides, run_scene

SCENE_MODULES: list[str] = [
    "nsmb.scenes.bouncing_ball",
    "nsmb.scenes.block_incline",
    "nsmb.scenes.disk_incline",
    "nsmb.scenes.newtons_cradle",
    "nsmb.scenes.ft_impedance_setpoint",
    "nsmb.scenes.ft_impedance_tracking",
    "nsmb.scenes.fixed_grasp",
    "nsmb.scenes.nonfixed_grasp",
    "nsmb.scenes.nonfixed_grasp_impact",
    "nsmb.scenes.teleop_delay",
    "nsmb.scenes.teleop_robots",
    "nsmb.scenes.teleop_contact",
    "nsmb.scenes.disk_pile",
    "nsmb.scenes.compare_grasps",
    # one line per scene: "nsmb.scenes.<module>",
]


def all_scenes() -> dict[str, Scene]:
    """Every registered scene by name (imports the scene modules)."""
    import importlib

    out: dict[str, Scene] = {}
    for mod in SCENE_MODULES:
        scene = importlib.import_module(mod).SCENE
        if scene.name in out:
            raise ValueError(f"scene name {scene.name!r} registered twice ({mod})")
        out[scene.name] = scene
    return out


def get_scene(name: str) -> Scene:
    """The scene called ``name``; ``ValueError`` listing the known names otherwise."""
    scenes = all_scenes()
    if name not in scenes:
        raise ValueError(f"unknown problem {name!r}; known problems: {', '.join(sorted(scenes))}")
    return scenes[name]


__all__ = ["SCENE_MODULES", "Scene", "SceneSetup", "all_scenes", "get_scene",
           "parse_overrides", "run_scene"]
