"""Schematic replay of the linear teleoperation studies (teleop-delay, teleop-robots)."""

import numpy as np
import pytest
from PIL import Image

from nsmb.viz.cli import replay
from nsmb.viz.frames import sample
from nsmb.viz.replay_data import load_replay
from nsmb.viz.resolve import resolve_scene
from nsmb.viz.teleop import delayed


@pytest.fixture(scope="module")
def delay_run(tmp_path_factory):
    """teleop-delay, Fig. 4.8 case shortened: unit step at 0, parabolic disturbance from 5 s."""
    from nsmb.studies import run_scene

    tr = run_scene("teleop-delay", {"case": "fig4.8", "horizon": 12.0, "onset": 5.0})
    return tr.write_dir(tmp_path_factory.mktemp("teleop_delay"))


@pytest.fixture(scope="module")
def robots_run(tmp_path_factory):
    """teleop-robots, IMPACT vs wave comparison (Table 4.2 setting) over one App. G cycle."""
    from nsmb.studies import run_scene

    tr = run_scene("teleop-robots", {"part": "compare", "cycles": 1})
    return tr.write_dir(tmp_path_factory.mktemp("teleop_robots"))


def _pose(scene, data, name, k):
    j = [b.name for b in scene.bodies].index(name)
    return scene.bodies[j].source.pose(data.q[k])


def test_delay_markers_are_the_runs_signals_shifted_by_the_channel_delays(delay_run):
    data = load_replay(delay_run)
    info = data.meta["replay_run"]
    assert info["run"] == "fig4.8/impact" and info["T1"] == info["T2"] == 1.0
    scene = resolve_scene(data)
    assert data.q.shape[1] == 5 and "not CAD" in scene.caption
    q5 = data.q.copy()
    assert resolve_scene(data).caption == scene.caption  # resolving again is harmless
    np.testing.assert_array_equal(data.q, q5)
    with np.load(delay_run / "teleop_runs.npz") as z:
        qs, v, qref = z["fig4.8/impact/qs"], z["fig4.8/impact/v"], z["fig4.8/impact/qref"]
    d = int(round(1.0 / info["Ts"]))
    np.testing.assert_array_equal(data.q[:, 2], qref)
    np.testing.assert_array_equal(data.q[d:, 3], qs[:-d])  # y(t) = q_s(t - T2) at the master
    np.testing.assert_array_equal(data.q[d:, 4], v[:-d])  # r(t) = v(t - T1) at the slave
    # causality of the channel: nothing reaches the slave before T1, so it stays at rest,
    # and the marker of the received command stays at the initial value
    early = data.t < 1.0 - 1e-9
    assert np.all(data.q[early, 1] == 0.0) and np.all(data.q[early, 4] == 0.0)
    assert np.max(np.abs(v[early])) > 0.01  # while the master already commands a move
    assert np.max(np.abs(data.q[data.t > 1.5, 1])) > 0.01  # and moves once it arrives


def test_dial_pointers_sit_at_the_recorded_angles(delay_run):
    data = load_replay(delay_run)
    scene = resolve_scene(data)
    for k in (0, 2500, 7000, data.t.size - 1):
        for name, col in (("master", 0), ("slave", 1), ("q_ref", 2), ("r_at_slave", 4)):
            T = _pose(scene, data, name, k)
            angle = np.arctan2(T[1, 0], T[0, 0])  # pointer x axis; 0 rad points up (+y)
            expect = np.pi / 2 + data.q[k, col]
            assert abs(np.angle(np.exp(1j * (angle - expect)))) < 1e-12


def test_carriages_slide_by_the_recorded_positions(robots_run):
    data = load_replay(robots_run)
    assert data.meta["replay_run"]["run"] == "compare/impact"
    scene = resolve_scene(data)
    assert scene.planar and scene.n_contacts == 0
    p0 = data.q[0, 0]
    assert p0 > 0.1  # App. G starts at the offset p0 (absolute positions, not deviations)
    for k in (0, 1500, 3000, data.t.size - 1):
        m, s = _pose(scene, data, "master", k), _pose(scene, data, "slave", k)
        m0, s0 = _pose(scene, data, "master", 0), _pose(scene, data, "slave", 0)
        assert m[0, 3] - m0[0, 3] == pytest.approx(data.q[k, 0] - p0, abs=1e-12)
        assert s[0, 3] - s0[0, 3] == pytest.approx(data.q[k, 1] - data.q[0, 1], abs=1e-12)
        assert m[1, 3] > s[1, 3]  # master rail above the slave rail
        assert m[1, 3] == m0[1, 3] and np.allclose(m[:3, :3], np.eye(3))  # pure slide along x


def test_teleop_html_and_gif_from_the_run_directory(delay_run, tmp_path, decode):
    pytest.importorskip("meshcat")
    html, gif = tmp_path / "t.html", tmp_path / "t.gif"
    res = replay(delay_run, html=html, gif=gif, fps=2)
    data = load_replay(delay_run)
    assert res["n_frames"] == sample(data, 2, 1.0).n_frames == 25  # 12 s at speed 1, 2 fps
    text = html.read_text()
    assert "not CAD" in text
    cmds = decode(text)
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    for body in ("master", "slave", "q_ref", "y_at_master", "r_at_slave", "channel_T1"):
        assert f"/meshcat/nsmb/bodies/{body}/v0" in objects
    with Image.open(gif) as im:
        assert im.n_frames == res["gif_frames"] == 25


def test_long_studies_get_a_playback_speed(tmp_path):
    from nsmb.studies import run_scene

    tr = run_scene("teleop-delay", {"case": "fig4.8", "horizon": 30.0})
    d = tr.write_dir(tmp_path / "long")
    scene = resolve_scene(load_replay(d))
    assert scene.playback_speed == 2  # 30 s shown in ≤ 20 s with a 1-2-5 speed
    res = replay(d, gif=tmp_path / "a.gif", fps=1)
    assert res["n_frames"] == 16  # 30 s / speed 2 at 1 fps, both ends


def test_a_frequency_domain_only_run_says_there_is_nothing_to_replay(tmp_path):
    from nsmb.studies import run_scene

    tr = run_scene("teleop-delay", {"case": "robustness"})
    d = tr.write_dir(tmp_path / "rob")
    with pytest.raises(ValueError, match="no time-domain run"):
        resolve_scene(load_replay(d))


def test_a_foreign_teleop_runs_file_is_refused(delay_run, tmp_path):
    import shutil

    d = tmp_path / "tampered"
    shutil.copytree(delay_run, d)
    with np.load(d / "teleop_runs.npz") as z:
        sig = {k: z[k] for k in z.files}
    sig["fig4.8/impact/qm"] = sig["fig4.8/impact/qm"] + 1e-6
    np.savez(d / "teleop_runs.npz", **sig)
    with pytest.raises(ValueError, match="not the run of trajectory.npz"):
        resolve_scene(load_replay(d))


def test_delayed_holds_the_initial_value_until_the_first_packet():
    x = np.arange(5.0) + 3.0
    np.testing.assert_array_equal(delayed(x, 0.002, 1e-3), [3, 3, 3, 4, 5])
    np.testing.assert_array_equal(delayed(x, 0.0, 1e-3), x)
    np.testing.assert_array_equal(delayed(x, 1.0, 1e-3), np.full(5, 3.0))
    with pytest.raises(ValueError, match="delay"):
        delayed(x, -1.0, 1e-3)


def test_schematic_scenes_round_trip_through_visual_json(delay_run, robots_run, tmp_path):
    from nsmb.viz.serialize import load_scene, save_scene

    for run in (delay_run, robots_run):
        data = load_replay(run)
        scene = resolve_scene(data)
        back = load_scene(save_scene(scene, tmp_path / "v.json"))
        assert back.caption == scene.caption and back.playback_speed == scene.playback_speed
        for k in (0, data.t.size // 2, data.t.size - 1):
            np.testing.assert_array_equal(back.poses(data.q[k]), scene.poses(data.q[k]))
        shapes = [type(v.shape).__name__ for b in back.bodies for v in b.visuals]
        assert "Arrow" in shapes
