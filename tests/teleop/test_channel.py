"""The delay channel: constant / time-varying delays, dropouts, newest-sample hold."""

import numpy as np
import pytest

from nsmb.teleop.cases import TABLE41_NOMINAL
from nsmb.teleop.channel import Channel, DelayModel, delay_samples, receive_schedule
from nsmb.teleop.simulate import TeleopConfig, simulate_teleop


def test_constant_delay_schedule():
    d, drop = DelayModel(T=0.005).per_packet(20, 1e-3)
    recv = receive_schedule(d, drop)
    assert np.all(recv[:5] == -1)
    assert np.all(recv[5:] == np.arange(15))


@pytest.mark.parametrize("model", [DelayModel(T=0.01, jitter=0.02, seed=3),
                                   DelayModel(T=0.01, drop=0.3, seed=5),
                                   DelayModel(T=0.0, jitter=0.01, drop=0.2, seed=7),
                                   DelayModel(samples=(0.003, 0.01, 0.002, 0.0))])
def test_online_channel_equals_schedule(model):
    """The online FIFO and the precomputed schedule deliver the same packets."""
    n = 400
    recv = receive_schedule(*model.per_packet(n, 1e-3))
    ch = Channel(model, 1e-3, n)
    got = []
    for k in range(n):
        ch.send(k, 10.0 * k)
        stamp, payload = ch.receive(k)
        got.append(stamp)
        if stamp >= 0:
            assert payload == 10.0 * stamp
    assert np.array_equal(np.array(got), recv)
    assert np.all(np.diff(recv) >= 0)  # newest-sample hold never goes back in time


def test_jitter_keeps_order_and_bounds():
    d, _ = DelayModel(T=0.01, jitter=0.02, seed=1).per_packet(5000, 1e-3)
    assert d.min() >= 10 and d.max() <= 30
    assert np.all(d[1:] >= d[:-1] - 1)


def test_dropouts_are_seeded():
    a = DelayModel(T=0.01, drop=0.2, seed=11).per_packet(1000, 1e-3)[1]
    b = DelayModel(T=0.01, drop=0.2, seed=11).per_packet(1000, 1e-3)[1]
    assert np.array_equal(a, b) and 150 < a.sum() < 250


def test_non_integer_delay_warns():
    with pytest.warns(UserWarning, match="rounded"):
        assert delay_samples(0.0105, 1e-3) == 10  # round half to even
    assert delay_samples(0.25, 2e-3) == 125


@pytest.mark.parametrize("kw, match", [(dict(T=-0.1), "T must"), (dict(drop=1.0), "drop"),
                                       (dict(jitter=-1.0), "jitter")])
def test_bad_delay_model(kw, match):
    with pytest.raises(ValueError, match=match):
        DelayModel(**kw)


def test_time_varying_delay_with_impact_stays_bounded():
    """Jitter around the nominal L: IMPACT (exact models) still tracks, with a small residual."""
    P = TABLE41_NOMINAL
    cfg = TeleopConfig(P, P, P, P, eps=0.25, T1=DelayModel(T=0.24, jitter=0.02, seed=2),
                       T2=DelayModel(T=0.24, jitter=0.02, seed=4), L=0.25, A0=(8.5, 1.0),
                       n=3, T0=2.0)
    r = simulate_teleop(cfg, np.ones(40001))
    assert np.all(np.isfinite(r.qs))
    assert np.max(np.abs(r.slave_error()[r.window(30, 40)])) < 1e-3
    # with a constant delay equal to L the residual is much smaller
    r0 = simulate_teleop(cfg.with_(T1=0.25, T2=0.25), np.ones(40001))
    assert np.max(np.abs(r0.slave_error()[r0.window(30, 40)])) < 1e-5
