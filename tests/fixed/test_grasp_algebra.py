"""B1 grasp algebra, B2 Lemma E.1, B3 derivative formulas."""

import numpy as np
import pytest

from nsmb.grasp.kinematics import (
    J_o,
    J_oi,
    J_oi_dot,
    decompose,
    grasp_pinv_T,
    internal_force_magnitude,
    object_wrench,
    squeeze_wrench,
)
from nsmb.grasp.so3 import (
    L_dot,
    L_matrix,
    T_zyx,
    T_zyx_dot,
    euler_zyx,
    euler_zyx_from_R,
    exp_so3,
    rot_error,
    skew,
)

rng = np.random.default_rng(8)


def rand_R(angle_max=np.pi):
    ax = rng.normal(size=3)
    ax /= np.linalg.norm(ax)
    return exp_so3(ax * rng.uniform(0, angle_max))


def test_B1_grasp_inverse_projector_and_null_space():
    for n in (2, 3):
        ps = [rng.normal(scale=0.1, size=3) for _ in range(n)]
        Jo = J_o(ps)
        G = grasp_pinv_T(ps)
        np.testing.assert_allclose(Jo.T @ G, np.eye(6), atol=1e-12)
        P = G @ Jo.T
        np.testing.assert_allclose(P @ P, P, atol=1e-12)
        assert np.linalg.matrix_rank(P, tol=1e-9) == 6
        assert np.max(np.abs(P - P.T)) > 1e-3  # not the Moore–Penrose projector
        for _ in range(5):
            h = rng.normal(size=6 * n)
            h_M, h_I = decompose(h, ps)
            np.testing.assert_allclose(Jo.T @ h_I, 0.0, atol=1e-12)
            np.testing.assert_allclose(h_M + h_I, h, atol=1e-14)
            np.testing.assert_allclose(object_wrench(h, ps), Jo.T @ h_M, atol=1e-12)
        for p in ps:
            Jinv = np.eye(6)
            Jinv[:3, 3:] = -skew(p)
            np.testing.assert_allclose(np.linalg.inv(J_oi(p)), Jinv, atol=1e-14)


def test_B1_object_wrench_is_force_and_moment_about_O():
    p1, p2 = np.array([0.0, 0.1, 0.0]), np.array([0.0, -0.1, 0.0])
    h = np.zeros(12)
    h[0] = 2.0  # arm 1 pushes +x at the grasp point O - p1 = (0, -0.1, 0) relative to O
    ho = object_wrench(h, [p1, p2])
    np.testing.assert_allclose(ho[:3], [2.0, 0, 0])
    np.testing.assert_allclose(ho[3:], np.cross(-p1, [2.0, 0, 0]))


def test_squeeze_wrench_is_internal_and_compressive():
    p1 = np.array([0.0, 0.1, 0.0])
    ps = [p1, -p1]
    hI = squeeze_wrench(5.0, ps)
    np.testing.assert_allclose(J_o(ps).T @ hI, 0.0, atol=1e-14)
    _, hI2 = decompose(hI, ps)
    np.testing.assert_allclose(hI2, hI, atol=1e-14)
    assert internal_force_magnitude(hI, ps) == pytest.approx(5.0)
    assert hI[1] > 0 and hI[7] < 0  # arm 1 (at −y) pushes +y, arm 2 pushes −y


def test_decompose_rejects_bad_shape():
    with pytest.raises(ValueError, match="h"):
        decompose(np.zeros(5), [np.zeros(3), np.ones(3)])


def test_B2_lemma_E1():
    for _ in range(20):
        R1 = rand_R()
        R2 = rand_R(np.pi / 2 * 0.95) @ R1
        D = R2 - R1
        sv = np.linalg.svd(D, compute_uv=False)
        assert np.sum(sv > 1e-9) == 2
        xi21 = rot_error(R1, R2)
        np.testing.assert_allclose(D.T @ xi21, 0.0, atol=1e-12)
        Rrel = R2 @ R1.T  # R2 = Rrel R1: rotation about world axis r by θ
        th = np.arccos(np.clip((np.trace(Rrel) - 1) / 2, -1, 1))
        r = np.array([Rrel[2, 1] - Rrel[1, 2], Rrel[0, 2] - Rrel[2, 0], Rrel[1, 0] - Rrel[0, 1]])
        r /= 2 * np.sin(th)
        np.testing.assert_allclose(xi21, r * np.sin(th), atol=1e-12)


def _fd(f, t, eps=1e-6):
    return (f(t + eps) - f(t - eps)) / (2 * eps)


def test_B3_derivative_formulas():
    R0a, R0b = rand_R(), rand_R()
    wa, wb = rng.normal(size=3), rng.normal(size=3)
    Ra = lambda t: exp_so3(wa * t) @ R0a  # noqa: E731  (spatial angular velocity wa)
    Rb = lambda t: exp_so3(wb * t) @ R0b  # noqa: E731
    t = 0.3
    # ξ = rot_error(act=Ra, tgt=Rb): ξ̇ = Lᵀ ω_tgt − L ω_act, L = L(tgt, act)
    L = L_matrix(Rb(t), Ra(t))
    xid = _fd(lambda s: rot_error(Ra(s), Rb(s)), t)
    np.testing.assert_allclose(xid, L.T @ wb - L @ wa, rtol=1e-6, atol=1e-8)
    Ld = _fd(lambda s: L_matrix(Rb(s), Ra(s)), t)
    np.testing.assert_allclose(Ld, L_dot(Rb(t), wb, Ra(t), wa), rtol=1e-6, atol=1e-8)
    # rigid stick: J̇_oi with ṗ = ω × p
    p0 = rng.normal(size=3)
    p = lambda s: exp_so3(wa * s) @ p0  # noqa: E731
    np.testing.assert_allclose(
        _fd(lambda s: J_oi(p(s)), t), J_oi_dot(p(t), wa), rtol=1e-6, atol=1e-8
    )
    # ZYX angles: ω = T(φ) φ̇ and Ṫ
    phi0, phid = rng.normal(scale=0.5, size=3), rng.normal(size=3)
    phi = lambda s: phi0 + phid * s  # noqa: E731
    Rd = _fd(lambda s: euler_zyx(phi(s)), t)
    W = Rd @ euler_zyx(phi(t)).T
    w_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
    np.testing.assert_allclose(w_fd, T_zyx(phi(t)) @ phid, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(
        _fd(lambda s: T_zyx(phi(s)), t), T_zyx_dot(phi(t), phid), rtol=1e-6, atol=1e-8
    )
    np.testing.assert_allclose(euler_zyx_from_R(euler_zyx(phi0)), phi0, atol=1e-12)


def test_rotation_about_y_for_theta():
    R = euler_zyx(np.array([0.0, 0.3, 0.0]))
    np.testing.assert_allclose(R, exp_so3(np.array([0, 0.3, 0])), atol=1e-15)
