"""PD + gravity compensation (3.136) and its step reference."""

import numpy as np
import pytest

from nsmb.control.base import Controller, Sensors
from nsmb.control.pd import PDGravityController, StepReference
from nsmb.studies.nonfixed_grasp.control import JOINTS, grasp_controller, grasp_reference
from nsmb.studies.nonfixed_grasp.kinematics import arm_gravity, smooth_forces
from nsmb.studies.nonfixed_grasp.params import initial_state, reference_joints, s1_params


def test_formula_3_136_on_the_grasp():
    p = s1_params()
    ctrl = grasp_controller(p)
    assert isinstance(ctrl, Controller)
    rng = np.random.default_rng(0)
    q, _ = initial_state(p)
    q = q + rng.normal(scale=0.1, size=7)
    u = rng.normal(size=7)
    tau = ctrl(0.1, q, u, Sensors())
    qref = reference_joints(p)
    idx = list(JOINTS)
    expect = 300.0 * (qref - q[idx]) - 10.0 * u[idx]
    expect[:2] += arm_gravity(p, q[[0, 1]])
    expect[2:] += arm_gravity(p, q[[5, 6]])
    np.testing.assert_allclose(tau[idx], expect, rtol=1e-14)
    assert np.all(tau[[2, 3, 4]] == 0.0)


def test_gravity_is_cancelled_in_h_at_rest_on_reference():
    """With q = q_ref and u = 0 the arm rows of h vanish: only the PD term acts (§8.3)."""
    p = s1_params()
    ctrl = grasp_controller(p)
    q, u = initial_state(p)
    q[list(JOINTS)] = reference_joints(p)
    h = smooth_forces(p, q, u, ctrl(0.0, q, u, Sensors()))
    np.testing.assert_allclose(h[list(JOINTS)], 0.0, atol=1e-12)
    assert h[3] == pytest.approx(-p.m_o * p.g)


def test_step_reference_switches_at_t_step_on_link_2_of_arm_1():
    p = s1_params()
    ref = grasp_reference(p)
    before, _ = ref(0.2 - 1e-12)
    after, dq = ref(0.2)
    np.testing.assert_allclose(after - before, [0, 0.05, 0, 0])
    assert np.all(dq == 0)
    samples = ref.sample([0.0, 0.19, 0.2, 0.5])
    np.testing.assert_allclose(samples[:, 1] - before[1], [0, 0, 0.05, 0.05])


def test_bad_inputs():
    ref = StepReference((0.0, 0.0))
    with pytest.raises(ValueError, match="Kp"):
        PDGravityController(3, [0, 1], -1.0, 1.0, ref)
    with pytest.raises(ValueError, match="joints"):
        PDGravityController(3, [0, 3], 1.0, 1.0, ref)
    with pytest.raises(ValueError, match="Kd"):
        PDGravityController(3, [0, 1], 1.0, [1.0, 2.0, 3.0], ref)
    with pytest.raises(ValueError, match="step joint"):
        StepReference((0.0, 0.0), ((0.1, 2, 0.1),))
    with pytest.raises(ValueError, match="reference"):
        PDGravityController(3, [0, 1, 2], 1.0, 1.0, ref)


def test_compiled_and_python_paths_agree():
    """The numba kernel (StepReference + planar chains) equals the generic Python path."""
    from nsmb.studies.nonfixed_grasp.control import grasp_arms

    p = s1_params()
    fast = grasp_controller(p)
    ref = grasp_reference(p)
    slow = PDGravityController(7, JOINTS, p.Kp, p.Kd, lambda t: ref(t),
                               planar_chains=((0, grasp_arms(p)[0]), (5, grasp_arms(p)[1])))
    assert fast._fast and not slow._fast
    rng = np.random.default_rng(1)
    q0, _ = initial_state(p)
    for t in (0.0, 0.19999, 0.2, 0.7):
        q = q0 + rng.normal(scale=0.2, size=7)
        u = rng.normal(size=7)
        np.testing.assert_allclose(fast(t, q, u, Sensors()), slow(t, q, u, Sensors()), rtol=1e-13,
                                   atol=1e-13)
