"""(3.133)–(3.135) with hand-checked values, B6 tuning, B7 Lemma 3.5 diagnostics, bad gains."""

import numpy as np
import pytest

from nsmb.control.cascade_tuning import ee_inertia, impedance_gains, lemma35
from nsmb.control.cooperative import CascadeController, CascadeGains
from nsmb.studies.fixed_grasp.setup import CHI_O0, R_O0, initial_joints
from nsmb.studies.fixed_grasp.task import FixedGraspTask


def test_impedance_gains_hand_checked():
    # D = [[4, 2], [2, 2]] ⊕ I4: Q = chol(D) = [[2, 0], [1, 1]] ⊕ I4
    D = np.eye(6)
    D[:2, :2] = [[4.0, 2.0], [2.0, 2.0]]
    S0 = np.diag([100.0, 25.0, 1, 1, 1, 1])
    B0 = np.diag([1.0, 0.5, 1, 1, 1, 1])
    G = impedance_gains(D, S0, B0)
    np.testing.assert_allclose(G.Q[:2, :2], [[2, 0], [1, 1]], atol=1e-15)
    # S = Q S0 Qᵀ = [[400, 200], [200, 100 + 25]]
    np.testing.assert_allclose(G.S[:2, :2], [[400, 200], [200, 125]], atol=1e-12)
    # B = 2 Q B0 √S0 Qᵀ = 2 Q diag(10, 2.5) Qᵀ = [[80, 40], [40, 25]]
    np.testing.assert_allclose(G.B[:2, :2], [[80, 40], [40, 25]], atol=1e-12)
    np.testing.assert_allclose(G.S[2:, 2:], np.eye(4), atol=1e-15)
    np.testing.assert_allclose(G.B[2:, 2:], 2 * np.eye(4), atol=1e-15)


def test_B6_thesis_tuning_on_the_arm(arm_pair):
    q1, _ = initial_joints()
    ev = arm_pair[0].evaluate(q1, np.zeros(6))
    D = ee_inertia(ev.J, ev.M)
    G = impedance_gains(D, 100 * np.eye(6), np.eye(6))
    assert np.linalg.eigvalsh(D).min() > 0
    np.testing.assert_allclose(G.S, 100 * D, rtol=1e-12, atol=1e-12 * np.abs(D).max())
    np.testing.assert_allclose(G.B, 20 * D, rtol=1e-12, atol=1e-12 * np.abs(D).max())
    assert np.abs(D[:3, 3:]).max() > 1e-3  # coupling blocks "due to the structure of M_i"


def _controller(arm_pair, gains=None, grasp="tilted", **kw):
    task = FixedGraspTask()
    return CascadeController(
        arm_pair,
        initial_joints(grasp),
        CHI_O0,
        R_O0,
        task.commanded,
        task.squeeze,
        gains=gains,
        **kw,
    )


def test_B6_matrices_constant_and_thesis_values(arm_pair):
    c = _controller(arm_pair)
    S_before = c.imp[0].S.copy()
    np.testing.assert_allclose(np.diag(c.B_o_diff), 6.28, atol=5e-3)
    np.testing.assert_allclose(np.diag(c.S_o_diff), 98.70, atol=5e-3)
    np.testing.assert_allclose(c.Kp, 2500 * np.eye(6))
    np.testing.assert_allclose(c.Kv, 100 * np.eye(6))
    c.reset()
    np.testing.assert_array_equal(c.imp[0].S, S_before)


def test_B7_lemma35_rank_diagnostics(arm_pair):
    c = _controller(arm_pair)
    assert c.lemma35.rank_Gamma == 3 and c.lemma35.rank_Psi == 3
    assert 0.01 < c.lemma35.sv_Gamma[-1] < 0.1  # spec: σ_min(Γ) ≈ 0.03 with tilted hands
    cu = _controller(arm_pair, grasp="untilted")
    assert cu.lemma35.rank_Gamma == 2  # structural rank loss of the untilted grasp (Lemma 3.5)
    # Remark 3.6: S_ic = 0 ⇒ rank Γ = 2; S1 = S2 ⇒ Γ = ½ Λ(R p) S_1t (rank 2),
    # Ψ = 2(S_α − S_cᵀ S_t⁻¹ S_c)
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    S = A @ A.T + 6 * np.eye(6)
    R1r = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    p12 = rng.normal(size=3)
    Sd = S.copy()
    Sd[:3, 3:] = 0
    Sd[3:, :3] = 0
    assert lemma35(Sd, Sd + np.eye(6), R1r, p12).rank_Gamma == 2
    d = lemma35(S, S, R1r, p12)
    assert d.rank_Gamma == 2
    from nsmb.grasp.so3 import skew

    np.testing.assert_allclose(d.Gamma, 0.5 * skew(R1r @ p12) @ S[:3, :3], atol=1e-10)
    St, Sc, Sa = S[:3, :3], S[:3, 3:], S[3:, 3:]
    np.testing.assert_allclose(d.Psi, 2 * (Sa - Sc.T @ np.linalg.solve(St, Sc)), atol=1e-10)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("Kp", -1.0, "Kp"),
        ("Kv", np.diag([100, 100, 100, 100, 100, 0.0]), "Kv"),
        ("S0", np.ones((6, 6)) + np.eye(6), "S_i0"),  # SPD but not diagonal
        ("B0", np.diag([1, 1, 1, 1, 1, -1.0]), "B_i0"),
        ("D_o", 0.0, "D_o"),
        ("B_o_diff", -6.28, "B_o - Sigma B_env"),
        ("S_o_diff", np.diag([98.7] * 5 + [-1.0]), "S_o - Sigma S_env"),
        ("Kp", np.array([[1.0, 2.0], [2.0, 1.0]]), "Kp"),
    ],
)
def test_bad_gains_raise(arm_pair, field, value, match):
    with pytest.raises(ValueError, match=match):
        _controller(arm_pair, gains=CascadeGains(**{field: value}))


def test_bad_gains_nonsymmetric_and_coupled(arm_pair):
    K = 2500 * np.eye(6)
    K[0, 1] = 1.0
    with pytest.raises(ValueError, match="symmetric"):
        _controller(arm_pair, gains=CascadeGains(Kp=K))
    K = 2500 * np.eye(6)
    K[0, 4] = K[4, 0] = 1.0
    with pytest.raises(ValueError, match="block diagonal"):
        _controller(arm_pair, gains=CascadeGains(Kp=K))
    with pytest.raises(ValueError, match="internal_force_sign"):
        _controller(arm_pair, internal_force_sign="minus")
