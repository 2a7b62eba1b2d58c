"""The FT-HIC law: Prop. 2.14 admissible ranges, the compiled kernel against its numpy twin,
the closed loops (2.55)/(2.57) it produces, and the linear reduction (α1 = α2 = 1)."""

import numpy as np
import pytest

from nsmb.control.ft_impedance import ImpedanceGains, task_law, task_law_reference
from nsmb.quaternion import E_mat, error_accel, error_rates, quat_normalize, sig


@pytest.mark.parametrize(
    "kw,name",
    [
        (dict(alpha1=0.0), "alpha1"),
        (dict(alpha1=1.2), "alpha1"),
        (dict(alpha1=float("nan")), "alpha1"),
        (dict(alpha1=0.4, alpha2=0.5), "alpha2"),
        (dict(m_t=0.0), "m_t"),
        (dict(b_n=-1.0), "b_n"),
        (dict(k_t=0.0), "k_t"),
        (dict(k_n=-1.0), "k_n"),
        (dict(k_f=(1.0, 0.0, 1.0)), "k_f"),
        (dict(M_phi=-1.0), "M_phi"),
        (dict(B_phi=(1.0, 1.0, 0.0)), "B_phi"),
        (dict(K_phi=0.0), "K_phi"),
        (dict(force_term="triple", alpha1=1.0), "force_term"),
        (dict(force_term="single", alpha1=0.4), "force_term"),
    ],
)
def test_gains_outside_prop_2_14_raise(kw, name):
    with pytest.raises(ValueError, match=name):
        ImpedanceGains(**kw)


def test_gains_defaults():
    g = ImpedanceGains.finite_time()
    assert g.alpha2 == pytest.approx(4 / 7, abs=1e-15)
    assert ImpedanceGains.linear().alpha2 == 1.0
    assert ImpedanceGains(k_n=0.0).packed[6] == 0.0  # k_d,n = 0 allowed (PSD K_d,r)


def _random_args(rng):
    q_de = quat_normalize(rng.normal(size=4))
    return dict(e_r=rng.normal(size=3) * 0.1, de_r=rng.normal(size=3), e_f=rng.normal(size=3) * 5,
                rdd_d=rng.normal(size=3), q_de=q_de, w_d=rng.normal(size=3),
                wd_d=rng.normal(size=3), w_e=rng.normal(size=3))


@pytest.mark.parametrize("gains", [ImpedanceGains.finite_time(), ImpedanceGains.linear(),
                                   ImpedanceGains(alpha1=0.8, k_f=(0.9, 0.35, 0.35), k_n=1100.0),
                                   ImpedanceGains.linear(force_term="double")])
def test_kernel_matches_numpy_twin(gains):
    rng = np.random.default_rng(3)
    out = np.zeros(6)
    for _ in range(200):
        a = _random_args(rng)
        guard = task_law(gains.packed, *a.values(), 0.05, out)
        ref, ref_guard = task_law_reference(gains, *a.values(), eta_min=0.05)
        np.testing.assert_allclose(out, ref, rtol=1e-11, atol=1e-11)
        assert bool(guard) == ref_guard


def test_law_gives_closed_loops_255_257():
    """Substituting u into the error kinematics gives (2.55) and (2.57) exactly."""
    rng = np.random.default_rng(11)
    g = ImpedanceGains.finite_time(k_n=3.0)
    a1, a2 = g.alpha1, g.alpha2
    out = np.zeros(6)
    M = np.array([1.0, 1.0, 1.0])
    for _ in range(100):
        a = _random_args(rng)
        if abs(a["q_de"][0]) < 0.05:
            continue
        task_law(g.packed, *a.values(), 0.05, out)
        # translational: e_r_ddot = r_d_ddot - u_r
        e_dd = a["rdd_d"] - out[:3]
        K = np.array([3.0, 100.0, 100.0])
        lhs = M * e_dd + 20.0 * sig(a["de_r"], a2) + K * sig(a["e_r"], a1)
        np.testing.assert_allclose(lhs, a["e_f"] + sig(a["e_f"], a1), rtol=1e-10, atol=1e-10)
        # rotational: (2.31) with omega_e_dot = u_phi -> (2.55)
        _, eps_dot = error_rates(a["q_de"], a["w_d"], a["w_e"])
        eps_dd = error_accel(a["q_de"], a["w_d"], a["wd_d"], a["w_e"], out[3:])
        lhs = eps_dd + 10 * np.sqrt(2) * sig(eps_dot, a2) + 50.0 * sig(a["q_de"][1:], a1)
        np.testing.assert_allclose(lhs, 0.0, atol=1e-9)


def test_sign_invariance_and_guard():
    """u_phi is unchanged by q_de -> -q_de (so the quaternion hemisphere does not
    matter to the law); the guard clamps eta in E^{-T} only."""
    rng = np.random.default_rng(5)
    g = ImpedanceGains.finite_time()
    o1, o2 = np.zeros(6), np.zeros(6)
    for _ in range(50):
        a = _random_args(rng)
        task_law(g.packed, *a.values(), 0.05, o1)
        b = dict(a, q_de=-a["q_de"])
        task_law(g.packed, *b.values(), 0.05, o2)
        if abs(a["q_de"][0]) >= 0.05:
            np.testing.assert_allclose(o1, o2, rtol=1e-10, atol=1e-10)
    a = _random_args(rng)
    a["q_de"] = quat_normalize([1e-3, 1.0, 0.5, -0.2])
    assert task_law(g.packed, *a.values(), 0.05, o1) == 1
    assert np.all(np.isfinite(o1))
    a["q_de"] = quat_normalize([0.0, 1.0, 0.5, -0.2])
    assert task_law(g.packed, *a.values(), 0.05, o1) == 1
    assert np.all(np.isfinite(o1))
    # E^T u_phi reproduces the bracket of (2.53) only when the guard is off
    assert np.linalg.norm(E_mat(0.0, a["q_de"][1:]).T @ o1[3:]) > 0


@pytest.mark.parametrize("force_term, n_f", [(None, 1.0), ("single", 1.0), ("double", 2.0)])
def test_alpha_one_is_linear_law(force_term, n_f):
    """N8: alpha = 1 gives u_r = r_dd + (B e_dot + K e - n_f K_f e_f)/M and the linear (2.55);
    n_f = 1 is (2.47), the default, n_f = 2 is (2.56) read at alpha = 1."""
    rng = np.random.default_rng(9)
    g = ImpedanceGains.linear(force_term=force_term)
    assert g.force_term == ("single" if n_f == 1.0 else "double")
    out = np.zeros(6)
    for _ in range(50):
        a = _random_args(rng)
        task_law(g.packed, *a.values(), 0.05, out)
        K = np.array([0.0, 100.0, 100.0])
        np.testing.assert_allclose(
            out[:3], a["rdd_d"] + 20 * a["de_r"] + K * a["e_r"] - n_f * a["e_f"], rtol=1e-12)
        if abs(a["q_de"][0]) < 0.05:
            continue
        _, eps_dot = error_rates(a["q_de"], a["w_d"], a["w_e"])
        eps_dd = error_accel(a["q_de"], a["w_d"], a["wd_d"], a["w_e"], out[3:])
        np.testing.assert_allclose(eps_dd + 10 * np.sqrt(2) * eps_dot + 50 * a["q_de"][1:], 0,
                                   atol=1e-9)
