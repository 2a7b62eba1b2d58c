"""§3.4.1 outcomes (B5, B9, B11, B12) of the fixed-grasp scene, plus the 6-D sign test.

One full 1 s run (h = 1e-4, the thesis gains, the default engine closure: welds solved in the
Moreau step problem) is shared by the module; tolerances are this project's (the thesis gives no
error
magnitudes) unless stated. The acceleration-level oracle (Cholesky + Baumgarte,
``tests/fixed/oracle_accel.py``) is checked against it in test_engine_closure.py (B12) and here
by a shorter run.
"""

import json

import numpy as np
import pytest

from nsmb.studies.fixed_grasp.scene import build, errors, run, simulate, summarize
from tests.fixed.oracle_accel import simulate_joint_space, simulate_task_space


@pytest.fixture(scope="module")
def full_run():
    res, p = simulate(t_final=1.0, record_every=5)
    return res, summarize(res, f_contact=p["f_contact"], b_env=p["b_env"])


def test_B9_motion_and_internal_errors_converge(full_run):
    res, s = full_run
    assert res.status == "ok"
    assert s["end_dchi"] < 1e-5  # m, at t = 1 s
    assert s["end_dphi"] < 1e-5  # rad
    assert s["end_df_I"] < 1e-3  # N
    assert s["end_dmu_I"] < 1e-3  # N m
    e = errors(res)
    late = res.t >= 0.9  # converged, not just at one instant
    assert np.abs(e["dchi"][late]).max() < 2e-6
    assert np.abs(e["df_I"][late]).max() < 1e-3


def test_B9_internal_force_is_5N_in_free_motion(full_run):
    res, s = full_run
    free = (res.t >= 0.15) & (res.t < 0.5)
    assert s["free_max_df_I"] < 3e-3
    for i in (0, 1):
        f = res.h_I[free, 6 * i : 6 * i + 3]
        np.testing.assert_allclose(np.linalg.norm(f, axis=1), 5.0, atol=3e-3)
    # compression: arm 1 (at −y) pushes +y, arm 2 pushes −y
    assert np.all(res.h_I[free, 1] > 4.99) and np.all(res.h_I[free, 7] < -4.99)


def test_B9_contact_time_jump_and_force_settling(full_run):
    res, s = full_run
    assert 0.5 <= s["first_contact_t"] <= 0.52
    k0 = int(np.argmax(res.sigma > 0))
    assert res.h_ext[k0 - 1, 2] == 0.0
    b, k_env, dt_rec = 1.0, 1e4, res.t[1] - res.t[0]
    vz = abs(res.nu_o[k0, 2])
    assert b * vz * 0.95 <= abs(res.h_ext[k0, 2]) <= b * vz + k_env * vz * dt_rec * 1.05
    assert s["contact_max_df_I"] < 0.1  # transient at contact visible but bounded
    assert s["contact_max_df_I"] > 1e-3
    assert s["end_contact_force_error"] < 0.05
    assert s["contact_force_1pct_settled_t"] < 0.65
    after = res.t >= 0.7
    np.testing.assert_allclose(-res.h_ext[after, 2], 5.0, atol=0.01)
    np.testing.assert_allclose(-res.h_ext_c[after, 2], 5.0, atol=1e-9)


def test_B5_constraint_violation_and_newton_euler(full_run):
    res, s = full_run
    assert s["closure"] == "engine"
    # closure drift measured at the end of every step (not only at the records):
    # bound 1e-9 m / 1e-8 rad (measured 4.3e-10 m, 4.7e-9 rad; O(h²)). With β = 1/2 the
    # error at q_E is (1 − β) g(q_M) + h²κ/8 = 3h²κ/8, three times β = 1's h²κ/8 (1.4e-10 m)
    assert s["engine"]["max_drift_p"] < 1e-9 and s["engine"]["max_drift_R"] < 1e-8
    assert s["max_closure_e_p"] <= s["engine"]["max_drift_p"]
    assert s["engine"]["unconverged_steps"] == 0 and s["engine"]["max_residual"] <= 1e-9
    # object impulse–momentum balance of every recorded step, from the weld impulses
    assert s["max_newton_euler_residual"] < 1e-9
    assert np.all(res.step_residual <= 1e-9)


def test_B9_internal_wrench_at_1s_has_no_weld_mode_floor(full_run):
    # |Δf_I|, |Δμ_I| at 1 s are the accel closure's and the exact (Cholesky) weld solve's
    # 1.2e-5 N, 7.7e-7 N m, the same at h = 1e-4, 5e-5, 2.5e-5 (1.161e-5 N each). With β = 1
    # the prox tolerance fed the undamped alternating weld mode, whose wrench the records of
    # one step parity see as a bias: 9.0e-5 N, 9.0e-6 N m (and 2.6e-4 N at h = 5e-5)
    res, s = full_run
    assert s["end_df_I"] < 2e-5 and s["end_dmu_I"] < 2e-6
    # record_every = 5 is odd: consecutive records are steps of opposite parity, so an
    # alternating weld wrench shows as a second difference (measured 5.0e-7 N rms over
    # t ≥ 0.9 s; β = 1: 6.8e-5 N)
    late = res.t >= 0.9
    H = res.h[late]
    d2 = (H[2:] - 2 * H[1:-1] + H[:-2]) / 4
    assert np.sqrt(np.mean(d2**2)) < 5e-6


def test_B7_lemma35_det_W_along_the_run(full_run):
    res, s = full_run
    w = res.meta["lemma35_W"]
    # ΔR̃_1 ≠ 0 from the first step on: W (3.110) is full rank at every record, though
    # ill-conditioned (measured min |det W|/Π‖W_k‖ ≈ 1.7e-7, median ≈ 3e-5)
    assert w["samples"] >= 900
    assert w["min_abs_det_normalized"] > 0.0
    assert w["at_max_dR"]["dR_norm"] > 1e-4


def test_accel_oracle_closes_the_chain():
    system, ctrl, _, _ = build()
    res = simulate_joint_space(system, ctrl, h=1e-4, t_final=0.05, record_every=10)
    assert res.status == "ok"
    assert res.e_p.max() < 1e-6 and len(res.step_residual) == 0


def test_B12_joint_space_vs_reduced_task_space():
    system, c1, _, _ = build()
    a = simulate_joint_space(system, c1, h=1e-4, t_final=0.1, record_every=10)
    system, c2, _, _ = build()
    b = simulate_task_space(system, c2, h=1e-4, t_final=0.1, record_every=10)
    assert np.abs(a.chi_o - b.chi_o).max() < 1e-6
    assert np.abs(a.h_I - b.h_I).max() < 1e-3


def test_B8_literal_sign_diverges_in_6d():
    res, _ = simulate(t_final=0.1, internal_force_sign="thesis", record_every=10)
    assert res.status.startswith("diverged")  # measured at 12.7 ms (spec prototype ≈ 13 ms)
    assert res.t[-1] < 0.05


def test_run_writes_files(tmp_path):
    s = run(tmp_path, t_final=0.02, record_every=20)
    files = ("trajectory.npz", "signals.npz", "visual.json", "scene.json", "stats.json",
             "events.json",
             "summary.json", "fig_3_6_motion.png", "fig_3_7_forces.png",
             "contact_steps.npz")  # fmt: skip
    for f in files:
        assert (tmp_path / f).exists(), f
    d = np.load(tmp_path / "trajectory.npz")
    assert d["q"].shape[1] == 12 + 7 + 6 * 7
    assert d["lambda_b"].shape == (d["t"].shape[0] - 1, 12)  # the welds' impulses
    # the default solver: every weld-only step solved directly (method 4, no sweeps), its
    # residual measured at round-off
    assert np.all(d["method"] == 4) and np.all(d["iterations"] == 0)
    assert np.all(d["residual"] <= 1e-12)
    np.testing.assert_allclose(np.linalg.norm(d["q"][:, 15:19], axis=1), 1.0, atol=1e-12)
    # meshcat-ready: the replay reader accepts the run and the hand segments end at the grasps
    from nsmb.viz.replay_data import load_replay
    from nsmb.viz.resolve import resolve_scene

    data = load_replay(tmp_path)
    scene = resolve_scene(data)
    poses = scene.poses(data.q[-1])
    names = [b.name for b in scene.bodies]
    for arm, L in ((1, 0.10), (2, 0.10)):
        T = poses[names.index(f"arm{arm}_hand")]
        tip = T[:3, 3] + L * T[:3, 2]
        obj = data.q[-1, 12:15]
        assert abs(np.linalg.norm(tip - obj) - 0.1) < 1e-6  # grasp points on the sphere
    st = json.loads((tmp_path / "stats.json").read_text())
    assert st["steps"] == 200
    # the engine loop's compilation or cache load is timed before the loop, apart from it
    assert isinstance(st["compile_s"], float) and st["compile_s"] > 0.0
    assert s["status"] == "ok"


def test_unknown_parameter_rejected():
    with pytest.raises(ValueError, match="unknown"):
        build(stiffness=3)
    with pytest.raises(ValueError, match="arms"):
        build(arms="ur5")


@pytest.mark.slow
@pytest.mark.parametrize("tau_f", [1e-4, 5e-3])  # Δt = 1e-4 doubles as the one-step delay
def test_B11_sensor_bandwidth_robustness(tau_f):
    res, _ = simulate(t_final=1.0, record_every=10, tau_f=tau_f)
    s = summarize(res)
    assert s["end_dchi"] < 1e-5 and s["end_dphi"] < 1e-5
    assert s["end_df_I"] < 1e-3 and s["end_dmu_I"] < 1e-3
    assert s["end_contact_force_error"] < 0.05
    assert 0.5 <= s["first_contact_t"] <= 0.52


def test_problem_script_runs(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    out = tmp_path / "run"
    r = subprocess.run(
        [sys.executable, "problems/fixed_grasp.py", "--out", str(out),
         "--set", "t_final=0.01", "record_every=20"],
        cwd=root, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"


def test_cli_run_fixed_grasp(tmp_path, capsys):
    # in process (nsmb.cli.main returns the exit status): what is tested is the command's
    # arguments, exit status, JSON line and files, not the process start-up
    from nsmb.cli import main

    out = tmp_path / "cli"
    status = main(["run", "fixed-grasp", "--out", str(out), "--t-final", "0.01", "--set",
                   "record_every=20", "--set", "tau_f=0.002", "--json"])
    r = capsys.readouterr()
    assert status == 0, r.err
    st = json.loads(r.out.strip().splitlines()[-1])
    assert st["steps"] == 100 and st["unconverged_steps"] == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["params"]["tau_f"] == 0.002
    from nsmb.trajectory import Trajectory

    tr = Trajectory.load(out / "trajectory.npz")
    assert tr.metadata["problem"] == "fixed-grasp"
    status = main(["run", "fixed-grasp", "--out", str(out), "--set", "stiffnes=1"])
    assert status == 2 and "stiffnes" in capsys.readouterr().err


def test_cli_solver_is_honoured_in_process(tmp_path, capsys):
    from nsmb.cli import main

    assert main(["run", "fixed-grasp", "--out", str(tmp_path), "--solver", "lemke"]) == 2
    assert "planar-only" in capsys.readouterr().err
    assert main(["run", "fixed-grasp", "--out", str(tmp_path), "--t-final", "0.002",
                 "--solver", "cholesky", "--set", "record_every=1"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["params"]["solver"] == "cholesky" and summary["engine"]["direct_steps"] == 20
