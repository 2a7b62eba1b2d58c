"""Offline HTML replay: scene, one keyframe per replay frame, contact glyphs, no network."""

import re
import subprocess

import numpy as np
import pytest

from nsmb.viz.cli import replay
from nsmb.viz.frames import sample
from nsmb.viz.meshcat_html import ReplayOptions, write_html
from nsmb.viz.replay_data import load_replay

pytest.importorskip("meshcat")


@pytest.fixture
def no_subprocess(monkeypatch):
    """Writing HTML must not start meshcat's server (or anything else)."""
    def refuse(*a, **k):
        raise AssertionError("the HTML replay started a subprocess")
    monkeypatch.setattr(subprocess, "Popen", refuse)


def _tracks(cmds):
    anim = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anim) == 1
    return {a["path"]: {t["name"]: t for t in a["clip"]["tracks"]} for a in anim[0]["animations"]}


def test_html_of_each_planar_run_holds_scene_and_every_frame(synthetic_run, tmp_path, decode,
                                                             no_subprocess):
    name, run_dir, scene = synthetic_run
    out = tmp_path / f"{name}.html"
    res = replay(run_dir, html=out, fps=20, speed=0.5)
    html = out.read_text()
    data = load_replay(run_dir)
    n_frames = sample(data, 20, 0.5).n_frames
    assert res["n_frames"] == n_frames and n_frames > 5
    cmds = decode(html)
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    for body in scene.bodies:
        for i in range(len(body.visuals)):
            assert f"/meshcat/nsmb/bodies/{body.name}/v{i}" in objects
    for cname in scene.contact_names:
        for group in ("normals", "forces"):
            assert f"/meshcat/nsmb/contacts/{group}/{cname}/shaft" in objects
        for tag in ("stick", "slip", "impact"):
            assert f"/meshcat/nsmb/contacts/events/{cname}/{tag}" in objects
    tracks = _tracks(cmds)
    for body in scene.bodies:
        tr = tracks[f"/meshcat/nsmb/bodies/{body.name}"]
        for prop in (".position", ".quaternion"):
            keys = tr[prop]["keys"]
            assert [k["time"] for k in keys] == list(range(n_frames))
    # the animated poses are the trajectory's poses (root frame = model frame)
    fr = sample(data, 20, 0.5)
    moving = [j for j, b in enumerate(scene.bodies) if b.name in ("ball", "block", "disk")][0]
    bname = scene.bodies[moving].name
    pos = np.array([k["value"] for k in tracks[f"/meshcat/nsmb/bodies/{bname}"][".position"]
                    ["keys"]])
    expect = np.stack([scene.poses(data.q[i])[moving][:3, 3] for i in fr.index])
    np.testing.assert_allclose(pos, expect, atol=1e-12)
    # offline: the only URLs are XML namespaces inside the bundled viewer
    urls = set(re.findall(r"https?://[^\s\"')]+", html))
    assert all("w3.org" in u or "example" in u or "threejs.org" in u or "github" in u
               or "mozilla" in u for u in urls), sorted(urls)[:10]
    assert "<script src=" not in html


def test_force_arrows_follow_the_mean_contact_force(tmp_path, decode, synth):
    """Resting ball: force arrow along +y with length m g × scale; hidden while airborne."""
    d = synth.ball_run(tmp_path / "b", t_final=2.0, e=0.0, m=1.0)
    data = load_replay(d)
    fr = sample(data, 10, 1.0)
    built = write_html(tmp_path / "b.html", synth.ball_scene(), data, fr,
                       ReplayOptions(force_scale=0.01))
    tracks = _tracks(decode((tmp_path / "b.html").read_text()))
    shaft = tracks["/meshcat/nsmb/contacts/forces/ball-ground/shaft"]
    vis = [k["value"] for k in shaft[".visible"]["keys"]]
    scale = np.array([k["value"] for k in shaft[".scale"]["keys"]])
    assert built.force_scale == 0.01
    assert not vis[1] and vis[-1]  # falling at t = 0.1 s, resting at the end
    head_len = 6.0 * 0.012 * built.size
    np.testing.assert_allclose(scale[-1, 2] + head_len, synth.G * 0.01, rtol=1e-9)
    quat = shaft[".quaternion"]["keys"][-1]["value"]  # (x, y, z, w): +z turned onto +y
    np.testing.assert_allclose(np.abs(quat), [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-12)


def test_scene_contact_mismatch_is_refused(tmp_path, synth):
    d = synth.block_run(tmp_path / "k")
    data = load_replay(d)
    with pytest.raises(ValueError, match="2 contacts|1 contacts"):
        write_html(tmp_path / "x.html", synth.ball_scene(), data, sample(data))


def test_spatial_scene_with_a_function_pose_chain(tmp_path, decode):
    """A sphere on a plane (quaternion pose) and a two-link arm given by an FK function."""
    from nsmb.viz import scene as sc
    from nsmb.viz import shapes as sh
    from nsmb.viz.replay_data import save_replay_fixture
    from nsmb.viz.transforms import rot_y, rot_z, translation

    n = 60
    t = np.linspace(0.0, 0.6, n + 1)
    q = np.zeros((n + 1, 9))
    q[:, 0], q[:, 2] = 0.5 * t, 0.1  # sphere rolling along x on z = 0
    ang = 0.5 * t / 0.1
    q[:, 3], q[:, 5] = np.cos(ang / 2), np.sin(ang / 2)  # quaternion about +y
    q[:, 7], q[:, 8] = np.sin(3 * t), 0.5 * t  # arm joints

    def link(k):
        def fk(qq):
            T = rot_z(qq[7]) @ rot_y(0.3)
            return T if k == 0 else T @ translation((0, 0, 0.4)) @ rot_y(qq[8])
        return fk

    scene = sc.VisualScene(
        "sphere_and_arm",
        (sc.VisualBody("floor", (sc.Visual(sh.Ground(2.0, 0.02, 0.02, spatial=True)),),
                       sc.FixedPose(), frame_camera=False),
         sc.VisualBody("sphere", (sc.Visual(sh.Sphere(0.1), 0xE07020),),
                       sc.SpatialPose((0, 1, 2), (3, 4, 5, 6))),
         sc.VisualBody("l1", (sc.Visual(sh.Capsule(0.03, 0.4)),), sc.FunctionPose(link(0))),
         sc.VisualBody("l2", (sc.Visual(sh.Capsule(0.03, 0.3)),), sc.FunctionPose(link(1)))),
        (sc.PointPlaneContact("sphere", None, (0, 0, 0), (0, 0, 0), (0, 0, 1), 0.1),),
        planar=False)
    d = save_replay_fixture(tmp_path / "s", t=t, q=q, u=np.gradient(q, t, axis=0),
                            lambda_n=np.full((n, 1), 0.01), lambda_t=np.zeros((n, 2)),
                            gap=np.zeros((n, 1)), gamma_n=np.zeros((n, 1)),
                            gamma_t=np.zeros((n, 2)))
    data = load_replay(d)
    fr = sample(data, 20, 1.0)
    write_html(tmp_path / "s.html", scene, data, fr)
    cmds = decode((tmp_path / "s.html").read_text())
    tracks = _tracks(cmds)
    quat = np.array([k["value"] for k in tracks["/meshcat/nsmb/bodies/sphere"][".quaternion"]
                     ["keys"]])  # (x, y, z, w)
    np.testing.assert_allclose(quat[:, 1], q[fr.index, 5], atol=1e-12)
    np.testing.assert_allclose(quat[:, 3], q[fr.index, 3], atol=1e-12)
    grid = [c for c in cmds if c["type"] == "set_property" and c["path"] == "/Grid"]
    assert grid and grid[0]["value"] is False  # the scene draws its own floor
    from nsmb.viz.serialize import scene_to_dict
    with pytest.raises(ValueError, match="FunctionPose"):
        scene_to_dict(scene)
