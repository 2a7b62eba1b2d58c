"""Spatial serial chains: reference data, finite differences, energy, planar special case."""

import pickle

import numpy as np
import pytest

from nsmb.robots import JointFriction, SerialChain, coop_arm, coop_arm_pair, planar_rr, puma560
from nsmb.robots import dynamics as D


@pytest.fixture(scope="module")
def puma():
    return puma560()


def test_puma_study1_pose_matches_spec(puma):
    """Sec. 2.7: the 'study1' branch puts the tool at p_e(0), R_e(0) of the thesis."""
    T = D.ee_pose(puma, puma.configuration("study1"))
    np.testing.assert_allclose(T[:3, 3], [0.17, -0.55, 0.014], atol=5e-6)
    np.testing.assert_allclose(T[:3, :3], [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=5e-6)


def test_puma_data(puma):
    """Torque limits, armature and the joint-side friction numbers (Corke's Puma 560
    converted to the thesis's friction form)."""
    np.testing.assert_allclose(puma.torque_limits, [97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
    np.testing.assert_allclose(puma.armature, [0.784, 2.325, 0.577, 0.191, 0.171, 0.194],
                               atol=6e-4)
    fr = puma.friction
    np.testing.assert_allclose(fr.coulomb, [25.98, 10.62, 6.364, 1.068, 0.854, 0.554],
                               rtol=2e-3)
    np.testing.assert_allclose(fr.offset, [-1.252, 2.965, 0.725, -0.217, -0.188, -0.251],
                               rtol=1e-3, atol=5e-4)  # spec rounds to 3 decimals
    np.testing.assert_allclose(fr.viscous, [5.802, 9.497, 3.980, 0.412, 0.427, 0.216],
                               rtol=2e-3)
    np.testing.assert_allclose(puma.configuration("qr"), [0, np.pi / 2, -np.pi / 2, 0, 0, 0])
    assert set(puma.configurations) >= {"qz", "qr", "qs", "qn", "study1"}
    np.testing.assert_allclose(puma.saturate([200, -200, 0, 0, 0, 30]),
                               [97.6, -186.4, 0, 0, 0, 21.3])
    with pytest.raises(ValueError, match="unknown configuration"):
        puma.configuration("qx")


def test_coop_arm_matches_spec_check_data():
    """Fixed-grasp arm reference data at q_1(0): tool pose, eig(M_1), diag and eig of D_1
    (3.133)."""
    a1, a2 = coop_arm_pair()
    q1 = a1.configuration("q0")
    T = D.ee_pose(a1, q1)
    np.testing.assert_allclose(T[:3, 3], [0.35, -0.1, 0.55], atol=2e-6)
    np.testing.assert_allclose(T[:3, :3], [[0, -1, 0], [-0.34202, 0, 0.939693],
                                           [-0.939693, 0, -0.34202]], atol=2e-6)
    ev = np.linalg.eigvalsh(D.crba(a1, q1))
    np.testing.assert_allclose(ev, [2.8e-4, 1.97e-3, 2.07e-3, 0.0768, 0.3606, 0.4571],
                               rtol=2e-2)
    Dm = D.operational_space_inertia(a1, q1)
    np.testing.assert_allclose(np.diag(Dm), [2.1943, 2.1394, 2.5700, 0.01984, 0.00262, 0.0178],
                               rtol=2e-3)
    np.testing.assert_allclose(np.linalg.eigvalsh(Dm),
                               [3.0e-4, 2.11e-3, 2.95e-3, 1.3339, 2.1171, 3.4876], rtol=2e-2)
    # arm 2 mirrors arm 1 through the x-z plane: grasp point (0.35, +0.1, 0.55), R_2(0)
    T2 = D.ee_pose(a2, a2.configuration("q0"))
    np.testing.assert_allclose(T2[:3, 3], [0.35, 0.1, 0.55], atol=2e-6)
    np.testing.assert_allclose(T2[:3, :3], [[0, 1, 0], [0.34202, 0, -0.939693],
                                            [-0.939693, 0, -0.34202]], atol=2e-6)


def _rotvec_of(R):
    """Small-angle axis vector of a rotation close to the identity (vee of the skew part)."""
    return 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


@pytest.mark.parametrize("factory", [puma560, lambda: coop_arm(1)])
def test_mass_matrix_spd_and_jacobian_fd(factory):
    ch = factory()
    rng = np.random.default_rng(11)
    eps = 1e-6
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, ch.n)
        M = D.crba(ch, q)
        np.testing.assert_allclose(M, M.T, atol=1e-14)
        assert np.linalg.eigvalsh(M)[0] > 0
        J = D.jacobian(ch, q)
        Jfd = np.empty_like(J)
        for j in range(ch.n):
            dq = np.zeros(ch.n)
            dq[j] = eps
            Tp, Tm = D.ee_pose(ch, q + dq), D.ee_pose(ch, q - dq)
            Jfd[:3, j] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)
            Jfd[3:, j] = _rotvec_of(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * eps)
        np.testing.assert_allclose(J, Jfd, atol=1e-8)
        qd = rng.normal(0, 1.5, ch.n)
        fd = (D.jacobian(ch, q + eps * qd) - D.jacobian(ch, q - eps * qd)) @ qd / (2 * eps)
        np.testing.assert_allclose(D.jdot_qdot(ch, q, qd), fd, atol=1e-7)


def test_forward_dynamics_inverts_rnea(puma):
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        qd = rng.normal(0, 1, 6)
        tau = rng.normal(0, 20, 6)
        F = rng.normal(0, 5, 6)
        qdd = D.forward_dynamics(puma, q, qd, tau, wrench=F)
        back = D.rnea(puma, q, qd, qdd, friction=True) + D.jacobian(puma, q).T @ F
        np.testing.assert_allclose(back, tau, atol=1e-9)
        np.testing.assert_allclose(D.friction_torque(puma, qd),
                                   puma.friction.torque(qd))


def test_energy_conserved_puma():
    """Unforced frictionless Puma (armature on): RK4 at h = 2 ms keeps E over 5 s to 1e-6 of
    the largest kinetic energy reached (the potential's zero is arbitrary)."""
    ch = puma560(friction=False)
    q = ch.configuration("qn")
    qd = np.array([0.8, -0.5, 0.6, 1.5, -1.0, 2.0])
    tau = np.zeros(6)
    E0 = D.kinetic_energy(ch, q, qd) + D.potential_energy(ch, q)
    h = 2e-3
    worst = 0.0
    kin_max = 0.0

    def f(q, qd):
        return qd, D.forward_dynamics(ch, q, qd, tau)

    for _ in range(2500):
        k1q, k1u = f(q, qd)
        k2q, k2u = f(q + 0.5 * h * k1q, qd + 0.5 * h * k1u)
        k3q, k3u = f(q + 0.5 * h * k2q, qd + 0.5 * h * k2u)
        k4q, k4u = f(q + h * k3q, qd + h * k3u)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u)
        kin = D.kinetic_energy(ch, q, qd)
        kin_max = max(kin_max, kin)
        worst = max(worst, abs(kin + D.potential_energy(ch, q) - E0))
    assert kin_max > 10.0  # the arm really swings (gravity does work)
    assert worst / kin_max < 1e-6


def test_planar_and_spatial_rr_agree():
    """An RR arm evaluated as PlanarChain and as a standard-DH SerialChain (gravity -y)."""
    pl = planar_rr(0.4, 0.25, 1.3, 0.7, lc1=0.17, lc2=0.09, I1=0.021, I2=0.004,
                   base=(0.1, -0.2))
    base = np.eye(4)
    base[:2, 3] = pl.base
    sp = SerialChain(a=pl.lengths, alpha=[0, 0], d=[0, 0], masses=pl.masses,
                     com=[[pl.com[k] - pl.lengths[k], 0, 0] for k in range(2)],
                     inertia=[[1e-5, pl.inertias[k], pl.inertias[k]] for k in range(2)],
                     base=base, gravity=[0, -pl.gravity, 0])
    rng = np.random.default_rng(9)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 2)
        u = rng.normal(0, 2, 2)
        np.testing.assert_allclose(D.crba(sp, q), pl.mass_matrix(q), rtol=1e-12)
        np.testing.assert_allclose(D.bias(sp, q, u), pl.bias(q, u), rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(D.gravity_torque(sp, q), pl.gravity_torque(q), rtol=1e-12,
                                   atol=1e-13)
        J = D.jacobian(sp, q)
        np.testing.assert_allclose(J[:2], pl.jacobian(q), atol=1e-14)
        np.testing.assert_allclose(J[2:5], 0.0, atol=1e-15)
        np.testing.assert_allclose(J[5], [1.0, 1.0])
        np.testing.assert_allclose(D.jdot_qdot(sp, q, u)[:2], pl.jdot_qdot(q, u), atol=1e-12)
        np.testing.assert_allclose(D.ee_pose(sp, q)[:2, 3], pl.fk(q)[-1], atol=1e-15)


def test_operational_space_inertia(puma):
    q = puma.configuration("qn")
    Dm = D.operational_space_inertia(puma, q)
    J = D.jacobian(puma, q)
    M = D.crba(puma, q)
    np.testing.assert_allclose(Dm @ (J @ np.linalg.solve(M, J.T)), np.eye(6), atol=1e-9)
    assert np.linalg.eigvalsh(Dm)[0] > 0
    with pytest.raises(ValueError, match="singular"):
        D.operational_space_inertia(puma, puma.configuration("qz"))  # wrist singularity


def test_mass_bias_writes_in_place(puma):
    M = np.empty((6, 6))
    b = np.empty(6)
    q = puma.configuration("qn")
    qd = np.ones(6)
    M2, b2 = D.mass_bias(puma, q, qd, M, b)
    assert M2 is M and b2 is b
    np.testing.assert_allclose(M, D.crba(puma, q))
    np.testing.assert_allclose(b, D.bias(puma, q, qd))


def test_pickle_roundtrip(puma):
    p2 = pickle.loads(pickle.dumps(puma))
    q = puma.configuration("qn")
    np.testing.assert_array_equal(D.crba(p2, q), D.crba(puma, q))
    assert p2.name == puma.name and p2.configurations.keys() == puma.configurations.keys()


_GOOD = dict(a=[0.3, 0.2], alpha=[0, 0], d=[0, 0], masses=[1, 1],
             com=[[0, 0, 0], [0, 0, 0]], inertia=[[0.01, 0.01, 0.01]] * 2)


@pytest.mark.parametrize("change, word", [
    (dict(alpha=[0.0]), "alpha"),
    (dict(d=[0.0, np.nan]), "d"),
    (dict(masses=[1, -1]), "masses"),
    (dict(com=[[0, 0, 0]]), "com"),
    (dict(inertia=[[0.01, 0.01, 0.01], [0.01, 0.01, -0.01]]), "inertia\\[1\\].*semi-definite"),
    (dict(inertia=[[0.01, 0.01, 0.05], [0.01, 0.01, 0.01]]), "inertia\\[0\\].*triangle"),
    (dict(inertia=[np.eye(3) * 0.01, [[0.01, 0.002, 0], [0, 0.01, 0], [0, 0, 0.01]]]),
     "symmetric"),
    (dict(convention="craig"), "convention"),
    (dict(armature=[0.1]), "armature"),
    (dict(base=np.diag([1.0, 1.0, -1.0, 1.0])), "base"),
    (dict(tool=np.ones((3, 3))), "tool"),
    (dict(gravity=[0, 0]), "gravity"),
    (dict(torque_limits=[1.0, 0.0]), "torque_limits"),
    (dict(friction=JointFriction([0.1], [0.1])), "friction"),
    (dict(configurations={"home": [0.0]}), "home"),
    (dict(inertia_check="none"), "inertia_check"),
])
def test_bad_model_input(change, word):
    with pytest.raises(ValueError, match=word):
        SerialChain(**{**_GOOD, **change})


def test_psd_mode_accepts_lumped_data_but_not_negative():
    bad = dict(inertia=[[0.01, 0.01, 0.05], [0.01, 0.01, 0.01]])
    SerialChain(**{**_GOOD, **bad}, inertia_check="psd")  # triangle violated, allowed
    with pytest.raises(ValueError, match="semi-definite"):
        SerialChain(**{**_GOOD, "inertia": [[0.01, -0.01, 0.05], [0.01, 0.01, 0.01]]},
                    inertia_check="psd")


def test_bad_call_input(puma):
    with pytest.raises(ValueError, match="q"):
        D.crba(puma, np.zeros(5))
    with pytest.raises(ValueError, match="qd"):
        D.bias(puma, np.zeros(6), [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="link"):
        D.jacobian(puma, np.zeros(6), link=6)
    with pytest.raises(ValueError, match="point"):
        D.jacobian(puma, np.zeros(6), link=2, point=[0.0, 1.0])
    with pytest.raises(ValueError, match="wrench"):
        D.forward_dynamics(puma, np.zeros(6), np.zeros(6), np.zeros(6), wrench=np.zeros(3))
    with pytest.raises(ValueError, match="index"):
        coop_arm(3)


def test_perturb_is_seeded_and_leaves_kinematics(puma):
    from nsmb.robots import perturb

    a = perturb(puma, np.random.default_rng(3))
    b = perturb(puma, np.random.default_rng(3))
    np.testing.assert_array_equal(a.masses, b.masses)
    ratio = a.masses[1:] / puma.masses[1:]
    assert np.all((ratio >= 0.5) & (ratio <= 1.5)) and np.ptp(ratio) > 0
    q = puma.configuration("qn")
    np.testing.assert_array_equal(D.ee_pose(a, q), D.ee_pose(puma, q))
    np.testing.assert_array_equal(a.armature, puma.armature)
    assert not np.allclose(D.crba(a, q), D.crba(puma, q))
    s = perturb(puma, scale=1.5, com=False)  # m and I scaled, r_c kept: g and M_links scale
    np.testing.assert_allclose(D.gravity_torque(s, q), 1.5 * D.gravity_torque(puma, q),
                               rtol=1e-12)
    arm = np.diag(puma.armature)
    np.testing.assert_allclose(D.crba(s, q) - arm, 1.5 * (D.crba(puma, q) - arm), rtol=1e-12,
                               atol=1e-14)
    with pytest.raises(ValueError, match="rng"):
        perturb(puma)
    with pytest.raises(ValueError, match="spread"):
        perturb(puma, np.random.default_rng(0), spread=1.2)
