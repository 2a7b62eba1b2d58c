"""A11: contact kinematics W_N, W_T, ġ_N = γ_N, M SPD, and reference numbers at S1 q(0)."""

import numpy as np

from nsmb.studies.nonfixed_grasp.kinematics import (
    arm_mass,
    contact_frames,
    contact_jacobians,
    delassus,
    mass_matrix,
    material_contact_points,
    material_point_positions,
)
from nsmb.studies.nonfixed_grasp.params import initial_state, s1_params

# unit-test data at S1 q(0)
WN_T = [[-0.51471, -0.2913, 0.86603, 0.5, 0, 0, 0], [0, 0, -0.86603, 0.5, 0, 0.51471, 0.2913]]
WT_T = [[0.10849, -0.09172, -0.5, 0.86603, -0.1, 0, 0],
        [0, 0, -0.5, -0.86603, -0.1, 0.10849, -0.09172]]
M_ARM = [[0.20072, 0.05536], [0.05536, 0.03]]
G_SPEC = [[4.8338, -1, 0.955, -1.7321], [-1, 4.8338, 1.7321, -0.955],
          [0.955, 1.7321, 7.0632, 3], [-1.7321, -0.955, 3, 7.0632]]


def test_spec_numbers_at_s1_q0():
    p = s1_params()
    q0, _ = initial_state(p)
    WN, WT = contact_jacobians(p, q0)
    np.testing.assert_allclose(WN.T, WN_T, atol=1e-5)
    np.testing.assert_allclose(WT.T, WT_T, atol=1e-5)
    np.testing.assert_allclose(arm_mass(p, q0[1]), M_ARM, atol=1e-5)
    np.testing.assert_allclose(delassus(p, q0), G_SPEC, atol=1e-4)


def _random_states(n, seed=11):
    p = s1_params()
    q0, _ = initial_state(p)
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = q0 + rng.normal(scale=[0.05, 0.05, 0.01, 0.01, 0.5, 0.05, 0.05])
        u = rng.normal(size=7)
        yield p, q, u


def test_normal_gap_rate_equals_WN_T_u_by_central_differences():
    for p, q, u in _random_states(20):
        WN, _ = contact_jacobians(p, q)
        eps = 1e-6
        gp, _, _ = contact_frames(p, q + eps * u)
        gm, _, _ = contact_frames(p, q - eps * u)
        np.testing.assert_allclose((gp - gm) / (2 * eps), WN.T @ u, atol=1e-7)


def test_relative_contact_point_velocity_matches_W_by_central_differences():
    """Material contact points, moved with the bodies: (v_disk − v_finger)·(n, t) = Wᵀu."""
    for p, q, u in _random_states(20, seed=3):
        WN, WT = contact_jacobians(p, q)
        _, n, t = contact_frames(p, q)
        frozen = material_contact_points(p, q)
        eps = 1e-6
        plus = material_point_positions(p, q + eps * u, frozen)
        minus = material_point_positions(p, q - eps * u, frozen)
        for k in (0, 1):
            v_f = (plus[k][0] - minus[k][0]) / (2 * eps)
            v_d = (plus[k][1] - minus[k][1]) / (2 * eps)
            rel = v_d - v_f
            assert abs(rel @ n[k] - WN[:, k] @ u) < 1e-7
            assert abs(rel @ t[k] - WT[:, k] @ u) < 1e-7
        # the two material points coincide at q in contact-point terms (both on the normal line)
        at = material_point_positions(p, q, frozen)
        for k in (0, 1):
            d = at[k][1] - at[k][0]
            assert abs(d @ t[k]) < 1e-12


def test_mass_matrix_symmetric_positive_definite():
    for p, q, _ in _random_states(20, seed=7):
        M = mass_matrix(p, q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0


def test_batch_kinematics_equals_pointwise():
    from nsmb.studies.nonfixed_grasp.kinematics import contact_kinematics_batch

    states = list(_random_states(10, seed=19))
    p = states[0][0]
    Q = np.array([q for _, q, _ in states])
    gN, WN, WT = contact_kinematics_batch(p, Q)
    for r, (_, q, _) in enumerate(states):
        g1, _, _ = contact_frames(p, q)
        W1N, W1T = contact_jacobians(p, q)
        np.testing.assert_allclose(gN[r], g1, atol=1e-15)
        np.testing.assert_allclose(WN[r], W1N, atol=1e-15)
        np.testing.assert_allclose(WT[r], W1T, atol=1e-15)


def test_closed_form_arm_model_equals_robots_planar_rr():
    """RR closed forms vs nsmb.robots (Kane's form): M, C u̇ + g, g, J_f."""
    from nsmb.studies.nonfixed_grasp.control import grasp_arms
    from nsmb.studies.nonfixed_grasp.kinematics import (
        arm_coriolis,
        arm_gravity,
        arm_points,
        fingertip_jacobian,
    )

    for p, q, u in _random_states(10, seed=23):
        for arm, chain in zip((0, 1), grasp_arms(p), strict=True):
            idx = [0, 1] if arm == 0 else [5, 6]
            th, dth = q[idx], u[idx]
            np.testing.assert_allclose(chain.mass_matrix(th), arm_mass(p, th[1]), atol=1e-14)
            np.testing.assert_allclose(chain.bias(th, dth),
                                       arm_coriolis(p, th, dth) + arm_gravity(p, th), atol=1e-13)
            np.testing.assert_allclose(chain.gravity_torque(th), arm_gravity(p, th), atol=1e-13)
            np.testing.assert_allclose(chain.jacobian(th), fingertip_jacobian(p, q, arm),
                                       atol=1e-14)
            np.testing.assert_allclose(chain.point(th), arm_points(p, q, arm)[1], atol=1e-14)
