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


def _sphere_run(tmp_path, synth, n=40, h=0.01):
    """A sphere (r = 0.1) moving along x above the plane z = 0, with a constant mean force."""
    from nsmb.viz.replay_data import save_replay_fixture

    t = h * np.arange(n + 1)
    q = np.column_stack([0.5 * t, np.zeros(n + 1), np.full(n + 1, 0.1), np.ones(n + 1),
                         np.zeros((n + 1, 3))])
    z = np.zeros((n, 1))
    d = save_replay_fixture(tmp_path / "sphere", t=t, q=q, u=np.zeros_like(q),
                            lambda_n=np.full((n, 1), 9.81 * h), lambda_t=np.zeros((n, 2)),
                            gap=z, gamma_n=z, gamma_t=np.zeros((n, 2)))
    scene = sc.VisualScene(
        "sphere", (sc.VisualBody("ball", (sc.Visual(sh.Sphere(0.1), 0xE07020),),
                                 sc.SpatialPose((0, 1, 2), (3, 4, 5, 6))),
                   sc.VisualBody("floor", (sc.Visual(sh.Ground(1.0, 0.02, 0.02, spatial=True),
                                                     0x777777),), sc.FixedPose(),
                                 frame_camera=False)),
        (sc.PointPlaneContact("ball", None, (0, 0, 0), (0, 0, 0), (0, 0, 1), 0.1),),
        planar=False, camera_dir=(1.0, -1.0, 0.5))
    return d, scene


def test_spatial_scenes_are_drawn_as_an_orthographic_projection(tmp_path, synth):
    d, scene = _sphere_run(tmp_path, synth)
    data = load_replay(d)
    fr = sample(data, 25, 1.0)
    n = write_animation(tmp_path / "s.gif", scene, data, fr)
    with Image.open(tmp_path / "s.gif") as im:
        assert im.n_frames == n == fr.n_frames == 11
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=float)
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"), dtype=float)
    assert first.std() > 10 and np.abs(first - last).sum() > 0


def test_projection_gives_the_exact_silhouettes_of_convex_shapes():
    from nsmb.viz.animate2d import _hull_2d, view_basis

    B = view_basis((1.0, 0.0, 0.0))  # looking along -x: image (y, z)
    np.testing.assert_allclose(B, [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=1e-15)
    for camera in ((1.0, -1.4, 0.8), (0.0, 0.0, 1.0), (-0.3, 2.0, -1.0)):
        B = view_basis(camera)
        np.testing.assert_allclose(B @ B.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(B) == pytest.approx(1.0)  # right-handed: w points at the camera
    # capsule r = 0.05, L = 0.4 along z, seen from +x: a stadium [-r, r] x [-r, L + r]
    verts = np.asarray(sh.Capsule(0.05, 0.4).mesh().vertices)
    img = verts @ view_basis((1.0, 0.0, 0.0))[:2].T
    hull = _hull_2d(img)
    np.testing.assert_allclose(hull.min(axis=0), [-0.05, -0.05], atol=2e-3)
    np.testing.assert_allclose(hull.max(axis=0), [0.05, 0.45], atol=2e-3)
    # a sphere seen from anywhere: a disk of its radius (hull vertices at distance r)
    sv = np.asarray(sh.Sphere(0.1).mesh().vertices) @ view_basis((1.0, -1.4, 0.8))[:2].T
    rad = np.linalg.norm(_hull_2d(sv), axis=1)
    assert rad.max() == pytest.approx(0.1, abs=1e-4) and rad.min() > 0.098  # mesh tolerance
    # the hull is counter-clockwise and convex
    x, y = hull[:, 0], hull[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0
    with pytest.raises(ValueError, match="camera_dir"):
        view_basis((0.0, 0.0, 0.0))


def test_unknown_formats_are_refused(ball_dir, tmp_path, synth):
    data = load_replay(ball_dir)
    fr = sample(data, 5, 1.0)
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        write_animation(tmp_path / "a.avi", synth.ball_scene(), data, fr)


def _mp4_frames(path):
    """(frames, seconds) of an MP4: ffprobe when present, else imageio-ffmpeg's counter."""
    import json
    import shutil
    import subprocess

    probe = shutil.which("ffprobe")
    if probe:
        out = subprocess.run([probe, "-v", "error", "-count_frames", "-select_streams", "v:0",
                              "-show_entries", "stream=nb_read_frames,duration", "-of", "json",
                              str(path)], capture_output=True, text=True, check=True).stdout
        s = json.loads(out)["streams"][0]
        return int(s["nb_read_frames"]), float(s["duration"])
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    return imageio_ffmpeg.count_frames_and_secs(str(path))


@pytest.mark.skipif(not ffmpeg_available(), reason="no ffmpeg executable (PATH or `pip install "
                    "imageio-ffmpeg`): MP4 output cannot be tested here")
def test_mp4_has_one_frame_per_replay_frame_and_the_playback_duration(ball_dir, tmp_path,
                                                                       synth):
    data = load_replay(ball_dir)
    fr = sample(data, 10, 0.5)  # 1 s of simulation played in 2 s at 10 fps: 21 frames
    n = write_animation(tmp_path / "a.mp4", synth.ball_scene(), data, fr)
    frames, seconds = _mp4_frames(tmp_path / "a.mp4")
    assert frames == n == fr.n_frames == 21
    assert seconds == pytest.approx(n / 10, abs=0.11)


def test_mp4_falls_back_to_the_imageio_ffmpeg_binary(ball_dir, tmp_path, synth, monkeypatch):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="imageio-ffmpeg not installed")
    import nsmb.viz.animate2d as a2

    monkeypatch.setattr(a2.shutil, "which", lambda name: None)  # no ffmpeg on PATH
    assert a2.ffmpeg_executable() == imageio_ffmpeg.get_ffmpeg_exe()
    data = load_replay(ball_dir)
    n = write_animation(tmp_path / "b.mp4", synth.ball_scene(), data, sample(data, 5, 1.0))
    monkeypatch.undo()
    assert _mp4_frames(tmp_path / "b.mp4")[0] == n == 6


def test_mp4_without_ffmpeg_says_so(ball_dir, tmp_path, synth, monkeypatch):
    import nsmb.viz.animate2d as a2

    monkeypatch.setattr(a2, "ffmpeg_executable", lambda: None)
    data = load_replay(ball_dir)
    with pytest.raises(ValueError, match="ffmpeg"):
        write_animation(tmp_path / "a.mp4", synth.ball_scene(), data, sample(data, 5, 1.0))
