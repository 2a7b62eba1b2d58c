"""Check 9 (experiment-like stability and offsets, Sec. 4.5) and the scattering baseline."""

import numpy as np
import pytest

from nsmb.studies.teleop.robots import EXPERIMENTS
from nsmb.teleop.cases import (
    ALPHA,
    MASTER_IDENTIFIED,
    MASTER_NOMINAL_50,
    SLAVE_IDENTIFIED,
    SLAVE_NOMINAL_50,
    TAU_C_HAT_MASTER,
    TAU_C_HAT_SLAVE,
)
from nsmb.teleop.models import FrictionCompensation, Plant1DOF
from nsmb.teleop.reference import appg_repetitive
from nsmb.teleop.scattering import ScatteringConfig, simulate_scattering
from nsmb.teleop.simulate import TeleopConfig, simulate_teleop

PERIOD = 6.01


def _appg(Ts, cycles=4):
    t = np.arange(int(round(cycles * PERIOD / Ts)) + 1) * Ts
    q, qd, qdd, _ = appg_repetitive(t)
    return t, q, qd, qdd


def _run(case, nominal, Ts=2e-3, friction=False, cycles=4):
    M, S = MASTER_IDENTIFIED, SLAVE_IDENTIFIED
    Mn, Sn = (M, S) if nominal == "identified" else (MASTER_NOMINAL_50, SLAVE_NOMINAL_50)
    kw = {}
    if friction:
        M = Plant1DOF(M.J, M.B, 0.0, 1.2 * TAU_C_HAT_MASTER)
        S = Plant1DOF(S.J, S.B, 0.0, 1.2 * TAU_C_HAT_SLAVE)
        kw = dict(comp_m=FrictionCompensation(TAU_C_HAT_MASTER, ALPHA),
                  comp_s=FrictionCompensation(TAU_C_HAT_SLAVE, ALPHA))
    L = case.get("L", case["Td"])
    cfg = TeleopConfig(M, S, Mn, Sn, eps=case["eps"], Ts=Ts, T1=case["Td"], T2=case["Td"], L=L,
                       mode=case["mode"], A0=(1.0,), n=case.get("n", 3), T0=case.get("T0", 2.0),
                       **kw)
    t, q, qd, qdd = _appg(Ts, cycles)
    return simulate_teleop(cfg, q, offset=0.2, qref_d=qd, qref_dd=qdd)


TABLE42 = dict(mode="impact", eps=0.0165, Td=0.2, L=0.25, n=2, T0=0.65)


@pytest.mark.parametrize("nominal", ["identified", "perturbed"])
def test_all_experiment_configurations_stable(nominal):
    """Check 9: Figs. 4.20–4.25 (2 ms) and Table 4.2 (1 ms) stable with both nominal models."""
    cases = dict(EXPERIMENTS)
    for name, case in list(cases.items()) + [("table4.2", TABLE42)]:
        r = _run(case, nominal, Ts=1e-3 if name == "table4.2" else 2e-3)
        e = r.slave_error()
        assert np.all(np.isfinite(e)), name
        last, first = r.window(3 * PERIOD, 4 * PERIOD), r.window(PERIOD, 2 * PERIOD)
        # bounded and periodic: the last cycle is no worse than the second
        assert np.max(np.abs(e[last])) <= 1.05 * np.max(np.abs(e[first])) + 1e-4, name
        assert np.max(np.abs(e[last])) < 0.05, name


def test_impact_compensates_the_delay_exactly():
    """Check 9: exact models, no friction: IMPACT at T_d = 0.25 s reproduces plain PERR at
    T_d = 0 (ε = 0.045) to 3 digits; max slave error 0.0135 m."""
    imp = _run(EXPERIMENTS["fig4_22"], "identified")
    perr = _run(EXPERIMENTS["fig4_20"], "identified")
    m = imp.t > PERIOD
    e_imp = np.max(np.abs(imp.slave_error()[m]))
    e_perr = np.max(np.abs(perr.slave_error()[m]))
    assert e_imp == pytest.approx(0.0135, abs=5e-5)
    assert e_imp == pytest.approx(e_perr, rel=1e-3)
    no_imp = _run(EXPERIMENTS["fig4_21"], "identified")
    # spec: 0.036–0.044 m across nominal models (2 significant digits)
    assert 0.0355 <= np.max(np.abs(no_imp.slave_error()[m])) <= 0.0445


def test_impact_removes_the_friction_offset():
    """Check 9: 20 % under-compensated Coulomb friction creates an offset during cruise; IMPACT
    removes most of it (≈0.6 mm left vs 2.6 mm / 7.3 mm), plain PERR does not."""
    t = _appg(2e-3, 6)[0]
    tau = np.mod(t, PERIOD)
    cruise = ((tau > 1.5) & (tau < 2.0)) | ((tau > 4.5) & (tau < 5.0))
    cruise &= t > 4 * PERIOD
    offsets = {}
    for name in ("fig4_20", "fig4_21", "fig4_22"):
        case = EXPERIMENTS[name]
        fr = _run(case, "identified", friction=True, cycles=6)
        lin = _run(case, "identified", friction=False, cycles=6)
        offsets[name] = np.mean(np.abs(fr.slave_error() - lin.slave_error())[cruise])
    assert offsets["fig4_22"] < 0.3 * offsets["fig4_20"]
    assert offsets["fig4_22"] < 0.1 * offsets["fig4_21"]
    assert offsets["fig4_20"] > 1e-3  # the offset exists (τ_c residual / K_s(0))


def test_scattering_baseline_is_stable():
    """The wave-variable baseline (standard form, not the thesis's) with the App. G reference is
    stable
    (max slave error ≈ 0.014 m after the first cycle)."""
    Ts = 1e-3
    t, q, qd, _ = _appg(Ts, 4)
    r = simulate_scattering(ScatteringConfig(Ts=Ts), q, qd, offset=0.2)
    e = r.slave_error()[r.window(2 * PERIOD, 4 * PERIOD)]
    assert np.all(np.isfinite(r.slave_error()))
    assert np.max(np.abs(e)) == pytest.approx(0.014, abs=1e-3)


def test_scattering_passivity_sanity():
    """With no delay the wave loop follows the reference closely; the delay costs tracking."""
    Ts = 1e-3
    t, q, qd, _ = _appg(Ts, 2)
    e0 = simulate_scattering(ScatteringConfig(T1=0.0, T2=0.0, Ts=Ts), q, qd, offset=0.2)
    e1 = simulate_scattering(ScatteringConfig(T1=0.4, T2=0.4, Ts=Ts), q, qd, offset=0.2)
    m = e0.t > PERIOD
    assert np.max(np.abs(e0.slave_error()[m])) < np.max(np.abs(e1.slave_error()[m]))


def test_bad_scattering_input():
    with pytest.raises(ValueError, match="b must"):
        ScatteringConfig(b=0.0)
    with pytest.raises(ValueError, match="T"):
        ScatteringConfig(T1=-0.2)
    with pytest.raises(ValueError, match="same length"):
        simulate_scattering(ScatteringConfig(), np.zeros(10), np.zeros(9))


def test_feedforward_improves_master_tracking():
    """Master feedforward option (off by default): u_ff = J̃_m q̈_ref + B̃_m q̇_ref reduces the master's
    tracking error on the App. G reference (exact models, no delay)."""
    M, S = MASTER_IDENTIFIED, SLAVE_IDENTIFIED
    cfg = TeleopConfig(M, S, M, S, eps=0.045, Ts=2e-3, T1=0.25, T2=0.25, L=0.25, A0=(1.0,),
                       n=3, T0=2.0)
    t, q, qd, qdd = _appg(2e-3, 2)
    base = simulate_teleop(cfg, q, offset=0.2, qref_d=qd, qref_dd=qdd)
    ff = simulate_teleop(cfg.with_(feedforward=True), q, offset=0.2, qref_d=qd, qref_dd=qdd)
    m = t > PERIOD
    e0 = np.max(np.abs(base.master_error()[m]))
    e1 = np.max(np.abs(ff.master_error()[m]))
    assert e1 < 0.6 * e0  # measured: 0.0090 -> 0.0045 m
    s0 = np.max(np.abs(base.slave_error()[m]))
    s1 = np.max(np.abs(ff.slave_error()[m]))
    assert s1 < 0.75 * s0  # measured: 0.0135 -> 0.0090 m
