"""compare-grasps: every pair_* sub-run replayable, the top-level directory lists them and
replays the overlay of the shown pair."""

import json
import shutil

import numpy as np
import pytest

from nsmb.viz.cli import replay
from nsmb.viz.group import load_group, write_group
from nsmb.viz.replay_data import load_replay
from nsmb.viz.resolve import resolve_scene


@pytest.fixture(scope="module")
def compare_dir(tmp_path_factory):
    """A two-amplitude sweep, shortened (h = 1e-4, step at 0.11 s, 0.14 s), saved as
    `nsmb run compare-grasps --out` saves it (write_dir, then the run hook)."""
    import argparse

    from nsmb.studies import run_scene
    from nsmb.viz.cli import after_run

    tr = run_scene("compare-grasps", {"steps": (0.0, 0.2), "t_step": 0.11}, h=1e-4,
                   t_final=0.14)
    d = tr.write_dir(tmp_path_factory.mktemp("compare"))
    after_run(argparse.Namespace(html=None), d, traj=tr)
    return d


@pytest.mark.parametrize("sub", ["pair_0_fixed", "pair_0_contact", "pair_1_fixed",
                                 "pair_1_contact"])
def test_every_pair_replays_the_engine_contacts(compare_dir, sub):
    data = load_replay(compare_dir / sub)
    assert (compare_dir / sub / "visual.json").is_file()
    scene = resolve_scene(data)
    assert scene.n_contacts == data.n_contacts == (2 if sub.endswith("contact") else 0)
    h = np.diff(data.t)
    for k in range(0, data.n_steps, 97):  # the visual gaps at q_M equal the engine's g_N(q_M)
        qm = data.q[k] + 0.5 * h[k] * data.u[k]
        np.testing.assert_allclose(scene.gaps(qm), data.gap[k], atol=1e-9)


def test_top_level_lists_the_sub_runs_and_overlays_the_shown_pair(compare_dir, tmp_path,
                                                                   decode):
    import io

    pytest.importorskip("meshcat")
    index = json.loads((compare_dir / "replay_group.json").read_text())
    assert [r["dir"] for r in index["runs"]] == ["pair_0_fixed", "pair_0_contact",
                                                 "pair_1_fixed", "pair_1_contact"]
    # the 0.2 rad pair is shown: the contact grasp lets go there (compare_table.md)
    assert index["overlay"]["dirs"] == ["pair_1_contact", "pair_1_fixed"]
    out = io.StringIO()
    res = replay(compare_dir, html=tmp_path / "o.html", fps=30, speed=0.1, out=out)
    text = out.getvalue()
    for r in index["runs"]:
        assert r["dir"] in text
    data, scene, _ = load_group(compare_dir)
    contact, fixed = load_replay(compare_dir / "pair_1_contact"), load_replay(
        compare_dir / "pair_1_fixed")
    nq = contact.q.shape[1]
    np.testing.assert_array_equal(data.q, np.hstack([contact.q, fixed.q]))
    names = [b.name for b in scene.bodies]
    assert "disk" in names and "fixed_grasp_disk" in names
    j, jf = names.index("disk"), names.index("fixed_grasp_disk")
    for k in (0, data.t.size // 2, data.t.size - 1):  # solid = contact run, ghost = fixed run
        P = scene.poses(data.q[k])
        np.testing.assert_allclose(P[j][:2, 3], contact.q[k, 2:4], atol=1e-12)
        np.testing.assert_allclose(P[jf][:2, 3], fixed.q[k, 2:4], atol=1e-12)
    assert scene.bodies[jf].visuals[0].opacity < 1.0
    assert np.abs(contact.q[-1, 2:4] - fixed.q[-1, 2:4]).max() > 1e-3  # the overlay differs
    assert data.q.shape[1] == 2 * nq
    cmds = decode((tmp_path / "o.html").read_text())
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    assert "/meshcat/nsmb/bodies/fixed_grasp_disk/v0" in objects
    assert res["n_frames"] == 43


def test_overlay_of_runs_on_different_time_grids_is_refused(compare_dir, tmp_path):
    d = tmp_path / "bad"
    shutil.copytree(compare_dir / "pair_0_fixed", d / "a")
    shutil.copytree(compare_dir / "pair_1_fixed", d / "b")
    z = dict(np.load(d / "b" / "trajectory.npz"))
    z["t"] = z["t"] * 1.5
    np.savez(d / "b" / "trajectory.npz", **z)
    write_group(d, "bad", [("a", "a"), ("b", "b")], ["a", "b"], ["a", "b"])
    with pytest.raises(ValueError, match="time grid"):
        load_group(d)
    with pytest.raises(ValueError, match="overlay"):
        write_group(d, "bad", [], [], [])
