"""matplotlib animation of planar replays."""

import numpy as np
import pytest
from PIL import Image

from nsmb.viz import scene as sc
from nsmb.viz import shapes as sh
from nsmb.viz.animate2d import ffmpeg_available, write_animation
from nsmb.viz.frames import sample
from nsmb.viz.replay_data import load_replay


def test_gif_has_one_frame_per_replay_frame(synthetic_run, tmp_path):
    name, run_dir, scene = synthetic_run
    data = load_replay(run_dir)
    fr = sample(data, 12, 1.0, t_end=min(data.t[-1], 0.4))
    out = tmp_path / f"{name}.gif"
    n = write_animation(out, scene, data, fr)
    with Image.open(out) as im:
        assert im.n_frames == n == fr.n_frames
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=float)
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"), dtype=float)
    assert first.std() > 10  # something is drawn
    assert np.abs(first - last).sum() > 0  # and it moves


def test_spatial_scenes_and_unknown_formats_are_refused(ball_dir, tmp_path, synth):
    data = load_replay(ball_dir)
    fr = sample(data, 5, 1.0)
    spatial = sc.VisualScene("s", (sc.VisualBody("b", (sc.Visual(sh.Sphere(0.1)),),
                                                 sc.SpatialPose((0, 1, 2))),),
                             (sc.PointPlaneContact("b", None, (0, 0, 0), (0, 0, 0), (0, 0, 1),
                                                   0.1),), planar=False)
    with pytest.raises(ValueError, match="planar"):
        write_animation(tmp_path / "a.gif", spatial, data, fr)
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        write_animation(tmp_path / "a.avi", synth.ball_scene(), data, fr)


@pytest.mark.skipif(ffmpeg_available(), reason="ffmpeg present: MP4 is written instead")
def test_mp4_without_ffmpeg_says_so(ball_dir, tmp_path, synth):
    data = load_replay(ball_dir)
    with pytest.raises(ValueError, match="ffmpeg"):
        write_animation(tmp_path / "a.mp4", synth.ball_scene(), data, sample(data, 5, 1.0))
