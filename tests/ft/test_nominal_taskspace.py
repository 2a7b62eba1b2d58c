"""N checks on the decoupled nominal closed loop (decoupling, finite-time vs exponential
convergence, force tracking, the Lyapunov monitor, the linear reduction), study 1 / App. B.1.

The loop integrated here is (2.46) ``v̇ = u`` with the compiled FT-HIC law and the compliant
wall fed back as a measured force (the oracle ``tests/ft/oracle_taskspace.py``); the
full-Puma run is checked against it in ``test_puma_closed_loop.py``.
"""

import numpy as np
import pytest

from nsmb.control.ft_impedance import ImpedanceGains
from tests.ft.oracle_taskspace import simulate_taskspace

FT = ImpedanceGains.finite_time()
# the reference settling and contact table of this decoupled loop was derived for the normal
# row m r_dd = b sig(-r_dot)^a2 - k_f (e_f + sig(e_f)^a1), i.e. 2 K_f e_f at a1 = 1 (the (2.56)
# reading, not the (2.47) default of the linear baseline)
LIN = ImpedanceGains.linear(force_term="double")


@pytest.fixture(scope="module")
def runs():
    return {name: simulate_taskspace(g, t_final=2.2, h=1e-5, every=10)
            for name, g in (("ft", FT), ("lin", LIN))}


def test_n2_finite_time_vs_exponential(runs):
    ft, lin = runs["ft"], runs["lin"]
    # settling times of this decoupled model (RK4, h = 1e-5; not thesis data): FT
    assert ft.time_below(ft.e_f, 1e-6) == pytest.approx(0.337, abs=2e-3)
    assert ft.time_below(ft.e_t, 1e-9) == pytest.approx(0.266, abs=2e-3)
    assert ft.time_below(ft.q_de[:, 1:], 1e-9) == pytest.approx(0.893, abs=2e-3)
    t_check = 1.2 * 0.893
    k = np.searchsorted(ft.t, t_check)
    # FT: at the numerical floor from 1.2x the settling time on
    assert np.abs(ft.e_t[k:]).max() < 1e-8
    assert np.abs(ft.q_de[k:, 1:]).max() < 1e-8
    assert np.abs(ft.e_f[k:]).max() < 1e-8
    assert np.abs(ft.e_t[k:]).max() < 1e-13  # floor ~1e-15 m
    # linear: still >= 1e-6 away at that time and decaying exponentially
    assert np.abs(lin.e_t[k]).max() >= 1e-6
    assert np.abs(lin.q_de[k, 1:]).max() >= 1e-6
    assert abs(lin.e_f[k]) >= 1e-6
    # exponential: log|eps| decreases linearly (constant ratio over equal intervals)
    e = np.abs(lin.q_de[:, 1:]).max(axis=1)
    i1, i2, i3 = (np.searchsorted(lin.t, s) for s in (1.0, 1.5, 2.0))
    r1, r2 = np.log(e[i1] / e[i2]), np.log(e[i2] / e[i3])
    assert r1 == pytest.approx(r2, rel=0.1)
    assert 0 < r1 < 10  # nowhere near a finite-time collapse


def test_n2_contact_transition_table(runs):
    ft, lin = runs["ft"], runs["lin"]
    table = ((ft, 0.163, 0.416, -127.0, 4), (lin, 0.092, 0.841, -191.6, 15))
    for res, t_c, v_c, peak, n_on in table:
        on = res.contact_onsets()
        assert on[0] == pytest.approx(t_c, abs=1e-3)
        assert -res.r_dot[np.searchsorted(res.t, on[0]), 0] == pytest.approx(v_c, abs=3e-3)
        assert res.f_n.min() == pytest.approx(peak, rel=5e-3)
        assert len(on) == n_on  # finitely many impacts: no Zeno on the compliant wall
    # FT: lower peak force and shorter transition (U4 holds nominally too)
    assert ft.f_n.min() > lin.f_n.min()
    assert ft.contact_onsets().size < lin.contact_onsets().size


def test_n5_quaternion_to_identity(runs):
    for res in runs.values():
        assert res.q_de[0, 0] == pytest.approx(0.16940, abs=1e-5)
        assert res.q_de[:, 0].min() == pytest.approx(0.16940, abs=1e-5)  # guard never triggers
        assert res.guard_steps == 0
    ft = runs["ft"]
    assert ft.q_de[-1, 0] == pytest.approx(1.0, abs=1e-12)
    assert np.abs(ft.q_de[-1, 1:]).max() < 1e-13


def _lyapunov(res, gains, k_e=1e5, f_d=-10.0, phi0=0.0):
    """V of (2.62)/(A.1) with K_e = k_f k_e ((2.60) drops k_f), in the contact phase."""
    a1 = gains.alpha1
    e_n = (phi0 + f_d / k_e) - res.r[:, 0]
    de = -res.r_dot
    et = res.e_t
    eps = res.q_de[:, 1:]
    eta = res.q_de[:, 0]
    # eps_dot = -1/2 E^T omega_e (omega_d = 0), E^T w = eta w + eps x w
    w = res.omega_e
    eps_dot = -0.5 * (eta[:, None] * w + np.cross(eps, w))
    p = a1 + 1
    V = (0.5 * (de**2).sum(1)
         + k_e**a1 / p * np.abs(e_n) ** p + 0.5 * k_e * e_n**2
         + 100.0 / p * (np.abs(et) ** p).sum(1)
         + 0.5 * (eps_dot**2).sum(1) + 50.0 / p * (np.abs(eps) ** p).sum(1))
    return V


@pytest.mark.parametrize("name", ["ft", "lin"])
def test_n6_lyapunov_nonincreasing_in_contact(runs, name):
    res = runs[name]
    g = FT if name == "ft" else LIN
    last_sep = res.t[np.flatnonzero(res.f_n >= 0.0)[-1]]
    k = np.searchsorted(res.t, last_sep) + 2
    V = _lyapunov(res, g)[k:]
    assert V[0] > 1e-3
    assert np.diff(V).max() <= 1e-9 * V[0]
    assert V[-1] < 1e-3 * V[0]


def _settle(gains, c, tol_rel=1e-9, t_final=1.2):
    """Tangential/rotational set-point from rest, in contact equilibrium (homogeneous loops)."""
    res = simulate_taskspace(gains, r0=(-1e-4, 0.20 - 0.03 * c, 0.044), r_d=(0.0, 0.20, 0.044),
                             q_e0=(1.0, 0.0, 0.0, 0.0), q_d=(1.0, 0.0, 0.0, 0.0),
                             t_final=t_final, h=1e-5, every=1)
    assert np.abs(res.e_f).max() < 1e-9  # the normal loop stays at rest: decoupled
    return res.time_below(res.e_t, tol_rel * 0.03 * c)


def test_n3_homogeneity_scaling():
    t1, t2, t3 = (_settle(FT, c) for c in (1, 2, 4))
    assert (t1, t2, t3) == pytest.approx((0.268, 0.330, 0.406), abs=3e-3)
    lam = 2 ** ((1 - 0.4) / 2)
    assert t2 / t1 == pytest.approx(lam, rel=2e-3)
    assert t3 / t2 == pytest.approx(lam, rel=2e-3)
    # linear: time to a fixed tolerance grows by a constant increment per doubling (~ln c)
    l1, l2, l3 = (_settle(LIN, c, tol_rel=1e-6 / (0.03 * c), t_final=3.0) for c in (1, 2, 4))
    assert l2 - l1 == pytest.approx(l3 - l2, rel=0.15)
    # e(t) = e0 (1 + w t) exp(-w t), w = 10 rad/s: each doubling costs about ln(2)/w
    assert l2 - l1 == pytest.approx(np.log(2) / 10.0, rel=0.15)


@pytest.mark.parametrize("k_e", [1e3, 1e4, 1e5])
@pytest.mark.parametrize("a4", [0.58, 0.6, 0.62])
def test_n4_force_tracking_unknown_wall(k_e, a4):
    """Same controller, wall stiffness and position unknown: f -> f_d exactly, in finite time."""
    phi0 = 0.6 - a4  # the controller's normal coordinate is p_y + 0.6 whatever the wall is
    res = simulate_taskspace(FT, r0=(phi0 + 0.05, 0.17, 0.014), k_e=k_e, phi0=phi0,
                             t_final=1.6, h=2e-5, every=5)
    k = np.searchsorted(res.t, 1.3)
    assert np.abs(res.e_f[k:]).max() < 1e-8
    np.testing.assert_allclose(res.r[-1, 0] - phi0, -10.0 / k_e, rtol=1e-8)
    assert 1 <= res.contact_onsets().size <= 10


@pytest.mark.parametrize("gains,v_term", [(FT, 0.440), (LIN, 1.000)])
def test_n4_terminal_approach_speed(gains, v_term):
    """Free motion with k_d,n = 0: b sig(v)^α2 = k_f (e_f + sig(e_f)^α1), e_f = 10 N (the plus
    sign of (2.56) with f_r = 0; (2.61) prints a minus)."""
    res = simulate_taskspace(gains, r0=(1.5, 0.17, 0.014), t_final=1.2, h=1e-4, every=10)
    assert np.all(res.f_n == 0.0)  # still in free space
    v_exact = ((10.0 + 10.0 ** gains.alpha1) / 20.0) ** (1.0 / gains.alpha2)
    assert v_exact == pytest.approx(v_term, abs=1e-3)
    assert -res.r_dot[-1, 0] == pytest.approx(v_exact, rel=1e-6)
