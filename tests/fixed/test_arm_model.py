"""The fixed-grasp 6R arm: reference data, finite-difference checks of J, J̇q̇ and b = C q̇ + g."""

import numpy as np
import pytest

from nsmb.control.cascade_tuning import ee_inertia
from nsmb.studies.fixed_grasp.setup import Q1_TILTED as Q1
from tests.fixed.oracle_dh_arm import cooperative_arm

rng = np.random.default_rng(4)


def test_spec_check_data_tilted_grasp(arm_pair):
    ev = arm_pair[0].evaluate(Q1, np.zeros(6))
    np.testing.assert_allclose(ev.chi, [0.35, -0.1, 0.55], atol=1e-6)
    R1 = np.array([[0, -1, 0], [-0.34202, 0, 0.939693], [-0.939693, 0, -0.34202]])
    np.testing.assert_allclose(ev.R, R1, atol=1e-5)
    np.testing.assert_allclose(
        np.linalg.eigvalsh(ev.M), [2.8e-4, 1.97e-3, 2.07e-3, 0.0768, 0.3606, 0.4571], rtol=3e-3
    )
    D = ee_inertia(ev.J, ev.M)
    np.testing.assert_allclose(
        np.diag(D), [2.1943, 2.1394, 2.5700, 0.01984, 0.00262, 0.0178], rtol=1e-3
    )
    np.testing.assert_allclose(
        np.linalg.eigvalsh(D), [3.0e-4, 2.11e-3, 2.95e-3, 1.3339, 2.1171, 3.4876], rtol=2e-2
    )
    assert np.linalg.cond(ev.J) == pytest.approx(12, rel=0.05)


def test_jacobian_and_jdot_qdot_by_finite_differences(arm_pair):
    arm = arm_pair[0]
    for _ in range(5):
        q, u = rng.normal(size=6), rng.normal(size=6)
        ev = arm.evaluate(q, u)
        eps = 1e-6
        evp, evm = arm.evaluate(q + eps * u, u), arm.evaluate(q - eps * u, u)
        np.testing.assert_allclose(ev.J[:3] @ u, (evp.chi - evm.chi) / (2 * eps), atol=1e-7)
        W = (evp.R - evm.R) / (2 * eps) @ ev.R.T
        np.testing.assert_allclose(ev.J[3:] @ u, [W[2, 1], W[0, 2], W[1, 0]], atol=1e-7)
        np.testing.assert_allclose(ev.Jdqd, (evp.J - evm.J) / (2 * eps) @ u, atol=1e-6)


def test_bias_is_coriolis_plus_gravity(arm_pair):
    """b(q, u) − g(q) = Ṁ u − ½ ∂(uᵀ M u)/∂q (Lagrange); g(q) = ∂V/∂q."""
    arm = arm_pair[0]
    for _ in range(5):
        q, u = rng.normal(size=6), rng.normal(size=6)
        eps = 1e-6
        ev, g = arm.evaluate(q, u), arm.evaluate(q, np.zeros(6)).b
        Md = (arm.evaluate(q + eps * u, u).M - arm.evaluate(q - eps * u, u).M) / (2 * eps)
        dT = np.array(
            [
                (u @ arm.evaluate(q + eps * e, u).M @ u - u @ arm.evaluate(q - eps * e, u).M @ u)
                / (4 * eps)
                for e in np.eye(6)
            ]
        )
        np.testing.assert_allclose(ev.b - g, Md @ u - dT, atol=1e-6)

        # gravity from the potential energy of the link masses
        def V(qq):
            o, R = arm.frames(qq)
            return -sum(
                m * arm.gravity @ (o[k + 1] + R[k + 1] @ arm.coms[k])
                for k, m in enumerate(arm.masses)
            )

        gV = np.array([(V(q + eps * e) - V(q - eps * e)) / (2 * eps) for e in np.eye(6)])
        np.testing.assert_allclose(g, gV, atol=1e-7)


def test_mass_matrix_spd_and_bad_shape(arm_pair):
    ev = arm_pair[1].evaluate(rng.normal(size=6), np.zeros(6))
    np.testing.assert_allclose(ev.M, ev.M.T)
    assert np.linalg.eigvalsh(ev.M).min() > 0
    with pytest.raises(ValueError, match="q and u"):
        cooperative_arm([0, 0, 0]).evaluate(np.zeros(5), np.zeros(6))
