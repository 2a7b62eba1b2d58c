"""Finding the visual scene of a saved run: replay reads what the run saved.

``DIR/visual.json`` (:func:`nsmb.viz.serialize.save_scene`), written with every run
(:meth:`nsmb.trajectory.Trajectory.write_dir`); the linear teleoperation studies, which have
no geometry, are drawn as a schematic from their saved signals (:mod:`nsmb.viz.teleop`).
Nothing is rebuilt from the problem's name, so a run replays as it was run.
"""

from __future__ import annotations

from pathlib import Path

from nsmb.viz.replay_data import ReplayData
from nsmb.viz.scene import VisualScene


def resolve_scene(data: ReplayData) -> VisualScene:
    """The :class:`VisualScene` for ``data``; ``ValueError`` saying why when none is found."""
    from nsmb.viz.serialize import load_scene
    from nsmb.viz.teleop import DEVICES, teleop_scene

    if data.source is not None and (Path(data.source) / "visual.json").is_file():
        return load_scene(Path(data.source) / "visual.json")
    if data.problem in DEVICES:
        return teleop_scene(data)
    raise ValueError(f"run {str(data.source)!r} has no visual.json (the replay geometry every "
                     "`nsmb run` and Trajectory.write_dir writes); re-run it to replay it")
