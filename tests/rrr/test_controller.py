"""Pieces of the whiteboard controller (nsmb.studies.rrr_whiteboard.controller)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from nsmb.studies.rrr_whiteboard.controller import ButterworthFilter, Timeline, circle_profile


def test_butterworth_matches_scipy_and_has_its_gain():
    ts = 5e-4
    f = ButterworthFilter(4, 50.0, ts, 3)
    rng = np.random.default_rng(3)
    x = rng.normal(size=(2000, 3))
    y = np.array([f(xi) for xi in x])
    # the sample-by-sample DF2T against scipy's own sosfilt on the same coefficients
    b, a = signal.butter(4, 50.0, fs=1.0 / ts)
    assert np.allclose(y, signal.lfilter(b, a, x, axis=0), atol=1e-12)
    # unit DC gain and -3 dB at the (pre-warped) cut-off
    w, hresp = signal.sosfreqz(f.sos, worN=[0.0, 50.0], fs=1.0 / ts)
    assert abs(hresp[0]) == pytest.approx(1.0, abs=1e-12)
    assert abs(hresp[1]) == pytest.approx(1 / math.sqrt(2), abs=1e-9)
    with pytest.raises(ValueError, match="cutoff"):
        ButterworthFilter(4, 1500.0, ts, 3)


@pytest.mark.parametrize("total", [12.254, 8.958])
def test_circle_passes_have_the_stated_durations(total):
    p1, p2 = circle_profile(18.0, total)
    assert p1.duration == pytest.approx(total / 2, abs=1e-12)
    assert p2.t0 + p2.duration == pytest.approx(18.0 + total, abs=1e-12)
    s_end, v_end, *_ = p2.evaluate(18.0 + total)
    assert abs(s_end) < 1e-12 and abs(v_end) < 1e-12
    s_mid, *_ = p1.evaluate(18.0 + total / 2)
    assert s_mid == pytest.approx(math.pi, abs=1e-12)


def test_timeline_validation():
    with pytest.raises(ValueError, match="t_hic"):
        Timeline(t_hic=5.0)
    with pytest.raises(ValueError, match="radius"):
        Timeline(radius=-1.0)
    assert Timeline().t_end == pytest.approx(44.5)


def test_circle_too_short_is_refused():
    with pytest.raises(ValueError, match="duration"):
        circle_profile(0.0, 4.0)
    assert circle_profile(0.0, 4.02)[0].duration == pytest.approx(2.01, abs=1e-12)


def test_encoder_measurement_quantises_and_differentiates():
    from nsmb.control.ft_impedance import ImpedanceGains
    from nsmb.studies.rrr_whiteboard import arm
    from nsmb.studies.rrr_whiteboard.controller import ENCODER_STEP, WhiteboardController

    g = ImpedanceGains(alpha1=0.8)
    ts = 5e-4
    c = WhiteboardController(arm.rrr_arm(), arm.CONFIGURATIONS, arm.A4, np.eye(3)[[2, 0]],
                             Timeline(), period=ts, kp=900.0, kv=60.0, gains_hold=g,
                             gains_force=g, tau_max=arm.TORQUE_LIMITS, encoder=True)
    w = np.array([0.5, -0.2, 0.05])
    q0 = np.array(arm.CONFIGURATIONS["C"])
    n = 600
    qs, us = [], []
    for k in range(n):
        q = q0 + w * k * ts
        qm, um = c.measure(q, np.zeros(3))
        assert np.all(np.abs(qm - q) <= 0.5 * ENCODER_STEP + 1e-15)
        qs.append(qm)
        us.append(um)
    us = np.array(us)
    # unit DC gain: over the last 0.1 s the filtered differences average to the telescoped
    # difference of the quantised angles, w to within 2 encoder steps / 0.1 s, plus as much
    # again for the filter's settled delay shifting the window by a few samples
    last = slice(n - 200, n)
    assert np.allclose(us[last].mean(axis=0), w, atol=4 * ENCODER_STEP / 0.1)
    c.reset()
    assert np.all(c.measure(q0, np.ones(3))[1] == 0.0)  # first sample after a reset: at rest


def test_actuator_gain_scales_the_applied_torque():
    """The arm receives ``g ⊙ τ`` of the controller's (saturated) torque, sample by sample;
    the controller's own law and log are those of the exact-gain run (it assumes (2.109))."""
    from nsmb.control.base import Sensors
    from nsmb.control.ft_impedance import ImpedanceGains
    from nsmb.studies.rrr_whiteboard import arm
    from nsmb.studies.rrr_whiteboard.controller import WhiteboardController

    g = ImpedanceGains(alpha1=0.8)
    ts = 5e-4

    def ctl(gain):
        return WhiteboardController(arm.rrr_arm(), arm.CONFIGURATIONS, arm.A4,
                                    np.eye(3)[[2, 0]], Timeline(), period=ts, kp=900.0,
                                    kv=60.0, gains_hold=g, gains_force=g,
                                    tau_max=arm.TORQUE_LIMITS, actuator_gain=gain, n_log=40)

    gain = np.array([0.9, 1.1, 0.95])
    exact, off = ctl((1.0, 1.0, 1.0)), ctl(gain)
    q0 = np.array(arm.CONFIGURATIONS["A"])
    u = np.array([0.1, -0.2, 0.3])
    for k in range(40):
        t = (k + 0.5) * ts
        q = q0 + u * t
        a, b = exact(t, q, u, Sensors(h=ts)), off(t, q, u, Sensors(h=ts))
        assert np.abs(a).max() > 1.0  # the gravity torques of the arm
        np.testing.assert_array_equal(b, gain * a)
    np.testing.assert_array_equal(off.log["tau"], exact.log["tau"])
    for bad in ((1.0, 1.0), (1.0, 0.0, 1.0), (1.0, float("nan"), 1.0)):
        with pytest.raises(ValueError, match="actuator_gain"):
            ctl(bad)
