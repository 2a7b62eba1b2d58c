"""Scenario geometry of S1/S2: q(0) and q_ref by inverse kinematics, parameters."""

import math

import numpy as np
import pytest

from nsmb.studies.nonfixed_grasp.kinematics import arm_points, contact_frames
from nsmb.studies.nonfixed_grasp.params import (
    PROVENANCE,
    GraspParams,
    initial_state,
    reference_joints,
    rr_inverse_kinematics,
    s1_params,
    s2_params,
)

# The reference numbers of the S1/S2 set-up.
S1_Q0 = [-1.777901, 0.972123, 0, -0.45, 0, -1.363692, -0.972123]
S2_Q0 = [-1.787070, 0.954055, 0, -0.45, 0, -1.354522, -0.954055]
QREF = [-1.772960, 0.980572, -1.368632, -0.980572]


def test_s1_initial_state_matches_spec():
    q0, u0 = initial_state(s1_params())
    np.testing.assert_allclose(q0, S1_Q0, atol=1e-5, rtol=0)
    assert np.all(u0 == 0)


def test_s2_initial_state_matches_spec_and_gap_is_10mm():
    p = s2_params()
    q0, _ = initial_state(p)
    np.testing.assert_allclose(q0, S2_Q0, atol=1e-5, rtol=0)
    gN, _, _ = contact_frames(p, q0)
    np.testing.assert_allclose(gN, [0.01, 0.01], atol=1e-12)


def test_references_match_spec_and_push_5mm_into_the_disk():
    p = s1_params()
    qref = reference_joints(p)
    np.testing.assert_allclose(qref, QREF, atol=1e-5, rtol=0)
    q = np.array([qref[0], qref[1], 0.0, -0.45, 0.0, qref[2], qref[3]])
    gN, _, _ = contact_frames(p, q)
    np.testing.assert_allclose(gN, [-0.005, -0.005], atol=1e-12)


def test_s1_fingertips_and_elbow_positions():
    p = s1_params()
    q0, _ = initial_state(p)
    elbow1, tip1 = arm_points(p, q0, 0)
    _, tip3 = arm_points(p, q0, 1)
    np.testing.assert_allclose(tip1, [-0.103923, -0.51], atol=1e-6)
    np.testing.assert_allclose(tip3, [0.103923, -0.51], atol=1e-6)
    np.testing.assert_allclose(elbow1, [-0.311688, -0.293589], atol=1e-6)
    # elbows outward: manipulator 1's elbow left of its base, manipulator 3's right of its base
    elbow3, _ = arm_points(p, q0, 1)
    assert elbow1[0] < p.base1_x and elbow3[0] > p.base3_x


def test_inverse_kinematics_roundtrip_and_reach():
    rng = np.random.default_rng(5)
    for _ in range(50):
        th = rng.uniform(-math.pi, math.pi, 2)
        th[1] = rng.uniform(0.1, 3.0) * rng.choice([-1, 1])
        tip = np.array([0.3 * math.cos(th[0]) + 0.25 * math.cos(th.sum()),
                        0.3 * math.sin(th[0]) + 0.25 * math.sin(th.sum())])
        sol = rr_inverse_kinematics(0.3, 0.25, np.zeros(2), tip, elbow=np.sign(th[1]))
        np.testing.assert_allclose(np.angle(np.exp(1j * (sol - th))), 0, atol=1e-9)
    with pytest.raises(ValueError, match="out of reach"):
        rr_inverse_kinematics(0.3, 0.3, np.zeros(2), np.array([0.7, 0.0]), 1.0)


def test_defaults_are_the_spec_values_and_derived_fields_follow():
    p = GraspParams()
    dims = (p.l1, p.l2, p.m1, p.m2, p.m_o, p.R, p.r_f, p.mu)
    assert dims == (0.3, 0.3, 1.0, 1.0, 0.5, 0.1, 0.02, 0.3)
    assert (p.Kp, p.Kd, p.h, p.tol, p.g) == (300.0, 10.0, 4e-5, 1e-9, 9.81)
    assert math.isclose(p.I1, 0.0075) and math.isclose(p.J_o, 0.0025) and p.lc1 == 0.15
    q = p.with_overrides(m_o=1.0, l2=0.4)
    assert math.isclose(q.J_o, 0.005) and math.isclose(q.lc2, 0.2) and math.isclose(q.I2, 0.04 / 3)
    assert q.with_overrides(J_o=0.01).J_o == 0.01
    s2 = s2_params()
    assert (s2.e_N, s2.e_T, s2.gap0, s2.t_step) == (0.99, 0.0, 0.01, 0.4)
    # every field is labelled T or P
    from dataclasses import fields
    assert {f.name for f in fields(GraspParams)} - {"scenario"} == set(PROVENANCE)


@pytest.mark.parametrize(
    "kw, name",
    [({"mu": -0.1}, "mu"), ({"e_N": 1.5}, "e_N"), ({"h": 0.0}, "h"), ({"R": float("nan")}, "R"),
     ({"contact": "soft"}, "contact"), ({"grasp_angle_deg": 95.0}, "grasp_angle_deg"),
     ({"m1": -1.0}, "m1")],
)
def test_bad_parameters_raise_naming_them(kw, name):
    with pytest.raises(ValueError, match=name):
        s1_params(**kw)


def test_unknown_parameter_is_rejected():
    with pytest.raises(ValueError, match="unknown non-fixed-grasp parameter 'massy'"):
        s1_params(massy=1.0)
