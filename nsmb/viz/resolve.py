"""Finding the visual scene of a saved run.

Order: ``DIR/visual.json`` written next to the trajectory
(:func:`nsmb.viz.serialize.save_scene`); otherwise the scene is rebuilt from the
run's metadata (problem name and parameters) through the scene registry and
converted by :func:`nsmb.viz.from_model.visual_scene`.
"""

from __future__ import annotations

from pathlib import Path

from nsmb.viz.replay_data import ReplayData
from nsmb.viz.scene import VisualScene


def resolve_scene(data: ReplayData) -> VisualScene:
    """The :class:`VisualScene` for ``data``; ``ValueError`` saying why when none is found."""
    from nsmb.viz.serialize import load_scene

    if data.source is not None and (Path(data.source) / "visual.json").is_file():
        return load_scene(Path(data.source) / "visual.json")
    try:
        from nsmb.viz.from_model import scene_for_run
    except ImportError as exc:
        raise ValueError(f"run {str(data.source)!r} has no visual.json and the model adapter "
                         f"is unavailable ({exc})") from exc
    return scene_for_run(data)
