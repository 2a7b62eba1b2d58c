"""Replay and visualisation: meshcat scenes from models, offline HTML, GIF animations.

- :mod:`nsmb.viz.scene` — the visual description (bodies, shapes, poses from q, contacts)
- :mod:`nsmb.viz.shapes` — trimesh meshes and planar outlines
- :mod:`nsmb.viz.transforms` — own SE(2)/SE(3) helpers (float64)
- :mod:`nsmb.viz.replay_data` / :mod:`nsmb.viz.frames` — reading runs, sampling frames
- :mod:`nsmb.viz.meshcat_html` — meshcat commands, static HTML, live server (meshcat lazy)
- :mod:`nsmb.viz.animate2d` — matplotlib GIF/MP4 for planar scenes
- :mod:`nsmb.viz.cli` — ``nsmb replay``

meshcat is imported only when HTML or a live view is asked for (``pip install .[viz]``).
"""


__all__ = ["Frames", "ReplayData", "VisualScene", "load_replay", "replay", "sample"]

_LAZY = {"Frames": "frames", "sample": "frames", "ReplayData": "replay_data",
         "load_replay": "replay_data", "VisualScene": "scene", "replay": "cli"}


def __getattr__(name):  # lazy: `nsmb replay --help` must not import numpy/trimesh/meshcat
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"nsmb.viz.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'nsmb.viz' has no attribute {name!r}")
