"""The full Puma 560 closed loop (decoupling, finite-time convergence, force tracking,
no chattering, the linear reduction) and the two loop implementations.

Nominal runs use the accurate mode: RK4 with the controller evaluated at every stage
(a continuous-time controller), exact model, frictionless plant, no saturation (App. B.1).
"""

import numpy as np
import pytest

from nsmb.control.ft_impedance import ImpedanceGains
from nsmb.studies.ft_impedance.compiled import simulate_arm_compiled
from nsmb.studies.ft_impedance.plant import simulate_arm
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, build, run
from nsmb.studies.ft_impedance.taskspace import simulate_taskspace


@pytest.mark.parametrize("kw", [
    dict(study="setpoint", controller="finite-time"),
    dict(study="tracking", controller="linear", uncertainty=0.5, seed=3),
    dict(study="setpoint", controller="finite-time", scheme="rk4", h=2e-4),
])
def test_python_and_compiled_loops_agree(kw):
    """The controller-interface loop and the numba loop are the same discrete system.

    They differ only in the order of floating-point operations, so each signal may differ by
    round-off carried through the loop: 1e-11 of the signal's scale, at least 1e-11 absolute
    (O(1) signals, and ξ, ξ̃, which at the nominal set-point are ~1e-12 differences of O(1)
    terms). Measured worst: F_e, f_n 1.1e-11 on 127 N (395 ulps), u_task 1.2e-11 on 634,
    τ 7.1e-11 on 816 N·m; ξ 3.5e-12; q, r_e 1–4 ulps."""
    cfg = FTImpedanceConfig(t_final=0.25, **kw)
    a = simulate_arm(*build(cfg)[:3], build(cfg)[3], t_final=cfg.duration, h=cfg.h,
                     scheme=cfg.scheme)
    b = simulate_arm_compiled(*build(cfg)[:3], build(cfg)[3], t_final=cfg.duration, h=cfg.h,
                              scheme=cfg.scheme)
    for key in ("q", "u", "F_e", "r_e", "q_e", "q_de", "f_n", "r_d", "f_d", "q_d", "u_task",
                "xi_vec", "xi_tilde"):
        x = getattr(a, key)
        scale = max(1.0, float(np.max(np.abs(x))))
        np.testing.assert_allclose(x, getattr(b, key), rtol=0, atol=1e-11 * scale, err_msg=key)
    np.testing.assert_allclose(a.tau, b.tau, rtol=1e-12, atol=1e-9)
    assert a.guard_count == b.guard_count == 0


@pytest.fixture(scope="module")
def nominal():
    """Study 1 / App. B.1 on the Puma, accurate mode, both controllers."""
    out = {}
    for ctl in ("finite-time", "linear"):
        cfg = FTImpedanceConfig(controller=ctl, scheme="rk4", h=1e-4, t_final=1.3, every=2)
        out[ctl] = run(cfg)
    return out


def test_n1_exact_decoupling_and_decoupled_model(nominal):
    """Ξ = v̇ − u vanishes, and the arm follows the decoupled model of N1."""
    for ctl, res in nominal.items():
        assert np.nanmax(res.xi) < 1e-8
        g = ImpedanceGains.finite_time() if ctl == "finite-time" else ImpedanceGains.linear()
        ts = simulate_taskspace(g, t_final=1.3, h=1e-5, every=20)
        # the same time grid (every 2e-4 s); the arm's RK4 step is 1e-4 s, the reference's
        # 1e-5 s, and RK4 loses order at the wall's kink: agreement to ~1e-6 m is the
        # integrator's, not the model's (the law is identical; see the loop-twin test)
        np.testing.assert_allclose(ts.t, res.t, atol=1e-12)
        np.testing.assert_allclose(res.r_e[:, 0], ts.r[:, 0], atol=2e-6)
        np.testing.assert_allclose(res.r_e[:, 1:], ts.r[:, 1:], atol=2e-6)
        np.testing.assert_allclose(res.q_de, ts.q_de, atol=2e-6)
        assert res.f_n.min() == pytest.approx(ts.f_n.min(), rel=2e-3)
        np.testing.assert_allclose(_onsets(res), ts.contact_onsets(), atol=5e-4)


def _onsets(res):
    c = res.f_n < 0
    return res.t[np.flatnonzero(c[1:] & ~c[:-1]) + 1]


def test_n2_n5_finite_time_on_the_arm(nominal):
    """From 1.2x the settling time on, FT sits at the integrator's floor, linear is >= 1e-6 away.

    The floor of RK4 on the non-Lipschitz law scales like h^3.3 (2.9e-7 N, 2.9e-12 m at
    h = 1e-4; 2.8e-9 N at 2.5e-5) and is the same on the arm and on the decoupled model at
    equal h; the 1e-8 criterion at h = 1e-5 is checked on the decoupled model.
    """
    ft, lin = nominal["finite-time"], nominal["linear"]
    k = np.searchsorted(ft.t, 1.2 * 0.893)
    e_t = lambda r: np.abs(r.r_d[:, 1:] - r.r_e[:, 1:]).max(axis=1)  # noqa: E731
    assert e_t(ft)[k:].max() < 1e-11
    assert np.abs(ft.q_de[k:, 1:]).max() < 1e-11
    assert np.abs(ft.f_d[k:] - ft.f_n[k:]).max() < 1e-6
    ts = simulate_taskspace(ImpedanceGains.finite_time(), t_final=1.3, h=1e-4, every=2)
    floor_ts = np.abs(ts.e_f[k:]).max()
    assert np.abs(ft.f_d[k:] - ft.f_n[k:]).max() == pytest.approx(floor_ts, rel=0.3)
    assert e_t(lin)[k] >= 1e-6
    assert np.abs(lin.q_de[k, 1:]).max() >= 1e-6
    assert abs(lin.f_d[k] - lin.f_n[k]) >= 1e-6
    # eta_de -> +1 on a continuous branch, q_e -> q_d with the same sign
    assert ft.q_de[-1, 0] == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(ft.q_e[-1], ft.q_d[-1], atol=1e-8)
    assert np.abs(np.diff(ft.q_e, axis=0)).max() < 0.05
    assert ft.guard_count == 0 and lin.guard_count == 0
    # the study-1 IK branch (this project's choice) stays away from singularities on the nominal
    # path (N5)
    from nsmb.robots import puma560
    from nsmb.robots.dynamics import jacobian

    ch = puma560(friction=False)
    for r in (ft, lin):
        smin = min(np.linalg.svd(jacobian(ch, q))[1].min() for q in r.q[::25])
        assert smin >= 0.2


def test_n8_linear_loop_is_the_analytic_critically_damped_one(nominal):
    """α = 1: tangential e = e0 (1 + 10 t) e^{−10 t}; rotation ε = ε0 (1 + √50 t) e^{−√50 t}."""
    lin = nominal["linear"]
    t = lin.t
    e0 = np.array([0.03, 0.03])
    e_ana = e0[None, :] * ((1 + 10 * t) * np.exp(-10 * t))[:, None]
    np.testing.assert_allclose(lin.r_d[:, 1:] - lin.r_e[:, 1:], e_ana, atol=1e-9)
    w = np.sqrt(50.0)
    eps0 = lin.q_de[0, 1:]
    eps_ana = eps0[None, :] * ((1 + w * t) * np.exp(-w * t))[:, None]
    np.testing.assert_allclose(lin.q_de[:, 1:], eps_ana, atol=1e-9)


def test_n7_torque_continuous_no_chattering():
    """Continuous-time controller: max |τ_{k+1} − τ_k| → 0 as h → 0, through contact onsets."""
    jumps = []
    for h in (2e-4, 1e-4, 5e-5):
        res = run(FTImpedanceConfig(scheme="rk4", h=h, t_final=0.4))
        assert (res.f_n < 0).any() and (res.f_n == 0).any()  # contact transitions included
        jumps.append(np.abs(np.diff(res.tau, axis=0)).max())
    # a continuous torque that is Hölder with exponent >= alpha1 = 0.4 (the least exponent of
    # the law) shrinks its per-step jump by >= 2^0.4 per halving; a discontinuity would not
    assert jumps[0] / jumps[1] > 2**0.4 and jumps[1] / jumps[2] > 2**0.4


def test_n7_zoh_residual_shrinks_with_sampling_time():
    """ZOH at T_s: FT leaves a small residual oscillation that shrinks with T_s."""
    res = {}
    for Ts in (5e-4, 2.5e-4):
        r = run(FTImpedanceConfig(h=Ts, t_final=2.0))
        k = np.searchsorted(r.t, 1.5)
        res[Ts] = np.abs(r.r_d[k:, 1:] - r.r_e[k:, 1:]).max()
    assert 1e-9 < res[5e-4] < 5e-8  # spec [D]: about 7e-9 m at 0.5 ms
    assert res[2.5e-4] < 0.5 * res[5e-4]


@pytest.mark.parametrize("k_e,a4", [(1e4, 0.58), (1e5, 0.62)])
def test_n4_force_tracking_unknown_wall_on_the_arm(k_e, a4):
    res = run(FTImpedanceConfig(scheme="rk4", h=1e-4, t_final=1.3, k_e=k_e, a4=a4, every=5))
    k = np.searchsorted(res.t, 1.2)
    assert np.abs(res.f_d[k:] - res.f_n[k:]).max() < 1e-6  # the RK4 floor at h = 1e-4
    # steady penetration f_d / k_e
    y = res.r_e[-1, 0] - 0.6  # p_y
    assert y + a4 == pytest.approx(-10.0 / k_e, rel=1e-6)
