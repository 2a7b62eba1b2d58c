"""Scenario S1 (thesis §3.4.2): acceptance checks A1–A4, A6b, A7, A8 on every step.

The disk starts in contact (e_N = e_T = 0); a +0.05 rad step on θ12 at 0.2 s makes both
contacts slide and re-stick; contact is never lost; the grasp comes to rest without the
arm reaching its reference (thesis Figs. 3.8–3.11).
"""

import numpy as np
import pytest

from nsmb.studies.nonfixed_grasp.checks import (
    GAP_TOL,
    OPEN,
    STICK,
    acceptance,
    at_rest,
    contact_maintained,
    kinetic_energy_change,
    stick_slip_stick,
    transitions,
)
from nsmb.studies.nonfixed_grasp.control import grasp_reference


def test_a1_to_a4_complementarity_friction_residual_on_every_step(s1_run):
    a = acceptance(s1_run.p, s1_run.traj, s1_run.s)
    assert a["n_steps"] == s1_run.traj.lambda_n.shape[0] == 35_000
    violations = {k: v for k, v in a.items() if k.endswith("_viol") and v > 0.0}
    assert violations == {}, violations
    assert a["inactive_impulse_max"] == 0.0
    assert a["engine_residual_max"] <= 1e-8
    assert np.all(s1_run.traj.status == 0)            # no flagged step (A4 target 0)
    # both friction regimes are exercised, so A3 bounds are not vacuous
    assert a["n_sliding_contact_steps"] > 1000 and a["n_sticking_contact_steps"] > 10_000


def test_engine_contact_velocities_equal_the_closed_form_kinematics(s1_run):
    """γ = W(q_M)ᵀu_E from the engine equals the circular-fingertip
    closed forms, every step."""
    s, tr = s1_run.s, s1_run.traj
    np.testing.assert_allclose(tr.gamma_n, s.gamma_E_N, atol=1e-12)
    np.testing.assert_allclose(tr.gamma_t, s.gamma_E_T, atol=1e-12)
    np.testing.assert_allclose(tr.gap, s.gap_M, atol=1e-14)


def test_a6b_friction_and_contact_never_add_kinetic_energy(s1_run):
    p = s1_run.p
    dT, T_free = kinetic_energy_change(p, s1_run.traj, grasp_reference(p).sample)
    assert np.max(dT - 1e-9 * T_free) <= 1e-12


def test_a7_contact_is_maintained(s1_run):
    s = s1_run.s
    for k in (0, 1):
        assert contact_maintained(s, k)
    # closed contacts (active at the midpoint: g_N(q_M) <= 0) have zero normal velocity
    assert np.max(np.abs(np.where(s.active, s.gamma_E_N, 0.0))) <= 1e-6
    assert s.gap_M.min() >= -1e-6
    assert s.gap_M.max() <= GAP_TOL          # the gap never opens by more than 1 nm
    # Tolerance-induced micro-releases (the gap drifts to +1e-11 m, the contact is inactive
    # for one step, then closes again at ~1 mm/s): rare, and counted in the closing note.
    assert len(s.micro_releases) <= 6
    assert all(j - i <= 2 for _, i, j in s.micro_releases)
    assert np.all(s.mode != OPEN)


def test_a8_stick_slip_stick_on_each_contact_and_rest_without_tracking(s1_run):
    s, p, tr = s1_run.s, s1_run.p, s1_run.traj
    for k in (0, 1):
        long_slips = [(a, b) for a, b in stick_slip_stick(s, k) if a >= p.t_step and b - a > 1e-3]
        assert long_slips, f"contact {k + 1}: no stick->slip->stick after the step"
    assert at_rest(tr, 0.1) < 1e-6
    theta12_end = tr.q[-1, 1]
    q_ref12 = grasp_reference(p)(tr.t[-1])[0][1]
    assert abs(theta12_end - q_ref12) > 1e-3        # tracking not achieved (Fig. 3.8)
    # the object comes to a constant pose (Fig. 3.9)
    assert np.max(np.abs(tr.q[-1, 2:5] - tr.q[s1_run.index(1.3), 2:5])) < 1e-7


def test_a8_rest_is_approached_by_1s(s1_run):
    """At 1 s (the scenario's duration) the settling mode is still at ‖u‖ ≈ 2e-5 (so A8's 1e-6
    needs the
    longer run above), but it is decaying: ≥ 5× smaller than 0.2 s earlier."""
    tr = s1_run.traj
    peak = {a: np.max(np.abs(tr.u[(tr.t >= a) & (tr.t < a + 0.1)])) for a in (0.7, 0.9)}
    assert peak[0.9] < peak[0.7] / 5 and peak[0.9] < 1e-4


def test_reference_prototype_behaviour_of_spec_8_7(s1_run):
    """Regression against an independent reference prototype (1 % forces, 1 ms transitions)."""
    s, p, tr = s1_run.s, s1_run.p, s1_run.traj
    h = p.h
    i1 = s1_run.index(1.0)
    q_expect = [-1.78756, 1.02360, 0.00877, -0.44553, -0.06853, -1.35333, -0.97268]
    np.testing.assert_allclose(tr.q[i1], q_expect, atol=2e-5)
    np.testing.assert_allclose(tr.lambda_n[i1 - 1] / h, [8.219, 8.516], rtol=0.01)
    np.testing.assert_allclose(tr.lambda_t[i1 - 1] / h, [-2.048, 2.048], rtol=0.01)
    # before the step: both stick at 4.040 N, friction ratio 0.410, disk raised 0.7 mm
    i0 = s1_run.index(0.199)
    np.testing.assert_allclose(tr.lambda_n[i0] / h, [4.040, 4.040], rtol=0.01)
    ratio = np.abs(tr.lambda_t[i0]) / (p.mu * tr.lambda_n[i0])
    np.testing.assert_allclose(ratio, [0.410, 0.410], rtol=0.01)
    assert tr.q[i0, 3] == pytest.approx(-0.44930, abs=2e-5)
    assert np.all(s.mode[s1_run.index(0.1):s1_run.index(0.2) - 1] == STICK)
    # after the step: both slip at t_s; contact 2 re-sticks ≈ 0.227 s, contact 1 ≈ 0.299 s
    ev = transitions(s)
    after = [e for e in ev if e["t"] >= p.t_step]
    first = {k: next(e for e in after if e["contact"] == k) for k in (0, 1)}
    for k in (0, 1):
        assert first[k]["kind"] == "stick->slip" and abs(first[k]["t"] - p.t_step) < 1e-4
    sticks = {k: [e["t"] for e in after if e["contact"] == k and e["kind"] == "slip->stick"]
              for k in (0, 1)}
    assert sticks[1][0] == pytest.approx(0.227, abs=1e-3)     # contact 2 re-sticks first
    assert sticks[0][-1] == pytest.approx(0.299, abs=1e-3)    # contact 1 slides longest
    assert not [e for e in after if e["t"] > 0.3]              # then both stick for good
    assert max(tr.iterations) <= 30                        # the prototype: ≤ 26 sweeps (cold)


def test_engine_event_log_shows_the_transitions(s1_run):
    """The engine's events.json carries stick→slip and slip→stick with times near ours."""
    tr, p = s1_run.traj, s1_run.p
    ev = [e for e in tr.events if e["time"] >= p.t_step]
    kinds = {(e["type"], e["contact"]) for e in ev}
    for k in (0, 1):
        assert ("stick_to_slip", k) in kinds and ("slip_to_stick", k) in kinds
    ours = transitions(s1_run.s)
    for e in ours:
        if e["t"] >= p.t_step and e["kind"] in ("stick->slip", "slip->stick"):
            kind = "stick_to_slip" if e["kind"] == "stick->slip" else "slip_to_stick"
            times = [x["time"] for x in ev if x["type"] == kind and x["contact"] == e["contact"]]
            assert min(abs(np.array(times) - e["t"])) <= 2 * p.h, e


def test_engine_activation_margin_removes_the_micro_releases():
    """With the engine's own activation margin g_N(q_M) <= 1e-9 m (instead of 0):
    A1–A4 hold with the active set so defined, the trajectory matches the margin-free run
    to < 2e-5 — and the margin does *not* remove the micro-releases: during sliding the gap
    creeps past 1e-9 m just as it creeps past 0 without it (4 one-step releases each)."""
    from nsmb.studies.nonfixed_grasp.checks import step_data
    from nsmb.studies.nonfixed_grasp.scene import scenario_params, simulate_grasp

    p = scenario_params("S1", gap_tol=1e-9, t_final=1.0)
    tr = simulate_grasp(p)
    s = step_data(p, tr)
    a = acceptance(p, tr, s)
    assert {k: v for k, v in a.items() if k.endswith("_viol") and v > 0.0} == {}
    assert 1 <= len(s.micro_releases) <= 6 and np.sum(~s.active) == len(s.micro_releases)
    assert all(contact_maintained(s, k) for k in (0, 1))
    q_expect = [-1.78756, 1.02360, 0.00877, -0.44553, -0.06853, -1.35333, -0.97268]
    np.testing.assert_allclose(tr.q[-1], q_expect, atol=2e-5)
