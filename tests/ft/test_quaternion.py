"""K1–K3: sig, quaternion identities and the error kinematics (2.29)–(2.31)."""

import numpy as np
import pytest

from nsmb.quaternion import (
    E_inv_T,
    E_mat,
    T_mat,
    error_accel,
    error_rates,
    quat_conj,
    quat_error,
    quat_from_rot,
    quat_mul,
    quat_normalize,
    quat_rate,
    rot_from_quat,
    sig,
    skew,
)

RNG = np.random.default_rng(20150601)


def rand_quat(rng=RNG):
    return quat_normalize(rng.normal(size=4))


def test_sig_zero_odd_continuous_nan_free():
    for a in (0.2, 0.4, 4 / 7, 1.0, 2.0):
        assert sig(0.0, a) == 0.0
        x = np.concatenate([-np.logspace(-300, 2, 400), [0.0, -0.0], np.logspace(-300, 2, 400)])
        y = sig(x, a)
        assert np.all(np.isfinite(y))
        np.testing.assert_array_equal(sig(-x, a), -y)
        # continuity at 0: |sig(x)| = |x|^a -> 0
        assert abs(sig(1e-200, a)) <= 1e-200 ** a * (1 + 1e-15)
        assert np.all(np.diff(sig(np.linspace(-1, 1, 2001), a)) >= 0)  # monotone
    x = RNG.normal(size=50)
    np.testing.assert_array_equal(sig(x, 1.0), x)
    with pytest.raises(ValueError, match="alpha"):
        sig(1.0, 0.0)


def test_product_and_rotation_identities():
    for _ in range(50):
        q1, q2 = rand_quat(), rand_quat()
        R1, R2 = rot_from_quat(q1), rot_from_quat(q2)
        np.testing.assert_allclose(R1 @ R1.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(R1) == pytest.approx(1.0, abs=1e-13)
        np.testing.assert_allclose(rot_from_quat(quat_mul(q1, q2)), R1 @ R2, atol=1e-14)
        np.testing.assert_allclose(rot_from_quat(-q1), R1, atol=1e-15)
        np.testing.assert_allclose(rot_from_quat(quat_error(q1, q2)), R1 @ R2.T, atol=1e-14)
        np.testing.assert_allclose(quat_mul(q1, quat_conj(q1)), [1, 0, 0, 0], atol=1e-15)
        q_back = quat_from_rot(R1, prev=q1)
        np.testing.assert_allclose(q_back, q1, atol=1e-14)
        assert quat_from_rot(R1)[0] >= 0
        # (2.25): scalar part of q_d ⊗ q_e* is eta_e eta_d + eps_e.eps_d
        assert quat_error(q1, q2)[0] == pytest.approx(q1 @ q2, abs=1e-15)
        # (2.26) end-effector-frame vector equals R_e^T eps_de (base frame)
        eta_e, eps_e, eta_d, eps_d = q2[0], q2[1:], q1[0], q1[1:]
        eps_e_frame = eta_e * eps_d - eta_d * eps_e - skew(eps_e) @ eps_d
        np.testing.assert_allclose(R2 @ eps_e_frame, quat_error(q1, q2)[1:], atol=1e-14)


def test_E_T_identities():
    for _ in range(50):
        q = rand_quat()
        eta, eps = q[0], q[1:]
        E, T = E_mat(eta, eps), T_mat(q)
        np.testing.assert_allclose(E.T @ E, np.eye(3) - np.outer(eps, eps), atol=1e-14)  # (2.19)
        np.testing.assert_allclose(T.T @ T, np.eye(3), atol=1e-14)  # (2.20)
        np.testing.assert_allclose(T @ T.T, np.eye(4) - np.outer(q, q), atol=1e-14)  # (2.21)
        np.testing.assert_allclose(E.T @ E_inv_T(eta, eps), np.eye(3), atol=1e-12)  # (2.96)
        w = RNG.normal(size=3)
        np.testing.assert_allclose(quat_rate(q, w), 0.5 * quat_mul(np.r_[0, w], q), atol=1e-15)
    with pytest.raises(ValueError, match="eta"):
        E_inv_T(0.0, [1.0, 0.0, 0.0])


def test_study1_initial_error():
    q_e0 = np.array([-0.5, 0.5, 0.5, 0.5])
    q_d = quat_normalize([-0.0970, 0.8789, -0.2313, -0.4058])
    np.testing.assert_allclose(rot_from_quat(q_e0), [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=1e-15)
    q_de = quat_error(q_d, q_e0)
    assert q_de[0] == pytest.approx(0.16940, abs=5e-6)
    np.testing.assert_allclose(q_de[1:], [-0.47819, 0.80648, -0.30369], atol=5e-6)
    assert np.degrees(2 * np.arccos(q_de[0])) == pytest.approx(160.49, abs=5e-3)


def _smooth_traj(rng):
    """A random smooth quaternion path q(t) = exp-map of a cubic rotation vector."""
    c = rng.normal(size=(4, 3)) * 0.7
    q0 = rand_quat(rng)

    def q_of(t):
        phi = c[0] * t + c[1] * t**2 + c[2] * np.sin(2 * t) + c[3] * t**3 / 3
        ang = np.linalg.norm(phi)
        dq = np.r_[np.cos(ang / 2), np.sin(ang / 2) * phi / ang] if ang > 0 else np.r_[1, 0, 0, 0]
        return quat_mul(dq, q0)

    def omega_of(t, d=1e-5):  # spatial omega from q_dot ⊗ q* (finite differences, fine grid)
        qd = (q_of(t + d) - q_of(t - d)) / (2 * d)
        return 2 * quat_mul(qd, quat_conj(q_of(t)))[1:]

    return q_of, omega_of


def test_error_rates_match_finite_differences():
    rng = np.random.default_rng(7)
    for _ in range(5):
        qd_of, wd_of = _smooth_traj(rng)
        qe_of, we_of = _smooth_traj(rng)
        t, d = 0.37, 1e-4
        def q_de(s, qd_of=qd_of, qe_of=qe_of):
            return quat_error(qd_of(s), qe_of(s))

        fd = (q_de(t + d) - q_de(t - d)) / (2 * d)
        eta_dot, eps_dot = error_rates(q_de(t), wd_of(t), we_of(t))
        np.testing.assert_allclose(np.r_[eta_dot, eps_dot], fd, rtol=1e-6, atol=1e-8)
        # (2.31) against the central second difference of eps_de
        fdd = (q_de(t + d)[1:] - 2 * q_de(t)[1:] + q_de(t - d)[1:]) / d**2
        dd = 1e-4
        wdd = (wd_of(t + dd) - wd_of(t - dd)) / (2 * dd)
        wed = (we_of(t + dd) - we_of(t - dd)) / (2 * dd)
        acc = error_accel(q_de(t), wd_of(t), wdd, we_of(t), wed)
        np.testing.assert_allclose(acc, fdd, rtol=1e-4, atol=1e-5)
        # (A.34): omega_e = 2 E^{-T}(1/2 E omega_d - eps_dot)
        qq = q_de(t)
        w_back = 2 * E_inv_T(qq[0], qq[1:]) @ (0.5 * E_mat(qq[0], qq[1:]) @ wd_of(t) - eps_dot)
        np.testing.assert_allclose(w_back, we_of(t), rtol=1e-9, atol=1e-10)


def test_compiled_quaternion_error_is_the_numpy_one():
    """The engine law's ``q_d ⊗ q_e*`` (:func:`nsmb.control.fthic_law.quat_error_into`)
    equals :func:`nsmb.quaternion.quat_error` to round-off (products of unit-norm terms:
    1e-15)."""
    from nsmb.control.fthic_law import quat_error_into

    rng = np.random.default_rng(7)
    out = np.empty(4)
    for _ in range(200):
        qd, qe = quat_normalize(rng.normal(size=4)), quat_normalize(rng.normal(size=4))
        quat_error_into(qd, qe, out)
        np.testing.assert_allclose(out, quat_error(qd, qe), rtol=0, atol=1e-15)
