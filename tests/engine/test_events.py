"""The one definition of contact modes and events (nsmb.events) on hand-made step arrays."""

import numpy as np
import pytest

from nsmb.events import OPEN, SLIP, STICK, contact_modes, detect_events, slip_speed

H = 1e-3
GAP_TOL = 1e-9
RELEASE = GAP_TOL + 1e-9


def _run(ln_col, gap_col, vt_col=None):
    ln = np.array(ln_col, float)[:, None]
    gap = np.array(gap_col, float)[:, None]
    vt = np.zeros_like(ln) if vt_col is None else np.array(vt_col, float)[:, None]
    t = H * np.arange(ln.shape[0] + 1)
    return t, ln, gap, vt


def test_a_one_step_release_below_the_gap_tolerance_is_a_micro_release_not_an_opening():
    # closed, one unloaded step whose gap drifted 1.5e-12 m positive, closed again
    t, ln, gap, vt = _run([1, 1, 0, 1, 1], [0, 0, 1.5e-12, 0, 0])
    m = contact_modes(ln, vt, gap, release_gap=RELEASE)
    assert m.maintained(0) and m.openings(0) == 0
    assert m.micro_releases == [(0, 2, 2, 1.5e-12)]
    ev = detect_events(t, ln, np.zeros_like(ln), vt, np.zeros_like(ln), ["a"], gap=gap,
                       release_gap=RELEASE)
    assert [e["type"] for e in ev] == ["close", "micro_release"]
    assert ev[1]["steps"] == 1 and ev[1]["max_gap"] == 1.5e-12 and ev[1]["label"] == "a"
    # without the gaps the same arrays are an opening and a re-closing
    raw = detect_events(t, ln, np.zeros_like(ln), vt, np.zeros_like(ln))
    assert [e["type"] for e in raw] == ["close", "open", "close"]


def test_a_real_separation_stays_an_opening():
    # one step of the run has a gap 1e-6 m: the bodies separated
    t, ln, gap, vt = _run([1, 0, 0, 0, 1], [0, 1e-10, 1e-6, 1e-10, 0])
    m = contact_modes(ln, vt, gap, release_gap=RELEASE)
    assert not m.maintained(0) and m.openings(0) == 1 and m.micro_releases == []
    ev = detect_events(t, ln, np.zeros_like(ln), vt, np.zeros_like(ln), gap=gap,
                       release_gap=RELEASE)
    assert [e["type"] for e in ev] == ["close", "open", "close"]
    assert ev[1]["time"] == pytest.approx(1.5 * H)


def test_micro_release_takes_the_mode_before_it_and_stick_slip_events_follow():
    # stick, micro-release, slip: one stick-to-slip transition where the slip starts
    t, ln, gap, vt = _run([1, 0, 1, 1], [0, 1e-11, 0, 0], [0, 0, 1e-3, 1e-3])
    m = contact_modes(ln, vt, gap, release_gap=RELEASE)
    assert m.mode[:, 0].tolist() == [STICK, STICK, SLIP, SLIP]
    ev = detect_events(t, ln, np.zeros_like(ln), vt, np.zeros_like(ln), gap=gap,
                       release_gap=RELEASE)
    assert [(e["type"], e["step"]) for e in ev] == [("close", 0), ("micro_release", 1),
                                                    ("stick_to_slip", 2)]


def test_a_contact_that_never_closes_is_open_and_never_merged():
    t, ln, gap, vt = _run([0, 0, 0], [0, 0, 0])
    m = contact_modes(ln, vt, gap, release_gap=RELEASE)
    assert np.all(m.mode == OPEN) and m.micro_releases == []
    assert detect_events(t, ln, ln, vt, ln, gap=gap, release_gap=RELEASE) == []


def test_spatial_slip_speed_is_the_norm_of_both_tangents():
    gt = np.array([[3e-7, 4e-7, 0.0, 0.0], [6e-7, 8e-7, 0.0, 2e-6]])
    s = slip_speed(gt, 2)
    np.testing.assert_allclose(s, [[5e-7, 0.0], [1e-6, 2e-6]])
    m = contact_modes(np.ones((2, 2)), s)
    assert m.mode.tolist() == [[STICK, STICK], [STICK, SLIP]]


def test_impacts_need_a_normal_impulse_and_an_approaching_velocity():
    ln = np.array([[0.0], [2.0], [1.0]])
    pre = np.array([[-1.0], [-1.0], [-1e-9]])
    post = np.array([[-1.0], [0.5], [0.0]])
    t = H * np.arange(4)
    ev = detect_events(t, ln, post, np.zeros_like(ln), pre)
    imp = [e for e in ev if e["type"] == "impact"]
    assert [(e["step"], e["gamma_n_pre"], e["gamma_n_post"]) for e in imp] == [(1, -1.0, 0.5)]


def test_shape_mismatch_is_a_clear_error():
    with pytest.raises(ValueError, match="gap must have the shape"):
        contact_modes(np.ones((3, 2)), np.zeros((3, 2)), np.zeros((3, 1)), release_gap=1e-9)
    with pytest.raises(ValueError, match="slip must have the shape"):
        contact_modes(np.ones((3, 2)), np.zeros((2, 2)))
