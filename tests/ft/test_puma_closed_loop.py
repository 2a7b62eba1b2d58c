"""The full Puma 560 closed loop (decoupling, finite-time convergence, force tracking,
no chattering, the linear reduction), the compiled law against the controller object.

The studies run on the engine (the compiled FT-HIC law in the spatial loop). The checks of
the continuous-time properties use the accurate mode of the oracle loop
(``tests/ft/oracle_plant.py``): RK4 with the controller evaluated at every stage, exact
model, frictionless plant, no saturation (App. B.1). The engine's step is first order with a
zero-order-hold controller, so floors of 1e-11 belong to the RK4 oracle; on the engine the
finite-time floor is the ZOH residual (``test_n7_zoh_residual_shrinks_with_sampling_time``).
"""

import dataclasses

import numpy as np
import pytest

from nsmb.control.ft_impedance import ImpedanceGains
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, build, run
from tests.ft.oracle_plant import simulate_arm
from tests.ft.oracle_taskspace import simulate_taskspace


def rk4(h: float = 1e-4, every: int = 1, **kw):
    """The oracle's accurate mode (RK4, continuous-time controller) on a study's setting."""
    cfg = FTImpedanceConfig(h=h, **kw)
    plant, wall, ctrl, q0 = build(cfg)
    return simulate_arm(plant, wall, ctrl, q0, t_final=cfg.duration, h=h, scheme="rk4",
                        every=every)


@pytest.mark.parametrize("kw", [
    dict(study="setpoint", controller="finite-time"),
    dict(study="setpoint", controller="linear", h=2e-4),
    dict(study="tracking", controller="linear", uncertainty=0.5, seed=3),
])
def test_compiled_law_equals_the_controller_object_on_the_engine(kw):
    """The compiled law in the engine's loop (``loop=engine``) and the controller object
    through the engine's Python hook (``loop=spatial``) on the same step: one discrete system.

    They differ only in the order of floating-point operations, so each signal may differ by
    round-off carried through the loop: 1e-11 of the signal's scale, at least 1e-11 absolute
    (O(1) signals, and ξ, ξ̃, which at the nominal set-point are ~1e-12 differences of O(1)
    terms). The tracking case has the 50 % model error, saturation and the set-valued joint
    friction rows (both runs take the same prox iterations). Measured worst: u_task 6.4e-13
    on 634, τ 8.8e-13 on 876 N·m, ξ 4.0e-12; q, u, q_de 1–3 ulps. The FT law is compared at
    round-off where its errors are away from 0 (study 1's approach and contact transition):
    at ``e = 0`` its ``sig(e)^α`` has an unbounded slope ``α |e|^(α−1)`` and turns round-off
    into ``|δ|^α`` (the next test)."""
    cfg = FTImpedanceConfig(t_final=0.25, **kw)
    a = run(dataclasses.replace(cfg, loop="spatial"))
    b = run(cfg)
    assert a.meta["law"] == "python" and b.meta["law"] == "compiled"
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_allclose(a.meta["q_steps"], b.meta["q_steps"], rtol=0, atol=1e-11)
    for key in ("q", "u", "F_e", "r_e", "q_e", "q_de", "f_n", "r_d", "f_d", "q_d", "u_task",
                "xi_vec", "xi_tilde"):
        x = getattr(a, key)
        scale = max(1.0, float(np.max(np.abs(x))))
        np.testing.assert_allclose(x, getattr(b, key), rtol=0, atol=1e-11 * scale, err_msg=key)
    np.testing.assert_allclose(a.tau, b.tau, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(a.saturated, b.saturated)
    assert a.guard_count == b.guard_count == 0
    if cfg.study == "setpoint":
        assert b.f_n.min() < -50  # the contact transition is in the window


def test_compiled_law_equals_the_controller_object_through_the_ft_law_at_zero_error():
    """Study 2 starts with ``q_e = q_d``: ``ε_de`` is 0 up to round-off ``δ`` (~1e-16),
    where the FT law's ``2 K_φ sig(ε_de)^α1 / M_φ`` is Hölder, not Lipschitz:
    ``|sig(a)^α − sig(b)^α| ≤ 2^(1−α) |a − b|^α``. A round-off difference ``|δ| ≤ 3e-17``
    between the two runs can then move ``u_φ`` by ``2 · 50 · 2^0.6 · |δ|^0.4 ≈ 4e-5``
    rad/s² (measured: 2.3e-6 m/s² in ``u_task`` at the first step), and the joint
    velocities by ``h ‖M⁻¹M̂‖ ‖𝕁⁻¹‖`` times that, ≤ 5e-4 · 1.5 · 5 · 4e-5 = 1.5e-7 rad/s per
    step. The two runs stay within that bound over 500 steps with the set-valued friction
    (measured |Δu| 1.7e-9 rad/s, |Δq| 1.7e-12 rad): the compiled law is the controller
    object's twin through its non-Lipschitz terms too."""
    cfg = FTImpedanceConfig(t_final=0.25, study="tracking", controller="finite-time",
                            uncertainty=0.5, seed=3)
    a = run(dataclasses.replace(cfg, loop="spatial"))
    b = run(cfg)
    assert b.meta["joint_coulomb"] and a.friction_unconverged == b.friction_unconverged == 0
    assert np.abs(b.q_de[0, 1:]).max() < 1e-15  # the start: ε_de = 0 to round-off
    np.testing.assert_allclose(a.meta["u_steps"], b.meta["u_steps"], rtol=0, atol=1.5e-7)
    np.testing.assert_allclose(a.meta["q_steps"], b.meta["q_steps"], rtol=0,
                               atol=500 * 5e-4 * 1.5e-7)
    np.testing.assert_array_equal(a.saturated, b.saturated)


@pytest.fixture(scope="module")
def nominal():
    """Study 1 / App. B.1 on the Puma, accurate mode, both controllers."""
    return {ctl: rk4(controller=ctl, t_final=1.3, every=2) for ctl in ("finite-time", "linear")}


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
        res = rk4(h=h, t_final=0.4)
        assert (res.f_n < 0).any() and (res.f_n == 0).any()  # contact transitions included
        jumps.append(np.abs(np.diff(res.tau, axis=0)).max())
    # a continuous torque that is Hölder with exponent >= alpha1 = 0.4 (the least exponent of
    # the law) shrinks its per-step jump by >= 2^0.4 per halving; a discontinuity would not
    assert jumps[0] / jumps[1] > 2**0.4 and jumps[1] / jumps[2] > 2**0.4


def test_n7_zoh_residual_shrinks_with_sampling_time():
    """ZOH at T_s on the engine: FT leaves a small residual oscillation that shrinks with
    T_s."""
    res = {}
    for Ts in (5e-4, 2.5e-4):
        r = run(FTImpedanceConfig(h=Ts, t_final=2.0))
        k = np.searchsorted(r.t, 1.5)
        res[Ts] = np.abs(r.r_d[k:, 1:] - r.r_e[k:, 1:]).max()
    assert 1e-9 < res[5e-4] < 5e-8  # spec [D]: about 7e-9 m at 0.5 ms
    assert res[2.5e-4] < 0.5 * res[5e-4]


@pytest.mark.parametrize("k_e,a4", [(1e4, 0.58), (1e5, 0.62)])
def test_n4_force_tracking_unknown_wall_on_the_arm(k_e, a4):
    res = rk4(t_final=1.3, k_e=k_e, a4=a4, every=5)
    k = np.searchsorted(res.t, 1.2)
    assert np.abs(res.f_d[k:] - res.f_n[k:]).max() < 1e-6  # the RK4 floor at h = 1e-4
    # steady penetration f_d / k_e
    y = res.r_e[-1, 0] - 0.6  # p_y
    assert y + a4 == pytest.approx(-10.0 / k_e, rel=1e-6)
