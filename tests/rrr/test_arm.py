"""The RRR arm and whiteboard model of thesis §2.8 (nsmb.studies.rrr_whiteboard.arm)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nsmb.references import cycloidal
from nsmb.robots.dynamics import ee_pose, gravity_torque, jacobian, rnea
from nsmb.studies.rrr_whiteboard import arm


@pytest.mark.parametrize("name", ["A", "B", "C"])
def test_known_configurations_map_to_the_stated_positions(name):
    # the thesis prints p_e to 0.1 mm (four decimals): the chain must reproduce it to 1e-4 m
    p = ee_pose(arm.rrr_arm(), arm.CONFIGURATIONS[name])[:3, 3]
    assert np.max(np.abs(p - np.array(arm.STATED_POSITIONS[name]))) <= 1e-4


def test_chain_equals_the_planar_elbow_map_everywhere():
    # the chain (placements, compiled kinematics) against the closed-form fit, random θ
    rng = np.random.default_rng(7)
    chain = arm.rrr_arm()
    for th in rng.uniform(-math.pi, math.pi, (50, 3)):
        p = ee_pose(chain, th)[:3, 3]
        assert np.allclose(p, arm.planar_elbow_position(th), atol=1e-12)


def test_jacobian_matches_finite_differences_of_the_fit():
    chain = arm.rrr_arm()
    th = np.array(arm.CONFIGURATIONS["C"]) + 0.1
    J = jacobian(chain, th)[:3]
    eps = 1e-6
    Jfd = np.column_stack([(arm.planar_elbow_position(th + eps * e)
                            - arm.planar_elbow_position(th - eps * e)) / (2 * eps)
                           for e in np.eye(3)])
    # central differences: error O(eps²) ~ 1e-12 on O(1) m/rad entries
    assert np.allclose(J, Jfd, atol=1e-8)


def test_gravity_torques_are_within_the_motor_limits():
    chain = arm.rrr_arm()
    lim = np.array(arm.TORQUE_LIMITS)
    worst = np.zeros(3)
    for t2 in np.linspace(-math.pi, math.pi, 73):
        for t3 in np.linspace(-math.pi, math.pi, 73):
            worst = np.maximum(worst, np.abs(gravity_torque(chain, [0.0, t2, t3])))
    # the stretched horizontal arm is the worst case: m2 g c2 + m3 g (L2 + c3) and m3 g c3
    g = 9.81
    m1, m2, m3 = arm.LINK_MASSES
    c2, c3 = arm.LINK_COM[1][0], arm.LINK_COM[2][0]
    assert worst[1] == pytest.approx(g * (m2 * c2 + m3 * (arm.L2 + c3)), rel=1e-9)
    assert worst[2] == pytest.approx(g * m3 * c3, rel=1e-9)
    assert np.all(worst < 0.6 * lim)


def test_inverse_dynamics_along_the_moves_is_within_the_limits():
    # the two (2.110) moves of §2.8.2 in 5 s and 2.5 s, without friction
    chain = arm.rrr_arm()
    th = {k: np.array(v) for k, v in arm.CONFIGURATIONS.items()}
    peak = np.zeros(3)
    for (a, b), tf in ((("A", "B"), 5.0), (("B", "C"), 2.5)):
        for t in np.linspace(0.0, tf, 201):
            p, v, acc = cycloidal(t, tf, th[a], th[b])
            peak = np.maximum(peak, np.abs(rnea(chain, p, v, acc)))
    assert np.all(peak < 0.6 * np.array(arm.TORQUE_LIMITS))


def test_model_rows_and_bad_input():
    m = arm.whiteboard_model()
    assert m.n_joint_friction == 3
    assert m.contacts[0].mu == 0.2 and not m.contacts[0].compliant
    assert arm.whiteboard_model(joint_friction=0.0).n_joint_friction == 0
    assert arm.whiteboard_model(stiffness=1e5, damping=100.0).contacts[0].compliant
    with pytest.raises(ValueError, match="mu"):
        arm.whiteboard_model(mu=-0.1)
    with pytest.raises(ValueError, match="joint_friction"):
        arm.whiteboard_model(joint_friction=(1.0, -1.0, 0.0))
    with pytest.raises(ValueError, match="stiffness"):
        arm.whiteboard_model(stiffness=0.0)
    with pytest.raises(ValueError, match="damping"):
        arm.whiteboard_model(damping=10.0)
    with pytest.raises(ValueError, match="masses"):
        arm.rrr_arm(masses=(1.0, 0.0, 1.0))
