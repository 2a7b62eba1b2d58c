"""Frame sampling, mean contact forces and contact states from recorded steps."""

import numpy as np
import pytest

from nsmb.viz.frames import SLIP, frame_times, sample, step_states
from nsmb.viz.replay_data import load_replay


def test_frame_count_follows_fps_and_speed(tmp_path, synth):
    data = load_replay(synth.ball_run(tmp_path / "b", t_final=1.0))
    for fps, speed, expected in ((30, 1.0, 31), (10, 0.5, 21), (25, 2.0, 13)):
        fr = sample(data, fps, speed)
        assert fr.n_frames == expected
        np.testing.assert_allclose(np.diff(fr.times), speed / fps)
        assert np.all(np.abs(data.t[fr.index] - fr.times) <= 0.5e-3 + 1e-12)


def test_mean_force_of_a_resting_ball_is_its_weight(tmp_path, synth):
    """After the bounces die out the impulses per step are m g h: mean force m g."""
    data = load_replay(synth.ball_run(tmp_path / "b", t_final=3.0, e=0.0, m=2.0))
    fr = sample(data, 20, 1.0)
    late = fr.times > 1.5
    np.testing.assert_allclose(fr.force_n[late, 0], 2.0 * synth.G, rtol=1e-9)


def test_window_sums_keep_the_total_impulse(tmp_path, synth):
    data = load_replay(synth.ball_run(tmp_path / "b", t_final=1.0))
    fr = sample(data, 30, 1.0)
    dt = np.diff(data.t[fr.index])
    total = np.sum(fr.force_n[1:, 0] * dt)
    np.testing.assert_allclose(total, data.lambda_n[: fr.index[-1], 0].sum(), rtol=1e-12)


def test_impacts_match_the_event_log_and_block_slips(tmp_path, synth):
    data = load_replay(synth.ball_run(tmp_path / "b", t_final=1.0))
    _, imp = step_states(data)
    n_logged = sum(1 for e in data.events if e["kind"] == "impact")
    assert n_logged >= 3 and imp.sum() == n_logged
    block = load_replay(synth.block_run(tmp_path / "k"))
    fr = sample(block, 30, 1.0)
    assert np.all(fr.state[1:] == SLIP)


def test_bad_sampling_input(tmp_path, synth):
    data = load_replay(synth.ball_run(tmp_path / "b", t_final=0.2))
    with pytest.raises(ValueError, match="fps"):
        sample(data, 0.0)
    with pytest.raises(ValueError, match="speed"):
        frame_times(0, 1, 30, -1)
    with pytest.raises(ValueError, match="t_start"):
        sample(data, 30, 1.0, t_start=0.5)


def test_contract_violations_are_named(tmp_path, synth):
    d = synth.ball_run(tmp_path / "b", t_final=0.1)
    z = dict(np.load(d / "trajectory.npz"))
    z["gap"] = z["gap"][:-1]
    np.savez(d / "trajectory.npz", **z)
    with pytest.raises(ValueError, match="'gap'"):
        load_replay(d)
    with pytest.raises(ValueError, match="run directory"):
        load_replay(tmp_path / "nope")
