"""``nsmb run ft-impedance-*``: the registry entries and the engine-layout trajectory."""

import json

import numpy as np

from nsmb.studies import get_scene, run_scene
from nsmb.trajectory import Trajectory


def test_registry_and_trajectory_layout(tmp_path):
    sc = get_scene("ft-impedance-setpoint")
    assert sc.h == 5e-4 and sc.t_final == 5.0 and sc.defaults["controller"] == "finite-time"
    assert get_scene("ft-impedance-tracking").t_final == 20.0
    traj = run_scene("ft-impedance-setpoint", {"controller": "linear"}, t_final=0.3)
    n = traj.n_steps
    assert n == 600 and traj.q.shape == (601, 6)
    assert traj.lambda_n.shape == traj.gap.shape == traj.kv_force.shape == (n, 1)
    # the wall force and the gap agree with the law f = k_e min(h, 0)
    closed = traj.gap[:, 0] < 0
    assert closed.any() and (~closed).any()
    np.testing.assert_allclose(traj.kv_force[:, 0], 1e5 * np.maximum(-traj.gap[:, 0], 0),
                               rtol=1e-9, atol=1e-9)
    kinds = {e["type"] for e in traj.events}
    assert kinds == {"close", "open"}
    out = traj.write_dir(tmp_path)
    back = Trajectory.load(out / "trajectory.npz")
    np.testing.assert_array_equal(back.q, traj.q)
    assert back.metadata["problem"] == "ft-impedance-setpoint"
    assert back.metadata["table_2_1"]["max_tau"] > 0
    for f in ("metrics.md", "metrics.csv", "normal_force.png", "joint_torques.png",
              "ft_impedance.npz", "config.json", "events.json", "stats.json",
              "robustness.json", "robustness.npz"):
        assert (out / f).stat().st_size > 0


def test_cli_run(tmp_path, capsys):
    # nsmb.cli.main in process: the command's overrides, files and exit statuses are tested
    from nsmb.cli import main

    status = main(["run", "ft-impedance-tracking", "--out", str(tmp_path), "--set",
                   "controller=linear", "--set", "uncertainty=0.5", "--t-final", "0.2"])
    assert status == 0, capsys.readouterr().err
    st = json.loads((tmp_path / "stats.json").read_text())
    assert st["steps"] == 400 and st["unconverged_steps"] == 0
    assert (tmp_path / "metrics.md").exists()
    capsys.readouterr()
    status = main(["run", "ft-impedance-tracking", "--out", str(tmp_path), "--set",
                   "controller=pid"])
    assert status == 2 and "controller" in capsys.readouterr().err
