"""Check 1 (local loop identity) and the discretisations."""

import numpy as np
import pytest

from nsmb.teleop.filters import SosFilter, sos_freqresp, sos_from_tf_discrete
from nsmb.teleop.models import (
    FrictionCompensation,
    Plant1DOF,
    freqresp_tf,
    local_controller,
    sampled_data_loop_ss,
    tustin,
    zoh_plant,
)

W50 = np.logspace(-3, 3, 50)


@pytest.mark.parametrize("C", [0.0, 0.5])
@pytest.mark.parametrize("eps", [0.0165, 0.045, 0.25])
def test_local_loop_is_one_over_W(C, eps):
    """Check 1: K G̃/(1 + K G̃) = 1/(εs+1)² to 1e-12 for (4.18) and (4.19)."""
    P = Plant1DOF(1.1, 0.11, C)
    num, den = local_controller(P.J, P.B, P.C, eps)
    assert len(den) == (2 if C == 0 else 3)  # (4.18) lead/lag, (4.19) with integrator
    s = 1j * W50
    KG = freqresp_tf(num, den, s) * P.freqresp(s)
    loop = KG / (1 + KG)
    target = 1.0 / (eps * s + 1) ** 2
    assert np.max(np.abs(loop - target) / np.abs(target)) < 1e-12


def test_lead_lag_form_4_18():
    """(4.18): zero at −B̃/J̃, pole at −2/ε, DC gain B̃/(2ε), HF gain J̃/ε²."""
    num, den = local_controller(4.935, 3.443, 0.0, 0.045)
    assert np.roots(num)[0] == pytest.approx(-3.443 / 4.935)
    assert np.roots(den)[0] == pytest.approx(-2 / 0.045)
    assert num[-1] / den[-1] == pytest.approx(3.443 / (2 * 0.045))
    assert num[0] / den[0] == pytest.approx(4.935 / 0.045**2)


def test_tustin_matches_bilinear_frequency_warping():
    """Tustin: H_d(e^{jωT}) = H_c(j (2/T) tan(ωT/2)) exactly."""
    Ts = 2e-3
    num, den = local_controller(15.601, 15.673, 0.0, 0.04)
    sos = sos_from_tf_discrete(*tustin(num, den, Ts))
    w = np.logspace(-1, 3, 30)
    Hd = sos_freqresp(sos, w, Ts)
    Hc = freqresp_tf(num, den, 1j * 2 / Ts * np.tan(w * Ts / 2))
    assert np.max(np.abs(Hd - Hc) / np.abs(Hc)) < 1e-10


def test_zoh_plant_is_exact_at_samples():
    """The ZOH discretisation reproduces the continuous response to a held input."""
    P = Plant1DOF(9.871, 2.295)
    h = 0.01
    Ad, bd = zoh_plant(P, h)
    x = np.zeros(2)
    for _ in range(100):
        x = Ad @ x + bd * 1.0
    t = 1.0  # unit torque from rest: q(t) = (t − (1 − e^{−at})/a)/B with a = B/J
    a = P.B / P.J
    assert x[0] == pytest.approx((t - (1 - np.exp(-a * t)) / a) / P.B, rel=1e-12)
    assert x[1] == pytest.approx((1 - np.exp(-a * t)) / P.B, rel=1e-12)


def test_sampled_data_loop_equals_simulated_slave_loop():
    """The 'exact' nominal model T̃_z is the discrete slave loop itself."""
    P, eps, Ts = Plant1DOF(4.935, 3.443), 0.045, 1e-3
    A, B, C, D = sampled_data_loop_ss(P, eps, Ts)
    K = SosFilter(sos_from_tf_discrete(*tustin(*local_controller(P.J, P.B, 0.0, eps), Ts)))
    Ad, bd = zoh_plant(P, Ts)
    x = np.zeros(2)
    xm = np.zeros(A.shape[0])
    rng = np.random.default_rng(1)
    err = 0.0
    for _ in range(2000):
        r = rng.standard_normal()
        y_model = C @ xm + D * r
        xm = A @ xm + B * r
        err = max(err, abs(y_model - x[0]))
        u = K.step(r - x[0])
        x = Ad @ x + bd * u
    assert err < 1e-12


def test_friction_compensation_4_52():
    comp = FrictionCompensation(tau_c_hat=0.6, alpha=50.0)
    assert comp(1.0) == pytest.approx(0.6 * np.tanh(50.0))
    assert comp(-0.001) == pytest.approx(-0.6 * np.tanh(0.05))
    assert comp(0.0) == 0.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(J_n=1.0, B_n=0.1, C_n=0.0, eps=0.0), "eps"),
        (dict(J_n=1.0, B_n=0.1, C_n=0.0, eps=-0.1), "eps"),
        (dict(J_n=1.0, B_n=-0.1, C_n=0.0, eps=0.1), "B"),
        (dict(J_n=1.0, B_n=0.0, C_n=0.0, eps=0.1), "not stable"),
        (dict(J_n=-1.0, B_n=0.1, C_n=0.0, eps=0.1), "J"),
        (dict(J_n=1.0, B_n=0.1, C_n=-2.0, eps=0.1), "C"),
    ],
)
def test_bad_local_controller_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        local_controller(**kwargs)


def test_bad_compensation_input():
    with pytest.raises(ValueError, match="alpha"):
        FrictionCompensation(0.6, alpha=0.0)
    with pytest.raises(ValueError, match="tau_c_hat"):
        FrictionCompensation(-1.0)
