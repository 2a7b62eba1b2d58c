"""Delay compensation and disturbance absorption, per-sample loop."""

import numpy as np
import pytest
from scipy import signal

from nsmb.teleop.cases import (
    MASTER_IDENTIFIED,
    MASTER_NOMINAL_50,
    SLAVE_IDENTIFIED,
    SLAVE_NOMINAL_50,
    TABLE41_NOMINAL,
    TABLE41_REAL,
)
from nsmb.teleop.design import a0_polynomial, sinusoid_phi
from nsmb.teleop.models import Plant1DOF
from nsmb.teleop.simulate import TeleopConfig, simulate_teleop

TS = 1e-3


def _grid(t_end):
    return np.arange(int(round(t_end / TS)) + 1) * TS


def _step_resp(num, den, t, delay=0.0):
    y = np.zeros_like(t)
    m = t > delay
    _, yy = signal.step(signal.lti(num, den), T=np.concatenate([[0.0], t[m] - delay]))
    y[m] = yy[1:]
    return y


@pytest.mark.parametrize("Td", [0.25, 0.5, 1.0, 2.5])
@pytest.mark.parametrize("model", ["exact", "tustin"])
def test_delay_compensation_exact_model(Td, model):
    """Check 4: G = G̃, T_d = L, D = 0, unit step: ℰ ≈ 0; q_s = N step delayed by T_d,
    q_m = W/Γ step; error < 1e-5 after T_d + 20·4.676ε. Stable for every delay."""
    eps = 0.25
    P = TABLE41_NOMINAL
    cfg = TeleopConfig(P, P, P, P, eps=eps, Ts=TS, T1=Td, T2=Td, L=Td, mode="impact",
                       A0=(8.5, 1.0), n=3, T0=2.0, model=model)
    t = _grid(Td + 30.0)
    r = simulate_teleop(cfg, np.ones_like(t))
    tol = 1e-8 if model == "exact" else 2e-3
    assert np.max(np.abs(r.mismatch)) <= tol
    G = [eps**4, 4 * eps**3, 7 * eps**2, 6 * eps, 1.0]
    yN = _step_resp([1.0], G, t, Td)
    yM = _step_resp(np.polymul([eps, 1], [eps, 1]), G, t)
    assert np.sqrt(np.mean((r.qs - yN) ** 2)) <= 1e-3
    assert np.sqrt(np.mean((r.qm - yM) ** 2)) <= 1e-3
    after = r.t > Td + 20 * 4.676 * eps
    assert np.max(np.abs(r.slave_error()[after])) < 1e-5


def test_tustin_mismatch_on_identified_slave():
    """Check 4: Tustin T̃_z on (4.55) with ε = 0.045: max|ℰ| ≈ 1.3e-3 ≤ 2e-3."""
    S = SLAVE_IDENTIFIED
    cfg = TeleopConfig(MASTER_IDENTIFIED, S, MASTER_IDENTIFIED, S, eps=0.045, Ts=TS, T1=0.25,
                       T2=0.25, L=0.25, A0=(1.0,), n=3, T0=2.0)
    r = simulate_teleop(cfg, np.ones(5001))
    assert 1e-3 < np.max(np.abs(r.mismatch)) <= 2e-3


def test_plain_perr_is_delay_sensitive():
    """Check 4 contrast: the settling of plain PERR degrades with the delay, IMPACT's does not
    (error after T_d + 20·4.676ε, exact models)."""
    P = TABLE41_NOMINAL
    errs = {"plain": [], "impact": []}
    for Td in (0.25, 1.0, 2.5):
        for mode in errs:
            cfg = TeleopConfig(P, P, P, P, eps=0.25, T1=Td, T2=Td, L=Td, mode=mode,
                               A0=(8.5, 1.0), n=3, T0=2.0)
            r = simulate_teleop(cfg, np.ones(int((Td + 30) / TS)))
            errs[mode].append(np.max(np.abs(r.slave_error()[r.t > Td + 20 * 4.676 * 0.25])))
    assert max(errs["impact"]) < 1e-5
    assert errs["plain"][0] < errs["plain"][1] < errs["plain"][2]
    assert errs["plain"][2] > 1e-2


def _sec44(mode, A0, n, T0):
    return TeleopConfig(TABLE41_REAL, TABLE41_REAL, TABLE41_NOMINAL, TABLE41_NOMINAL, eps=0.25,
                        Ts=TS, T1=1.0, T2=1.0, L=1.25, mode=mode, A0=tuple(A0), n=n, T0=T0)


def test_parabolic_absorption():
    """Check 5 (Fig. 4.8 setting): IMPACT error on [200, 300] s < 1e-5 (d reaches 3e4);
    Smith-only and plain PERR errors grow linearly (≈180 at 250 s)."""
    t = _grid(300.0)
    d = np.where(t > 50, 0.5 * (t - 50) ** 2, 0.0)
    errs = {}
    for mode in ("impact", "smith", "plain"):
        r = simulate_teleop(_sec44(mode, (8.5, 1.0), 3, 2.0), np.ones_like(t), d)
        e = r.slave_error()
        errs[mode] = (np.max(np.abs(e[r.window(200, 300)])), abs(e[r.window(250, 250)][0]),
                      abs(e[r.window(150, 150)][0]))
    assert errs["impact"][0] < 1e-5
    for mode in ("smith", "plain"):
        assert errs[mode][1] == pytest.approx(180, rel=0.05)
        assert errs[mode][1] / errs[mode][2] == pytest.approx(2.0, rel=0.05)  # linear in t


@pytest.mark.parametrize("kind, bound", [("printed", 0.0045), ("diophantine", 1e-4),
                                         ("interpolate", 1e-4)])
def test_sinusoid_absorption(kind, bound):
    """Check 6 (Fig. 4.9 setting, d of (4.49)): steady residual ≈0.0045 with the printed (4.51)
    (≤ 1 % of the peak 1.463); ≤ 1e-4 with the full-precision/exact A0; Smith-only ≈0.20."""
    t = _grid(400.0)
    d = np.where(t > 50, np.sin(0.1 * (t - 50)) + 0.5 * np.sin(0.25 * (t - 50)), 0.0)
    if kind == "printed":
        A0 = (383.9, 41.2, 16.1, 0.2)
    else:
        A0 = a0_polynomial(kind, n=5, T0=3.0, L=1.25, phi=sinusoid_phi([0.1, 0.25]))
    r = simulate_teleop(_sec44("impact", A0, 5, 3.0), np.ones_like(t), d)
    res = np.max(np.abs(r.slave_error()[r.window(300, 400)]))
    if kind == "printed":
        assert res == pytest.approx(bound, rel=0.05)
        assert res < 0.01 * np.max(np.abs(d))
    else:
        assert res <= bound
    rs = simulate_teleop(_sec44("smith", A0, 5, 3.0), np.ones_like(t), d)
    assert np.max(np.abs(rs.slave_error()[rs.window(300, 400)])) == pytest.approx(0.20, rel=0.03)


def test_ramp_absorption():
    """Check 7 (Fig. 4.13 setting): IMPACT error < 1e-5 from 50 s after onset; Smith-only
    leaves ≈ 2·2ε B_s/B̃_s ≈ 0.12 per unit slope."""
    t = _grid(100.0)
    d = np.where(t > 30, t - 30, 0.0)
    out = {}
    for mode in ("impact", "smith"):
        cfg = TeleopConfig(MASTER_IDENTIFIED, SLAVE_IDENTIFIED, MASTER_NOMINAL_50,
                           SLAVE_NOMINAL_50, eps=0.045, Ts=TS, T1=0.25, T2=0.25, L=0.3125,
                           mode=mode, A0=(1.0,), n=3, T0=2.0)
        r = simulate_teleop(cfg, 0.1 * np.ones_like(t), d)
        out[mode] = np.abs(r.slave_error()[r.window(80, 100)])
    assert out["impact"].max() < 1e-5
    expected = 2 * 2 * 0.045 * 2.295 / 3.443
    assert out["smith"].min() == pytest.approx(expected, rel=1e-3)
    assert out["smith"].max() == pytest.approx(expected, rel=1e-3)


def test_step_disturbance_absorbed_for_any_A0():
    """A step output disturbance is absorbed even by the Smith predictor alone."""
    t = _grid(80.0)
    d = np.where(t > 20, 1.0, 0.0)
    r = simulate_teleop(_sec44("smith", (1.0,), 3, 2.0), np.ones_like(t), d)
    assert np.max(np.abs(r.slave_error()[r.window(70, 80)])) < 1e-3


def test_estimator_saturation_limits_dhat():
    """Saturation option |d̂| ≤ d̂_max; a saturated estimator can no longer absorb the ramp."""
    t = _grid(150.0)
    d = np.where(t > 30, t - 30, 0.0)
    free = simulate_teleop(_sec44("impact", (8.5, 1.0), 3, 2.0), np.ones_like(t), d)
    dh = np.abs(free.dhat[free.window(120, 150)]).max()
    cfg = _sec44("impact", (8.5, 1.0), 3, 2.0).with_(dhat_max=0.5 * dh)
    r = simulate_teleop(cfg, np.ones_like(t), d)
    assert np.max(np.abs(r.dhat)) == pytest.approx(0.5 * dh, rel=1e-12)
    assert np.abs(free.slave_error()[free.window(120, 150)]).max() < 1e-4
    assert np.abs(r.slave_error()[r.window(120, 150)]).min() > 0.1 * dh


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(eps=0.0), "eps"),
        (dict(T1=-0.1), "T"),
        (dict(n=0), "n must"),
        (dict(L=-1.0), "L must"),
        (dict(mode="p-f"), "mode"),
        (dict(model="pade"), "model"),
        (dict(master_nominal=Plant1DOF(1.0, 0.0)), "not stable"),
        (dict(Ts=0.0), "Ts"),
        (dict(A0=(1.0, 2.0, 3.0), n=3), "causal"),
    ],
)
def test_bad_config(kw, match):
    base = dict(master=TABLE41_REAL, slave=TABLE41_REAL, master_nominal=TABLE41_NOMINAL,
                slave_nominal=TABLE41_NOMINAL, eps=0.25, T1=1.0, T2=1.0, L=1.25)
    base.update(kw)
    with pytest.raises(ValueError, match=match):
        TeleopConfig(**base)


def test_bad_signals():
    cfg = _sec44("impact", (1.0,), 3, 2.0)
    with pytest.raises(ValueError, match="shape"):
        simulate_teleop(cfg, np.ones(10), np.ones(11))
    with pytest.raises(ValueError, match="finite"):
        simulate_teleop(cfg, np.array([0.0, np.nan, 1.0]))
