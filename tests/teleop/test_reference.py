"""Check 10: the repetitive App. G trajectory."""

import numpy as np
import pytest

from nsmb.references import JerkLimitedProfile
from nsmb.teleop.reference import appg_period, appg_repetitive


def test_switch_times_and_period():
    p = JerkLimitedProfile(0.0, 0.2, 0.1, 0.05, 0.05, 10.0)
    assert np.allclose(p.switch_times, [0, 0.005, 1, 1.005, 2, 2.005, 3, 3.005], atol=1e-12)
    assert appg_period() == pytest.approx(6.01)


def test_bounds_and_continuity():
    h = 1e-4
    t = np.arange(0.0, 2 * 6.01 + 1.0, h)
    q, qd, qdd, j = appg_repetitive(t)
    assert q.min() == pytest.approx(0.2, abs=1e-12) and q.max() == pytest.approx(0.3, abs=1e-12)
    assert np.max(np.abs(qd)) == pytest.approx(0.05, rel=1e-9)
    assert np.max(np.abs(qdd)) == pytest.approx(0.05, rel=1e-9)
    assert np.max(np.abs(j)) <= 10.0 + 1e-12
    # continuity of q, q̇, q̈ everywhere (incl. the switch times and the turn-around):
    # increments bounded by the next derivative's bound times h
    assert np.max(np.abs(np.diff(q))) <= 0.05 * h * (1 + 1e-9)
    assert np.max(np.abs(np.diff(qd))) <= 0.05 * h * (1 + 1e-9)
    assert np.max(np.abs(np.diff(qdd))) <= 10.0 * h * (1 + 1e-9)
    # derivatives are consistent
    assert np.allclose(np.gradient(q, h)[1:-1], qd[1:-1], atol=1e-6)


def test_rests_before_start_and_dwell():
    t = np.array([-1.0, 0.0, 3.005, 3.5, 4.0])
    q, qd, _, _ = appg_repetitive(t, dwell=1.0)
    assert q[0] == 0.2 and qd[0] == 0.0
    assert q[2] == pytest.approx(0.3) and q[3] == pytest.approx(0.3)
    assert qd[3] == pytest.approx(0.0, abs=1e-15)
    with pytest.raises(ValueError, match="dwell"):
        appg_repetitive(t, dwell=-1.0)


def test_stroke_too_short_is_rejected():
    with pytest.raises(ValueError, match="D"):
        appg_repetitive(np.array([0.0]), stroke=0.04)
