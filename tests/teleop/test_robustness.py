"""Check 8: β(ω) of (4.45), asymptotes (4.46)/(4.47), margins min β/|l_a|."""

import numpy as np
import pytest

from nsmb.teleop.cases import (
    SLAVE_IDENTIFIED,
    SLAVE_NOMINAL_50,
    TABLE41_NOMINAL,
    TABLE41_REAL,
)
from nsmb.teleop.design import a0_polynomial, sinusoid_phi
from nsmb.teleop.robustness import (
    additive_uncertainty,
    beta,
    default_grid,
    encirclements,
    nyquist_figure,
    nyquist_loop,
    q_e,
    robustness_figure,
    robustness_margin,
)

GRID = default_grid(1e-4, 1e3, 2000)


def _sec44(eps, n, T0, A0):
    return dict(plant=TABLE41_REAL, nominal=TABLE41_NOMINAL, eps=eps, Td=1.0, L=1.25,
                n=n, T0=T0, A0=A0)


def _sec452(eps, n, T0, Td=0.25, L=0.3125):
    return dict(plant=SLAVE_IDENTIFIED, nominal=SLAVE_NOMINAL_50, eps=eps, Td=Td, L=L,
                n=n, T0=T0, A0=[1.0])


MARGINS = [
    # (case, expected ratio, expected arg-min or None)
    (_sec44(0.25, 3, 2.0, [8.5, 1.0]), 2.39, 0.47),  # Fig. 4.8 setting
    (_sec44(0.25, 5, 3.0, list(a0_polynomial("diophantine", n=5, T0=3.0, L=1.25,
                                             phi=sinusoid_phi([0.1, 0.25])))), 2.21, 0.48),
    (_sec452(0.045, 3, 2.0), 3.10, 13.5),  # Fig. 4.13
    (_sec452(0.0165, 2, 0.65, Td=0.2, L=0.25), 1.49, 21.3),  # Table 4.2
    (_sec44(0.1, 3, 1.0, [3 * 1.0 + 2.5, 1.0]), 0.77, None),  # Fig. 4.10 n = 3
    (_sec44(0.1, 6, 1.0, [6 * 1.0 + 2.5, 1.0]), 1.00, None),
    (_sec44(0.1, 9, 1.0, [9 * 1.0 + 2.5, 1.0]), 0.96, None),
    (_sec44(0.1, 3, 5.0, [3 * 5.0 + 2.5, 1.0]), 1.22, None),  # Fig. 4.11 T0 = 5
    (_sec44(0.1, 3, 10.0, [3 * 10.0 + 2.5, 1.0]), 1.22, None),
    (_sec452(0.03, 3, 0.15), 1.90, None),  # Figs. 4.14/4.15
    (_sec452(0.03, 8, 0.15), 2.12, None),
    (_sec452(0.03, 15, 0.15), 2.11, None),
    (_sec452(0.03, 3, 5.0), 2.11, None),
    (_sec452(0.03, 3, 10.0), 2.11, None),
]


@pytest.mark.parametrize("case, ratio, w_min", MARGINS)
def test_margin_regression(case, ratio, w_min):
    """Regression values of this implementation (3 significant digits; the thesis gives
    only plots)."""
    m = robustness_margin(GRID, **case)
    assert m.ratio == pytest.approx(ratio, abs=0.006)
    if w_min is not None:
        assert m.omega == pytest.approx(w_min, rel=0.02)
    assert m.holds == (m.ratio > 1.0)


def test_beta_equals_one_over_Qe():
    """β (4.45) = 1/|Q_e| with Q_e the IMC gain from ℰ to V."""
    w = np.logspace(-3, 3, 200)
    A0 = [8.5, 1.0]
    assert np.allclose(beta(w, 0.25, 1.25, 3, 2.0, A0), 1 / np.abs(q_e(w, 0.25, 1.25, 3, 2.0, A0)),
                       rtol=1e-12)


@pytest.mark.parametrize("eps, T0", [(0.1, 1.0), (0.0165, 0.65), (0.03, 2.0)])
def test_beta_asymptote_4_46(eps, T0):
    """(4.46): deg C = deg A (n = 2, A0 = 1) → β(10⁶) = T0²/ε² within 1 %."""
    assert beta(np.array([1e6]), eps, 0.3, 2, T0, [1.0])[0] == pytest.approx(T0**2 / eps**2,
                                                                            rel=0.01)


def test_beta_grows_when_deg_C_exceeds_deg_A_4_47():
    b = beta(np.array([1e4, 1e5, 1e6]), 0.1, 1.0, 3, 1.0, [1.0])
    assert b[1] > 5 * b[0] and b[2] > 5 * b[1]


def test_ripple_period_of_la():
    """|l_a| ripples with period 2π/(2|T_d − L|) in ω (12.6 rad/s for Sec. 4.4)."""
    w = np.linspace(100, 400, 60001)
    la = np.abs(additive_uncertainty(w, TABLE41_REAL, TABLE41_NOMINAL, 0.25, 1.0, 1.25))
    peaks = w[1:-1][(la[1:-1] > la[:-2]) & (la[1:-1] > la[2:])]
    assert np.median(np.diff(peaks)) == pytest.approx(2 * np.pi / 0.5, rel=0.01)


def test_la_vanishes_for_exact_model():
    w = np.logspace(-2, 2, 50)
    la = additive_uncertainty(w, TABLE41_NOMINAL, TABLE41_NOMINAL, 0.25, 1.25, 1.25)
    assert np.max(np.abs(la)) < 1e-13


def test_nyquist_stable_although_sufficient_condition_fails():
    """(n, T0) = (3, 1), ε = 0.1: (4.41) fails near 2.3 rad/s, yet Λ = −Q_e l_a does not encircle
    −1, so the loop is stable."""
    case = _sec44(0.1, 3, 1.0, [5.5, 1.0])
    m = robustness_margin(GRID, **case)
    assert not m.holds and m.omega == pytest.approx(2.3, rel=0.05)
    w = np.linspace(1e-6, 200.0, 400001)
    lam = nyquist_loop(w, **case)
    assert np.max(np.abs(lam)) > 1.0
    assert encirclements(lam) == 0
    # the time response is stable but slowly decaying
    from nsmb.teleop.simulate import TeleopConfig, simulate_teleop

    cfg = TeleopConfig(TABLE41_REAL, TABLE41_REAL, TABLE41_NOMINAL, TABLE41_NOMINAL, eps=0.1,
                       T1=1.0, T2=1.0, L=1.25, A0=(5.5, 1.0), n=3, T0=1.0)
    r = simulate_teleop(cfg, np.ones(350001))
    e = np.abs(r.slave_error())
    early, late = e[r.window(100, 150)].max(), e[r.window(300, 350)].max()
    assert 1e-6 < late < early / 100


def test_nyquist_detects_instability():
    """A loop that the time simulation shows diverging (Smith predictor with L ≫ T_d and a fast
    design) encircles −1."""
    from nsmb.teleop.simulate import TeleopConfig, simulate_teleop

    case = dict(plant=TABLE41_REAL, nominal=TABLE41_NOMINAL, eps=0.02, Td=0.1, L=0.6,
                n=2, T0=0.05, A0=[1.0])
    w = np.linspace(1e-6, 400.0, 800001)
    lam = nyquist_loop(w, **case)
    enc = encirclements(lam)
    cfg = TeleopConfig(TABLE41_REAL, TABLE41_REAL, TABLE41_NOMINAL, TABLE41_NOMINAL,
                       eps=0.02, T1=0.1, T2=0.1, L=0.6, A0=(1.0,), n=2, T0=0.05)
    r = simulate_teleop(cfg, np.ones(20001))
    diverged = not np.all(np.isfinite(r.qs)) or np.max(np.abs(r.qs[-2000:])) > 10
    assert diverged
    assert enc != 0


def test_figures_are_figures():
    w = np.logspace(-2, 2, 300)
    case = _sec44(0.1, 3, 1.0, [5.5, 1.0])
    la = additive_uncertainty(w, TABLE41_REAL, TABLE41_NOMINAL, 0.1, 1.0, 1.25)
    fig = robustness_figure(w, la, {"n=3": beta(w, 0.1, 1.25, 3, 1.0, [5.5, 1.0])})
    assert len(fig.axes) == 1 and len(fig.axes[0].lines) == 2
    fig2 = nyquist_figure(nyquist_loop(w, **case))
    assert len(fig2.axes[0].lines) == 4


def test_bad_grid():
    with pytest.raises(ValueError, match="w_min"):
        default_grid(0.0, 1.0)
