"""The master/slave controllers behind the controller contract, with the
channels between them, reproduce the linear results (delay compensation, absorption) with the same
tolerances, and
agree with the compiled loop."""

import numpy as np
import pytest

from nsmb.control.base import Controller, Sensors
from nsmb.teleop.cases import (
    MASTER_IDENTIFIED,
    MASTER_NOMINAL_50,
    SLAVE_IDENTIFIED,
    SLAVE_NOMINAL_50,
    TABLE41_NOMINAL,
    TABLE41_REAL,
)
from nsmb.teleop.channel import DelayModel
from nsmb.teleop.controllers import (
    ImpactMaster,
    Packet,
    PerrSlave,
    measurement_packet,
    run_linear,
)
from nsmb.teleop.design import a0_polynomial, sinusoid_phi
from nsmb.teleop.simulate import TeleopConfig, simulate_teleop

TS = 1e-3


def _grid(t_end):
    return np.arange(int(round(t_end / TS)) + 1) * TS


def _sec44(mode, A0, n, T0):
    return TeleopConfig(TABLE41_REAL, TABLE41_REAL, TABLE41_NOMINAL, TABLE41_NOMINAL, eps=0.25,
                        Ts=TS, T1=1.0, T2=1.0, L=1.25, mode=mode, A0=tuple(A0), n=n, T0=T0)


@pytest.mark.parametrize("model, tol", [("exact", 1e-8), ("tustin", 2e-3)])
def test_check4_through_the_contract(model, tol):
    P = TABLE41_NOMINAL
    Td = 1.0
    cfg = TeleopConfig(P, P, P, P, eps=0.25, T1=Td, T2=Td, L=Td, A0=(8.5, 1.0), n=3, T0=2.0,
                       model=model)
    t = _grid(Td + 25.0)
    r = run_linear(cfg, np.ones_like(t))
    assert np.max(np.abs(r.mismatch)) <= tol
    assert np.max(np.abs(r.slave_error()[r.t > Td + 20 * 4.676 * 0.25])) < 1e-5
    ref = simulate_teleop(cfg, np.ones_like(t))
    assert np.max(np.abs(r.qs - ref.qs)) < 1e-12 and np.max(np.abs(r.qm - ref.qm)) < 1e-12


def test_check7_through_the_contract():
    t = _grid(100.0)
    d = np.where(t > 30, t - 30, 0.0)
    out = {}
    for mode in ("impact", "smith"):
        cfg = TeleopConfig(MASTER_IDENTIFIED, SLAVE_IDENTIFIED, MASTER_NOMINAL_50,
                           SLAVE_NOMINAL_50, eps=0.045, T1=0.25, T2=0.25, L=0.3125, mode=mode,
                           A0=(1.0,), n=3, T0=2.0)
        r = run_linear(cfg, 0.1 * np.ones_like(t), d)
        out[mode] = np.abs(r.slave_error()[r.window(80, 100)])
    assert out["impact"].max() < 1e-5
    assert out["smith"].mean() == pytest.approx(4 * 0.045 * 2.295 / 3.443, rel=1e-3)


def _check5(t):
    return (_sec44("impact", (8.5, 1.0), 3, 2.0),
            np.where(t > 5, 0.5 * (t - 5) ** 2, 0.0))


def _check6(t):
    A0 = a0_polynomial("diophantine", n=5, T0=3.0, L=1.25, phi=sinusoid_phi([0.1, 0.25]))
    return (_sec44("impact", A0, 5, 3.0),
            np.where(t > 5, np.sin(0.1 * (t - 5)) + 0.5 * np.sin(0.25 * (t - 5)), 0.0))


@pytest.mark.parametrize("setting", [_check5, _check6], ids=["check5", "check6"])
def test_check5_and_check6_settings_through_the_contract_are_the_compiled_loop(setting):
    """Checks 5 and 6 (parabolic and two-sinusoid disturbances, the n = 3 and n = 5
    estimators) run for 300 s on the compiled loop (``test_time_domain.py``); through the
    contract the same settings give that loop's samples, so the checks hold for the
    controllers behind the contract too. 20 s with the disturbance from 5 s: every
    estimator state is excited."""
    t = _grid(20.0)
    cfg, d = setting(t)
    a = run_linear(cfg, np.ones_like(t), d)
    b = simulate_teleop(cfg, np.ones_like(t), d)
    assert np.max(np.abs(b.dhat)) > 1e-2  # the disturbance reached the estimator
    assert np.max(np.abs(a.qs - b.qs)) < 1e-12
    assert np.max(np.abs(a.dhat - b.dhat)) < 1e-12


@pytest.mark.parametrize("T1, T2", [(0.0, 0.0), (0.0, 0.3), (DelayModel(0.1, jitter=0.05, seed=1),
                                                              DelayModel(0.1, drop=0.2, seed=2))])
def test_controllers_equal_compiled_loop(T1, T2):
    """Zero, unequal, jittered and lossy channels: both realisations give the same samples."""
    cfg = _sec44("impact", (8.5, 1.0), 3, 2.0).with_(T1=T1, T2=T2, L=0.15)
    t = _grid(20.0)
    d = np.where(t > 5, 0.1 * (t - 5), 0.0)
    a = run_linear(cfg, np.ones_like(t), d)
    b = simulate_teleop(cfg, np.ones_like(t), d)
    assert np.max(np.abs(a.qs - b.qs)) < 1e-12
    assert np.max(np.abs(a.dhat - b.dhat)) < 1e-12


def test_estimator_freeze_holds_dhat():
    """Freeze option: while the received force exceeds the threshold, d̂ is held."""
    cfg = _sec44("impact", (8.5, 1.0), 3, 2.0)
    m = ImpactMaster(cfg, lambda t: (1.0, 0.0, 0.0), freeze_force=1.0)
    vals = []
    sensors = Sensors(h=TS)
    for k in range(3000):
        force = 5.0 if 1500 <= k < 2500 else 0.0
        sensors.received = Packet(k - 1, 0.3 + 1e-4 * k, force)
        m(k * TS, np.zeros(1), np.zeros(1), sensors)
        vals.append((m.dhat, m.frozen))
    dh = np.array([v[0] for v in vals])
    frozen = np.array([v[1] for v in vals])
    assert frozen[1500:2500].all() and not frozen[:1500].any() and not frozen[2500:].any()
    assert np.all(dh[1500:2500] == dh[1499])
    assert dh[2600] != dh[1499]
    with pytest.raises(ValueError, match="freeze_force"):
        ImpactMaster(cfg, lambda t: (1.0, 0.0, 0.0), freeze_force=0.0)


def test_slave_packet_and_law():
    cfg = _sec44("impact", (1.0,), 3, 2.0)
    s = PerrSlave(cfg)
    sensors = Sensors(h=TS, received=Packet(3, 0.2))
    tau = s(7 * TS, np.array([0.1]), np.zeros(1), sensors)[0]
    pkt = measurement_packet(7, 0.1, 2.5)
    assert pkt == Packet(7, 0.1, 2.5)
    # first sample of K_s (Tustin of (4.18)) on error 0.1: b0 · 0.1
    assert tau > 0
    s.reset()
    tau2 = s(7 * TS, np.array([0.1]), np.zeros(1), sensors)[0]
    assert tau2 == tau


def test_master_and_slave_are_sampled_data_controllers():
    """The contract of nsmb.control.base: reset(), __call__(t, q, u, sensors); the output of
    sample k is held until sample k + 1, whatever the calling rate."""
    cfg = _sec44("impact", (8.5, 1.0), 3, 2.0)

    def master():
        return ImpactMaster(cfg, lambda t: (1.0, 0.0, 0.0))

    m, s = master(), PerrSlave(cfg)
    assert isinstance(m, Controller) and isinstance(s, Controller)
    assert m.period == s.period == TS
    sensors = Sensors(h=TS, received=Packet(0, 0.2))
    q, u = np.array([0.05]), np.zeros(1)
    taus = [s(t, q, u, sensors)[0] for t in (0.0, 0.4 * TS, 0.99 * TS)]
    assert taus[0] == taus[1] == taus[2] != 0.0
    assert s(TS, q, u, sensors)[0] != taus[0]  # sample 1: K_s's state moved on
    # called at every other sample, a master runs the missed one on the held measurement
    a, b = master(), master()
    first = a(0.0, q, u, sensors)[0]
    for k in range(1, 6):
        ta = a(k * TS, q, u, sensors)
        if k % 2 == 1:
            assert b(k * TS, q, u, sensors)[0] == ta[0] and b.sent == a.sent
    a.reset()
    assert a.sent is None
    assert a(0.0, q, u, sensors)[0] == first and a.sent == Packet(0, a.sent.value)
