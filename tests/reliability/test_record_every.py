"""``--record-every N``: every N-th state stored, bit for bit those of the full run, while the
solver record and the verdict still cover every step."""

from __future__ import annotations

import os

import numpy as np
import pytest

from nsmb.studies import get_scene, run_scene
from tests.reliability.helpers import assert_one_line_error, in_process, strict_load

CONTACT = ("lambda_n", "lambda_t", "gap", "gamma_n", "gamma_t", "gamma_n_pre", "lambda_b",
           "kv_force")
SOLVER = ("residual", "iterations", "method", "status", "n_active")
VERDICT = ("steps", "unconverged_steps", "max_residual", "max_iterations", "mean_iterations",
           "lemke_steps", "steps_with_contact_problem", "min_gap", "min_gap_states",
           "min_gap_states_t")


def _check_decimated(full, dec, every: int) -> None:
    n = full.n_steps
    idx = np.arange(0, n + 1, every)
    if idx[-1] != n:
        idx = np.append(idx, n)
    assert dec.n_steps == n and dec.record_every == every
    for name in ("t", "q", "u"):  # the stored states: bit for bit every N-th of the full run
        assert np.array_equal(getattr(dec, name), getattr(full, name)[idx]), name
    for name in CONTACT:  # the steps starting at the stored states
        assert np.array_equal(getattr(dec, name), getattr(full, name)[idx[:-1]]), name
    for name in SOLVER:  # every step
        assert np.array_equal(getattr(dec, name), getattr(full, name)), name
    sf, sd = full.stats(), dec.stats()
    for key in VERDICT:
        assert sd[key] == sf[key], (key, sd[key], sf[key])
    assert sd["record_every"] == every and sf["record_every"] == 1
    assert dec.events == [] and sd["n_events"] is None  # not detected, not claimed


@pytest.mark.parametrize("every", [7, 1000])
def test_decimated_ball_equals_every_nth_state_of_the_full_run(every):
    # 6123 steps: several adaptive batches, a last stored state that is not a multiple of N
    full = run_scene("bouncing-ball", t_final=0.6123)
    dec = run_scene("bouncing-ball", t_final=0.6123, record_every=every)
    assert full.n_steps == 6123 and full.stats()["unconverged_steps"] == 0
    _check_decimated(full, dec, every)


def test_decimated_controlled_grasp_keeps_time_and_flags():
    """The non-fixed grasp's compiled controller reads the step's time (its step reference at
    0.2 s): the window offset must not change a bit of it."""
    sc = get_scene("nonfixed-grasp")
    setup = sc.build(sc.params())
    from nsmb.simulate import simulate

    kw = dict(h=4e-5, t_final=0.25, controller=setup.controller, **setup.simulate_kwargs)
    full = simulate(setup.model, setup.state0, **kw)
    dec = simulate(setup.model, setup.state0, record_every=50, **kw)
    _check_decimated(full, dec, 50)


def test_decimated_run_writes_n_and_the_verdict(tmp_path, capsys):
    out = tmp_path / "run"
    r = in_process(capsys, "run", "bouncing-ball", "--out", str(out), "--t-final", "0.3",
                   "--record-every", "25", "--quiet")
    assert r.returncode == 0, r.stderr
    st = strict_load(out / "stats.json")
    assert st["record_every"] == 25 and st["steps"] == 3000 and st["unconverged_steps"] == 0
    from nsmb.trajectory import Trajectory

    traj = Trajectory.load(out / "trajectory.npz")
    assert traj.metadata["record_every"] == 25 and traj.q.shape[0] == 3000 // 25 + 1
    assert traj.status.shape == (3000,) and traj.n_steps == 3000


@pytest.mark.parametrize("bad", ["0", "-3", "1.5", "ten", ""])
def test_bad_record_every_is_one_line_exit_2(tmp_path, capsys, bad):
    r = in_process(capsys, "run", "bouncing-ball", "--out", str(tmp_path / "r"),
                   f"--record-every={bad}")
    assert_one_line_error(r, "--record-every", repr(bad))
    assert not (tmp_path / "r").exists()


def test_problem_with_its_own_loop_refuses_record_every(tmp_path, capsys):
    r = in_process(capsys, "run", "nonfixed-grasp", "--out", str(tmp_path / "a"),
                   "--record-every", "10")
    assert_one_line_error(r, "--record-every", "nonfixed-grasp")
    r = in_process(capsys, "run", "disk-pile", "--out", str(tmp_path / "b"),
                   "--record-every", "10")
    assert_one_line_error(r, "--record-every", "--set record_every=N")


def test_memory_bound_honours_record_every(tmp_path, capsys):
    # 1e4 steps of the ball: ~1.4 MB stored in full, ~0.4 MB storing every 100th state
    env = {"NSMB_MAX_TRAJECTORY_BYTES": "800000"}
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        r = in_process(capsys, "run", "bouncing-ball", "--out", str(tmp_path / "full"),
                       "--t-final", "1")
        assert_one_line_error(r, "would need", "--record-every")
        r = in_process(capsys, "run", "bouncing-ball", "--out", str(tmp_path / "dec"),
                       "--t-final", "1", "--record-every", "100", "--quiet")
        assert r.returncode == 0, r.stderr
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
