"""Estimator design (4.25)–(4.38): check 6 (A0 of (4.51)), check 11 (filter numerics)."""

import numpy as np
import pytest
from scipy.signal import bilinear, sosfilt, zpk2tf

from nsmb.teleop.design import (
    a0_polynomial,
    c_polynomial,
    diophantine_b,
    estimator_filter,
    estimator_freqresp,
    estimator_zpk,
    sinusoid_phi,
)
from nsmb.teleop.filters import SosFilter, sos_freqresp, sos_poles

PHI = sinusoid_phi([0.1, 0.25])


def test_parabola_a0_4_34():
    """(4.34): A0 = (n T0 + 2L) s + 1 = 8.5 s + 1 for Fig. 4.8."""
    assert np.allclose(a0_polynomial("parabola", n=3, T0=2.0, L=1.25), [8.5, 1.0])
    assert np.allclose(a0_polynomial("ramp", n=3, T0=2.0, L=1.25), [1.0])


def test_diophantine_reproduces_4_51():
    """Check 6: A0 = 383.9619 s³ + 41.25375 s² + 16.12842 s + 0.2437711 (rel. 1e-6)."""
    A0 = a0_polynomial("diophantine", n=5, T0=3.0, L=1.25, phi=PHI, N=4)
    assert np.allclose(A0, [383.9619, 41.25375, 16.12842, 0.2437711], rtol=1e-6)
    B = diophantine_b(PHI, 5, 3.0, 1.25, 4)
    assert np.allclose(B, [-624.94, 932.76, -830.39, 1209.97], rtol=1e-5)
    # the equation itself: A0·Taylor + B Φ = C coefficient by coefficient
    taylor = np.array([(-2.5) ** k / np.prod(np.arange(1, k + 1)) for k in range(5)])[::-1]
    lhs = np.polyadd(np.polymul(A0, taylor), np.polymul(B, PHI))
    assert np.allclose(lhs, np.concatenate([np.zeros(8 - 6), c_polynomial(5, 3.0)]),
                       atol=1e-9 * np.max(np.abs(lhs)))


def test_diophantine_uses_nominal_L():
    """The design uses the nominal L: with 2Td = 2 instead of 2L = 2.5 the printed (4.51) is not
    obtained."""
    A0 = a0_polynomial("diophantine", n=5, T0=3.0, L=1.0, phi=PHI, N=4)
    assert np.allclose(A0, [361.98, 46.72, 15.98, 0.36], rtol=2e-3)


def test_interpolation_is_exact_at_the_disturbance_frequencies():
    """C(jω_i) − A0(jω_i) e^{−2Ljω_i} = 0 at ω_i ∈ {0.1, 0.25}: the internal model is exact."""
    A0 = a0_polynomial("interpolate", n=5, T0=3.0, L=1.25, phi=PHI)
    assert np.allclose(A0, [384.024, 41.210, 16.129, 0.243], rtol=0, atol=5e-4)  # 3 decimals
    for w in (0.1, 0.25):
        s = 1j * w
        assert abs((3 * s + 1) ** 5 - np.polyval(A0, s) * np.exp(-2.5 * s)) < 1e-10
    A0d = a0_polynomial("diophantine", n=5, T0=3.0, L=1.25, phi=PHI)
    assert abs((0.3j + 1) ** 5 - np.polyval(A0d, 0.1j) * np.exp(-0.25j)) > 1e-6


def test_final_value_conditions():
    """(4.31)–(4.34): C − A0 e^{−2Ls} and its first derivative vanish at s = 0 for the parabola."""
    n, T0, L = 3, 2.0, 1.25
    A0 = a0_polynomial("parabola", n=n, T0=T0, L=L)
    f = lambda s: (T0 * s + 1) ** n - np.polyval(A0, s) * np.exp(-2 * L * s)  # noqa: E731
    h = 1e-5
    assert abs(f(0.0)) < 1e-14
    assert abs((f(h) - f(-h)) / (2 * h)) < 1e-8
    assert abs((f(h) - 2 * f(0) + f(-h)) / h**2) > 1e-2  # second derivative is not absorbed


def test_causality_4_38():
    with pytest.raises(ValueError, match="causal"):
        a0_polynomial("parabola", n=2, T0=2.0, L=1.0)  # deg A = 3 > 2
    with pytest.raises(ValueError, match="causal"):
        estimator_zpk(0.1, [1.0], 1, 1.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(kind="ramp", n=0, T0=1.0, L=1.0), "n must"),
        (dict(kind="ramp", n=2.5, T0=1.0, L=1.0), "n must"),
        (dict(kind="ramp", n=3, T0=-1.0, L=1.0), "T0"),
        (dict(kind="ramp", n=3, T0=1.0, L=-0.1), "L must"),
        (dict(kind="cubic", n=3, T0=1.0, L=1.0), "kind"),
        (dict(kind="diophantine", n=3, T0=1.0, L=1.0), "phi"),
    ],
)
def test_bad_design_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        a0_polynomial(**kwargs)


def test_bad_sinusoid_frequency():
    with pytest.raises(ValueError, match="frequencies"):
        sinusoid_phi([0.1, -0.2])


@pytest.mark.parametrize("Ts", [1e-3, 2e-3])
def test_filter_poles_inside_unit_circle(Ts):
    """Check 11: every realised F_z has all poles inside the unit circle (n ≤ 15, T0 ≤ 10)."""
    worst = 0.0
    for n in range(2, 16):
        for T0 in (0.15, 0.65, 1.0, 2.0, 3.0, 5.0, 10.0):
            sos = estimator_filter(0.03, [1.0], n, T0, Ts)
            p = sos_poles(sos)
            assert len(p) == n
            worst = max(worst, np.max(np.abs(p)))
            # and it is F: Tustin image matches the continuous F at warped frequencies
            w = np.array([0.01, 1.0, 30.0])
            Fc = estimator_freqresp(1j * 2 / Ts * np.tan(w * Ts / 2), 0.03, [1.0], n, T0)
            assert np.allclose(sos_freqresp(sos, w, Ts), Fc, rtol=1e-6)
    assert worst < 1.0


def test_expanded_polynomial_is_unstable_by_roundoff():
    """The direct-form realisation has a computed pole at |z| ≈ 1.00077 (n=5, T0=3)."""
    A0 = a0_polynomial("diophantine", n=5, T0=3.0, L=1.25, phi=PHI)
    z, p, k = estimator_zpk(0.25, A0, 5, 3.0)
    _, ad = bilinear(*zpk2tf(z, p, k), fs=1000.0)
    assert np.max(np.abs(np.roots(ad))) > 1.0
    sos = estimator_filter(0.25, A0, 5, 3.0, 1e-3)
    assert np.max(np.abs(sos_poles(sos))) < 1.0
    # the SOS filter's DC gain is F(0) = A0(0)
    y = sosfilt(sos, np.ones(200000))
    assert y[-1] == pytest.approx(A0[-1], rel=1e-3)
    f = SosFilter(sos)  # the per-sample kernel gives the same samples
    assert np.allclose([f.step(1.0) for _ in range(50)], y[:50], rtol=1e-12, atol=1e-15)
