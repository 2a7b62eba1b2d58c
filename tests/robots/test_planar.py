"""Planar chain kernels against the RR closed forms and the S1 start."""

import pickle

import numpy as np
import pytest

from nsmb.robots import JointFriction, PlanarChain, planar_rr
from nsmb.robots.planar import (
    planar_bias,
    planar_fk,
    planar_mass_matrix,
    planar_point_jacobian,
    planar_point_jdot_qdot,
    planar_point_position,
)

G = 9.81


def rr_closed_form(arm, q, u):
    """M, C u and g of §8.3 written out by hand."""
    l1 = arm.lengths[0]
    m1, m2 = arm.masses
    lc1, lc2 = arm.com
    I1, I2 = arm.inertias
    c1, c2 = np.cos(q[0]), np.cos(q[1])
    s2 = np.sin(q[1])
    c12 = np.cos(q[0] + q[1])
    M = np.array([
        [m1 * lc1**2 + I1 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I2,
         m2 * (lc2**2 + l1 * lc2 * c2) + I2],
        [m2 * (lc2**2 + l1 * lc2 * c2) + I2, m2 * lc2**2 + I2]])
    kappa = -m2 * l1 * lc2 * s2
    Cu = np.array([kappa * (2 * u[0] * u[1] + u[1] ** 2), -kappa * u[0] ** 2])
    g = np.array([(m1 * lc1 + m2 * l1) * G * c1 + m2 * lc2 * G * c12, m2 * lc2 * G * c12])
    return M, Cu, g


@pytest.fixture(scope="module")
def odd_rr():
    """An RR arm with unequal, non-default parameters (so symmetric slips cannot hide)."""
    return planar_rr(0.4, 0.25, 1.3, 0.7, lc1=0.17, lc2=0.09, I1=0.021, I2=0.004,
                     base=(0.1, -0.2))


def test_rr_matches_closed_form(odd_rr):
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 2)
        u = rng.normal(0, 2, 2)
        M, Cu, g = rr_closed_form(odd_rr, q, u)
        np.testing.assert_allclose(odd_rr.mass_matrix(q), M, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(odd_rr.gravity_torque(q), g, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(odd_rr.bias(q, u), Cu + g, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(odd_rr.bias(q, u) - odd_rr.bias(q, 0 * u), Cu,
                                   rtol=1e-10, atol=1e-12)


def test_spec_S1_numbers():
    """§8.6 unit-test data at q(0) of S1: M_arm, elbow 1 and fingertip 1 (defaults of §8.5)."""
    arm1 = planar_rr(base=(-0.25, 0.0))
    q1 = np.array([-1.777901, 0.972123])
    np.testing.assert_allclose(arm1.mass_matrix(q1), [[0.20072, 0.05536], [0.05536, 0.03]],
                               atol=6e-6)
    pts = arm1.fk(q1)
    np.testing.assert_allclose(pts[1], [-0.311688, -0.293589], atol=1e-6)
    np.testing.assert_allclose(pts[2], [-0.103923, -0.51], atol=1e-6)
    arm3 = planar_rr(base=(0.25, 0.0))
    np.testing.assert_allclose(arm3.point([-1.363692, -0.972123]), [0.103923, -0.51], atol=1e-6)
    # J_f of §8.3 and the theta-block of w_N1 in §8.6: -J_f^T n_1 = (-0.51471, -0.2913)
    Jf = arm1.jacobian(q1)
    s1, c1 = np.sin(q1[0]), np.cos(q1[0])
    s12, c12 = np.sin(q1.sum()), np.cos(q1.sum())
    np.testing.assert_allclose(Jf, [[-0.3 * s1 - 0.3 * s12, -0.3 * s12],
                                    [0.3 * c1 + 0.3 * c12, 0.3 * c12]], atol=1e-15)
    d = np.array([0.0, -0.45]) - pts[2]
    n1 = d / np.linalg.norm(d)
    np.testing.assert_allclose(-Jf.T @ n1, [-0.51471, -0.2913], atol=6e-5)


def three_link():
    return PlanarChain(lengths=[0.5, 0.3, 0.2], com=[0.2, 0.1, 0.15], masses=[2.0, 1.0, 0.5],
                       inertias=[0.04, 0.01, 0.003], base=[0.3, 1.0])


def test_jacobian_finite_difference():
    ch = three_link()
    rng = np.random.default_rng(2)
    eps = 1e-6
    for link in range(3):
        r = rng.normal(0, 0.1, 2)
        for _ in range(5):
            q = rng.uniform(-3, 3, 3)
            J = ch.jacobian(q, link, r)
            Jfd = np.empty((2, 3))
            for j in range(3):
                dq = np.zeros(3)
                dq[j] = eps
                Jfd[:, j] = (ch.point(q + dq, link, r) - ch.point(q - dq, link, r)) / (2 * eps)
            np.testing.assert_allclose(J, Jfd, atol=1e-9)


def test_jdot_qdot_finite_difference():
    ch = three_link()
    rng = np.random.default_rng(3)
    eps = 1e-6
    for link in range(3):
        r = rng.normal(0, 0.1, 2)
        q = rng.uniform(-3, 3, 3)
        u = rng.normal(0, 2, 3)
        fd = (ch.jacobian(q + eps * u, link, r) - ch.jacobian(q - eps * u, link, r)) @ u / (2 * eps)
        np.testing.assert_allclose(ch.jdot_qdot(q, u, link, r), fd, atol=1e-7)


def test_bias_is_lagrangian():
    """C u = M' u - 1/2 d(u^T M u)/dq and g = dV/dq, by central differences (3-link chain)."""
    ch = three_link()
    rng = np.random.default_rng(4)
    eps = 1e-6
    for _ in range(5):
        q = rng.uniform(-3, 3, 3)
        u = rng.normal(0, 2, 3)
        Mdot_u = (ch.mass_matrix(q + eps * u) - ch.mass_matrix(q - eps * u)) @ u / (2 * eps)
        dT = np.empty(3)
        dV = np.empty(3)
        for j in range(3):
            dq = np.zeros(3)
            dq[j] = eps
            dT[j] = (u @ ch.mass_matrix(q + dq) @ u - u @ ch.mass_matrix(q - dq) @ u) / (4 * eps)
            dV[j] = (ch.energy(q + dq, 0 * u) - ch.energy(q - dq, 0 * u)) / (2 * eps)
        np.testing.assert_allclose(ch.gravity_torque(q), dV, atol=1e-7)
        np.testing.assert_allclose(ch.bias(q, u), Mdot_u - dT + dV, atol=1e-6)
        assert np.all(np.linalg.eigvalsh(ch.mass_matrix(q)) > 0)


def test_energy_conserved_rk4():
    """Unforced, frictionless 3-link chain: RK4 at h = 1 ms keeps E over 5 s to 1e-6 of the
    largest kinetic energy reached (observed 1.5e-7; the potential's zero is arbitrary)."""
    ch = three_link()
    q = np.array([0.3, -0.8, 1.2])
    u = np.array([1.0, -2.0, 0.5])
    tau = np.zeros(3)
    E0 = ch.energy(q, u)
    h = 1e-3
    worst = 0.0
    kin_max = 0.0

    def f(q, u):
        return u, ch.forward_dynamics(q, u, tau)

    for _ in range(5000):
        k1q, k1u = f(q, u)
        k2q, k2u = f(q + 0.5 * h * k1q, u + 0.5 * h * k1u)
        k3q, k3u = f(q + 0.5 * h * k2q, u + 0.5 * h * k2u)
        k4q, k4u = f(q + h * k3q, u + h * k3u)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        u = u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u)
        E = ch.energy(q, u)
        kin_max = max(kin_max, E - ch.energy(q, 0 * u))
        worst = max(worst, abs(E - E0))
    assert kin_max > 5.0  # the chain really swings
    assert worst / kin_max < 1e-6


def test_raw_kernels_write_outputs():
    ch = planar_rr()
    q = np.array([0.2, 0.4])
    u = np.array([0.5, -1.0])
    pts = np.full((3, 2), np.nan)
    planar_fk(ch.lengths, ch.base, q, pts)
    assert np.all(np.isfinite(pts))
    M = np.full((2, 2), np.nan)
    planar_mass_matrix(ch.lengths, ch.com, ch.masses, ch.inertias, q, M)
    b = np.full(2, np.nan)
    planar_bias(ch.lengths, ch.com, ch.masses, ch.inertias, 9.81, q, u, b)
    J = np.full((2, 2), np.nan)
    planar_point_jacobian(ch.lengths, ch.base, q, 1, np.array([0.3, 0.0]), J)
    a = np.full(2, np.nan)
    planar_point_jdot_qdot(ch.lengths, q, u, 1, np.array([0.3, 0.0]), a)
    p = np.full(2, np.nan)
    planar_point_position(ch.lengths, ch.base, q, 1, np.array([0.3, 0.0]), p)
    np.testing.assert_allclose(p, pts[2], atol=1e-15)
    np.testing.assert_allclose(M, ch.mass_matrix(q))
    np.testing.assert_allclose(b, ch.bias(q, u))
    # the link-0 point Jacobian has a zero second column
    planar_point_jacobian(ch.lengths, ch.base, q, 0, np.array([0.1, 0.02]), J)
    assert np.all(J[:, 1] == 0.0)


def test_friction_and_forward_dynamics():
    fr = JointFriction(viscous=[0.5, 0.2], coulomb=[1.0, 0.3], offset=[0.1, -0.05])
    ch = planar_rr(friction=fr)
    np.testing.assert_allclose(ch.friction_torque([2.0, -1.0]), [1.0 + 0.1 + 1.0,
                                                                 -0.3 - 0.05 - 0.2])
    np.testing.assert_allclose(ch.friction_torque([0.0, 0.0]), [0.1, -0.05])  # thesis form
    corke = JointFriction([0.5, 0.2], [1.0, 0.3], [0.1, -0.05], offset_at_rest=False)
    np.testing.assert_allclose(corke.torque([0.0, 0.0]), [0.0, 0.0])
    smooth = JointFriction([0.0, 0.0], [1.0, 1.0], smoothing=50.0)
    np.testing.assert_allclose(smooth.torque([0.01, -1.0]), [np.tanh(0.5), -np.tanh(50.0)])
    q, u, tau = np.array([0.1, 0.2]), np.array([0.3, -0.4]), np.array([1.0, -2.0])
    ud = ch.forward_dynamics(q, u, tau)
    np.testing.assert_allclose(ch.mass_matrix(q) @ ud + ch.bias(q, u) + ch.friction_torque(u),
                               tau, atol=1e-12)


def test_pickle_and_frozen():
    ch = planar_rr(base=(0.25, 0.0))
    ch2 = pickle.loads(pickle.dumps(ch))
    np.testing.assert_array_equal(ch2.base, ch.base)
    with pytest.raises(ValueError):
        ch.lengths[0] = 1.0  # read-only array
    with pytest.raises(AttributeError):
        ch.gravity = 1.0  # frozen dataclass


@pytest.mark.parametrize("kwargs, word", [
    (dict(lengths=[0.3, 0.3], com=[0.1, 0.1], masses=[1], inertias=[0.1, 0.1]), "masses"),
    (dict(lengths=[0.3, 0.3], com=[0.1], masses=[1, 1], inertias=[0.1, 0.1]), "com"),
    (dict(lengths=[0.3, np.nan], com=[0.1, 0.1], masses=[1, 1], inertias=[0.1, 0.1]), "lengths"),
    (dict(lengths=[0.3, -0.3], com=[0.1, 0.1], masses=[1, 1], inertias=[0.1, 0.1]), "lengths"),
    (dict(lengths=[0.3, 0.3], com=[0.1, 0.1], masses=[1, -1], inertias=[0.1, 0.1]), "masses"),
    (dict(lengths=[0.3, 0.3], com=[0.1, 0.1], masses=[1, 1], inertias=[0.1, -1]), "inertias"),
    (dict(lengths=[0.3, 0.3], com=[0.1, 0.1], masses=[1, 1], inertias=[0.1, 0.1],
          base=[0.0, 0.0, 0.0]), "base"),
    (dict(lengths=[0.3, 0.3], com=[0.1, 0.1], masses=[1, 1], inertias=[0.1, 0.1],
          friction=JointFriction([0.1], [0.1])), "friction"),
])
def test_bad_model_input(kwargs, word):
    with pytest.raises(ValueError, match=word):
        PlanarChain(**kwargs)


def test_bad_call_input():
    ch = planar_rr()
    with pytest.raises(ValueError, match="q"):
        ch.mass_matrix([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="q"):
        ch.mass_matrix([0.1, np.nan])
    with pytest.raises(ValueError, match="u"):
        ch.bias([0.1, 0.2], [np.inf, 0.0])
    with pytest.raises(ValueError, match="link"):
        ch.jacobian([0.1, 0.2], link=2)
    with pytest.raises(ValueError, match="smoothing"):
        JointFriction([0.1], [0.1], smoothing=-1.0)
