"""Scenario S2 (thesis App. F): contact establishment with e_N = 0.99, e_T = 0 (A1–A5, A9).

The fingers start 10 mm off the disk and close under (3.136) while the disk falls; the
first impact is followed by a decaying train of bounces (Fig. F.5), then the grasp
behaves as S1 (step on θ12 at 0.4 s).
"""

import numpy as np
import pytest

from nsmb.studies.nonfixed_grasp.checks import (
    OPEN,
    acceptance,
    at_rest,
    stick_slip_stick,
    transitions,
)


def test_a1_to_a4_on_every_step(s2_run):
    a = acceptance(s2_run.p, s2_run.traj, s2_run.s)
    violations = {k: v for k, v in a.items() if k.endswith("_viol") and v > 0.0}
    assert violations == {}, violations
    assert a["inactive_impulse_max"] == 0.0
    assert a["engine_residual_max"] <= 1e-8
    assert np.all(s2_run.traj.status == 0)
    np.testing.assert_allclose(s2_run.traj.gamma_n, s2_run.s.gamma_E_N, atol=1e-12)


def test_a9_no_impulse_before_first_contact(s2_run):
    s, tr = s2_run.s, s2_run.traj
    assert np.allclose(tr.gap[0], 0.01, atol=1e-6)
    first = np.flatnonzero(np.any(s.LN > 0.0, axis=1))[0]
    assert np.all(s.LN[:first] == 0.0) and np.all(s.LT[:first] == 0.0)
    assert np.all(s.gap_M[:first] > 0.0)
    # "initially normal relative velocities non-zero while normal impulses are zero" (F.3/F.4)
    assert np.all(s.gamma_E_N[first - 100:first] < -0.1)


def test_a5_newton_ratio_at_every_impact_and_the_first_impact(s2_run):
    ev = transitions(s2_run.s)
    impacts = [e for e in ev if e.get("impact")]
    assert len(impacts) >= 6
    ratios = np.array([e["ratio"] for e in impacts])
    assert np.all((ratios >= -0.99 - 0.01) & (ratios <= -0.99 + 0.01)), ratios
    first = impacts[0]
    assert first["t"] == pytest.approx(0.0341, abs=1e-3)
    assert first["gamma_minus"] == pytest.approx(-0.407, rel=0.01)
    assert first["gamma_plus"] == pytest.approx(0.403, rel=0.01)
    # both contacts hit simultaneously (symmetry)
    assert {e["contact"] for e in impacts if e["t"] == first["t"]} == {0, 1}


def test_a9_bounces_then_permanent_closure(s2_run):
    s = s2_run.s
    for k in (0, 1):
        m = s.mode[:, k]
        closings = np.flatnonzero((m[1:] != OPEN) & (m[:-1] == OPEN)) + 1
        openings = np.flatnonzero((m[1:] == OPEN) & (m[:-1] != OPEN)) + 1
        assert closings.size >= 3 + 1                # ≥ 3 open/close cycles before closure
        assert s.t_M[openings[-1]] == pytest.approx(0.102, abs=2e-3)
        assert np.all(m[openings[-1] + 5:] != OPEN)  # closed for good afterwards


def test_engine_events_report_the_impacts(s2_run):
    tr = s2_run.traj
    imp = [e for e in tr.events if e["type"] == "impact"]
    big = [e for e in imp if e["gamma_n_pre"] < -1e-2]
    assert len(big) >= 6
    for e in big:
        assert e["gamma_n_post"] / e["gamma_n_pre"] == pytest.approx(-0.99, abs=0.01)
    assert min(e["time"] for e in imp) == pytest.approx(0.0341, abs=1e-3)


def test_after_settling_behaves_as_s1_and_comes_to_rest(s2_run):
    s, p, tr = s2_run.s, s2_run.p, s2_run.traj
    for k in (0, 1):
        slips = [(a, b) for a, b in stick_slip_stick(s, k) if a >= p.t_step and b - a > 1e-3]
        assert slips
    assert at_rest(tr, 0.05) < 1e-6
    assert tr.metadata["parameters"]["step"] == p.step      # parameters are in the metadata
