"""Replays of short real runs of every registered planar engine scene (HTML and GIF)."""

import numpy as np
import pytest
from PIL import Image

from nsmb.viz.cli import replay
from nsmb.viz.frames import sample
from nsmb.viz.replay_data import load_replay
from nsmb.viz.resolve import resolve_scene


def _planar_scenes():
    try:
        from nsmb.studies import all_scenes
    except ImportError:  # engine not present
        return []
    return sorted(name for name, sc in all_scenes().items() if sc.build is not None)


PLANAR = _planar_scenes()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Each planar scene run for 0.15 s and saved the way `nsmb run --out` saves it."""
    from nsmb.studies import run_scene

    out = {}
    for name in PLANAR:
        traj = run_scene(name, t_final=0.15)
        out[name] = traj.write_dir(tmp_path_factory.mktemp(name))
    return out


@pytest.mark.skipif(not PLANAR, reason="no engine scenes registered")
@pytest.mark.parametrize("name", PLANAR)
def test_html_of_a_short_run_holds_the_model_and_every_frame(name, runs, tmp_path, decode):
    pytest.importorskip("meshcat")
    run_dir = runs[name]
    data = load_replay(run_dir)
    scene = resolve_scene(data)  # the visual.json the run wrote
    assert scene.n_contacts == data.n_contacts
    out = tmp_path / "r.html"
    res = replay(run_dir, html=out, fps=40, speed=0.5)
    n_frames = sample(data, 40, 0.5).n_frames
    assert res["n_frames"] == n_frames == 13
    cmds = decode(out.read_text())
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    anim = [c for c in cmds if c["type"] == "set_animation"][0]["animations"]
    tracks = {a["path"]: {t["name"]: t for t in a["clip"]["tracks"]} for a in anim}
    fr = sample(data, 40, 0.5)
    for j, body in enumerate(scene.bodies):
        assert f"/meshcat/nsmb/bodies/{body.name}/v0" in objects
        keys = tracks[f"/meshcat/nsmb/bodies/{body.name}"][".position"]["keys"]
        assert [k["time"] for k in keys] == list(range(n_frames))
        expect = np.stack([scene.poses(data.q[i])[j][:3, 3] for i in fr.index])
        np.testing.assert_allclose([k["value"] for k in keys], expect, atol=1e-12)
    # the replay draws the engine's contacts: its gaps at the step midpoints q_M = q + h/2 u
    # (Moreau's midpoint scheme) equal the recorded g_N(q_M)
    h = np.diff(data.t)
    for k in range(0, data.n_steps, max(1, data.n_steps // 25)):
        q_m = data.q[k] + 0.5 * h[k] * data.u[k]
        np.testing.assert_allclose(scene.gaps(q_m), data.gap[k], atol=1e-9)


@pytest.mark.skipif(not PLANAR, reason="no engine scenes registered")
@pytest.mark.parametrize("name", PLANAR)
def test_gif_of_a_short_run(name, runs, tmp_path):
    out = tmp_path / "r.gif"
    res = replay(runs[name], gif=out, fps=20, speed=1.0)
    with Image.open(out) as im:
        assert im.n_frames == res["gif_frames"] == 4


@pytest.mark.skipif("newtons-cradle" not in PLANAR, reason="engine scene missing")
def test_write_dir_saves_the_visual_description_of_the_model(tmp_path):
    """Trajectory.write_dir saves visual.json from traj.model; its gaps are the run's."""
    from nsmb.studies import run_scene
    from nsmb.viz.serialize import load_scene

    traj = run_scene("newtons-cradle", t_final=0.05)
    d = traj.write_dir(tmp_path / "cradle")
    scene = load_scene(d / "visual.json")
    assert [b.name for b in scene.bodies] == [b.name for b in traj.model.bodies]
    data = load_replay(d)
    k = data.n_steps // 2
    q_m = data.q[k] + 0.5 * (data.t[k + 1] - data.t[k]) * data.u[k]
    np.testing.assert_allclose(scene.gaps(q_m), data.gap[k], atol=1e-9)


@pytest.mark.skipif("bouncing-ball" not in PLANAR, reason="engine scene missing")
def test_replay_reads_the_saved_geometry_and_imports_no_problem(tmp_path):
    """A run with a non-default radius replays with that radius, in a process that never
    imports the problem registry (the replay reads the directory, it rebuilds nothing)."""
    import subprocess
    import sys

    from nsmb.studies import run_scene

    d = run_scene("bouncing-ball", {"r": 0.3}, t_final=0.05).write_dir(tmp_path / "ball")
    code = (
        "import sys\n"
        "from nsmb.viz.replay_data import load_replay\n"
        "from nsmb.viz.resolve import resolve_scene\n"
        f"scene = resolve_scene(load_replay({str(d)!r}))\n"
        "print(max(v.shape.radius for b in scene.bodies for v in b.visuals\n"
        "          if hasattr(v.shape, 'radius')))\n"
        "print(sorted(m for m in sys.modules if m.startswith('nsmb.studies')))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert float(out[0]) == 0.3
    assert out[1] == "[]"


def test_a_run_without_visual_json_is_refused_with_the_reason(tmp_path):
    from nsmb.viz.replay_data import save_replay_fixture

    n = 3
    d = save_replay_fixture(tmp_path / "bare", t=np.arange(n + 1) * 0.1,
                            q=np.zeros((n + 1, 3)), u=np.zeros((n + 1, 3)),
                            lambda_n=np.zeros((n, 1)), lambda_t=np.zeros((n, 1)),
                            gap=np.ones((n, 1)), gamma_n=np.zeros((n, 1)),
                            gamma_t=np.zeros((n, 1)), events=[],
                            meta={"problem": "bouncing-ball"})
    with pytest.raises(ValueError, match="no visual.json"):
        resolve_scene(load_replay(d))


def _registered(module: str) -> bool:
    try:
        from nsmb.studies import SCENE_MODULES
    except ImportError:
        return False
    return module in SCENE_MODULES


@pytest.mark.skipif(not _registered("nsmb.studies.disk_pile.scene"),
                    reason="disk-pile not registered")
def test_disk_pile_without_an_engine_model_is_replayed(tmp_path, decode):
    pytest.importorskip("meshcat")
    from nsmb.studies import run_scene

    d = run_scene("disk-pile", t_final=0.1).write_dir(tmp_path / "pile")
    res = replay(d, html=tmp_path / "p.html", fps=20)
    data = load_replay(d)
    cmds = decode((tmp_path / "p.html").read_text())
    anim = [c for c in cmds if c["type"] == "set_animation"][0]["animations"]
    disks = [a for a in anim if "/bodies/disk" in a["path"]]
    assert len(disks) == data.q.shape[1] // 3 and res["n_frames"] == 3
    pos = np.array([k["value"] for k in disks[0]["clip"]["tracks"][0]["keys"]])
    np.testing.assert_allclose(pos[:, :2], data.q[sample(data, 20).index, 0:2], atol=1e-12)


@pytest.mark.skipif(not _registered("nsmb.studies.ft_impedance.setpoint"),
                    reason="ft-impedance scenes not registered")
def test_ft_impedance_arm_and_wall_match_the_recorded_gap(tmp_path, decode):
    """The Puma 560 replay's tool-to-wall gap equals the run's recorded gap n·p_e + a4 at
    the step midpoints q_M = q + h/2 u (the engine's midpoint step)."""
    pytest.importorskip("meshcat")
    from nsmb.studies import run_scene

    d = run_scene("ft-impedance-setpoint", t_final=0.1).write_dir(tmp_path / "ft")
    data = load_replay(d)
    scene = resolve_scene(data)
    assert not scene.planar and scene.n_contacts == data.n_contacts == 1
    h = 5e-4
    for k in range(0, data.n_steps, 10):
        q_m = data.q[k] + 0.5 * h * data.u[k]
        np.testing.assert_allclose(scene.gaps(q_m), data.gap[k], atol=1e-12)
    res = replay(d, html=tmp_path / "ft.html", gif=tmp_path / "ft.gif", fps=30)
    assert res["gif_frames"] == res["n_frames"]  # spatial GIF: the orthographic projection
    cmds = decode((tmp_path / "ft.html").read_text())
    anim = [c for c in cmds if c["type"] == "set_animation"][0]["animations"]
    tool = [a for a in anim if a["path"].endswith("/bodies/tool")][0]
    assert len(tool["clip"]["tracks"][0]["keys"]) == res["n_frames"] == 4
