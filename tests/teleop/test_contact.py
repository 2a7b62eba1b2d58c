"""Item 5: teleoperation through the simulator — engine-simulated RR arm pushing a wall."""

import numpy as np
import pytest

from nsmb.robots.planar import planar_rr
from nsmb.studies.teleop import contact as tc
from nsmb.teleop.simulate import simulate_teleop

H = 5e-4


def _run(t_final=8.0, **kw):
    p = dict(tc.DEFAULTS)
    p.update(kw)
    return tc.run(p, h=H, t_final=t_final), p


@pytest.fixture(scope="module")
def rigid():
    return {name: _run(surface="rigid", **kw)[0] for name, kw in
            (("plain", dict(mode="plain")), ("impact", {}), ("sat", dict(dhat_max=0.01)))}


@pytest.fixture(scope="module")
def compliant():
    """IMPACT pushing the explicit Kelvin–Voigt wall (surface=compliant), 8 s; read-only."""
    return _run(surface="compliant")[0]


def test_free_motion_reproduces_the_linear_loop():
    """Check 12 on the engine: no contact → the arm's tip follows the linear IMPACT loop of the
    identified slave (4.55) to O(h) (1.9e-6 m at h = 5e-4 s)."""
    tr, p = _run(t_final=6.0, surface="none")
    log = tr.signals
    cfg = tc.teleop_config(p)
    qr = tc.reference(p)
    t = log["log/t"]
    Q = np.array([qr(x) for x in t])
    lin = simulate_teleop(cfg, Q[:, 0], qref_d=Q[:, 1], qref_dd=Q[:, 2])
    assert np.max(np.abs(log["log/qs"] - lin.qs)) < 1e-5
    assert np.max(np.abs(log["log/qm"] - lin.qm)) < 1e-5
    assert np.max(np.abs(log["log/dhat"])) < 1e-6
    assert tr.n_unconverged == 0


def _effective_mass_x(q):
    """Tip mass seen by a frictionless x-wall with the tip height servoed: the y reaction is
    zero, so λ_x = a_x / (J M⁻¹ Jᵀ)_xx."""
    arm = planar_rr(0.5, 0.5, 2.0, 1.5, gravity=0.0)
    J = arm.jacobian(q)
    return 1.0 / (J @ np.linalg.solve(arm.mass_matrix(q), J.T))[0, 0]


def test_rigid_wall_signorini_and_static_force(rigid):
    for name, tr in rigid.items():
        log = tr.signals
        assert tr.n_unconverged == 0, name
        assert np.min(log["log/f_e"]) >= -1e-9, name
        assert tr.summary["penetration_m"] < 1e-4, name
        assert np.min(tr.gap) > -1e-4, name
    # plain PERR settles: force = m_x/J_s · K_s(0)(v − q_s) with K_s(0) = B̃_s/(2ε)
    tr = rigid["plain"]
    log = tr.signals
    f_cmd = log["log/f_cmd"][-1]
    assert f_cmd == pytest.approx(2.295 / (2 * 0.045) * (log["log/v"][-1] - log["log/qs"][-1]),
                                  rel=1e-3)
    expected = _effective_mass_x(tr.q[-1]) / 9.871 * f_cmd
    assert tr.summary["final_contact_force_N"] == pytest.approx(expected, rel=0.02)
    assert abs(tr.summary["force_growth_N_per_s_last_s"]) < 1e-3


def test_force_windup_with_impact(rigid):
    """IMPACT reads the contact as a disturbance; d̂ keeps growing and so does the
    pushing force (wind-up), while plain PERR holds a constant force."""
    imp, plain = rigid["impact"], rigid["plain"]
    log = imp.signals
    t = log["log/t"]
    contact = t > 4.0
    dh = log["log/dhat"][contact]
    assert np.all(np.diff(dh) <= 1e-12)  # monotone wind-up of the estimate
    assert imp.summary["force_growth_N_per_s_last_s"] > 5e-3
    assert imp.summary["final_contact_force_N"] > 1.5 * plain.summary["final_contact_force_N"]
    gap = log["log/v"] - log["log/qs"]
    assert gap[-1] > gap[np.searchsorted(t, 4.0)] + 0.01


def test_saturation_bounds_the_windup(rigid):
    sat, imp = rigid["sat"], rigid["impact"]
    assert np.max(np.abs(sat.signals["log/dhat"])) == pytest.approx(0.01, rel=1e-12)
    assert sat.summary["final_contact_force_N"] < imp.summary["final_contact_force_N"]
    # once saturated the command stops rising: the force settles (slope → 0 as t grows)
    t = sat.signals["log/t"]
    f = sat.signals["log/f_e"]
    late = t > t[-1] - 1.0
    assert np.polyfit(t[late], f[late], 1)[0] < 0.5 * imp.summary["force_growth_N_per_s_last_s"]


@pytest.mark.slow
def test_compliant_wall_windup_and_freeze(compliant):
    imp = compliant
    frz, _ = _run(surface="compliant", freeze_force=0.2)
    assert imp.summary["force_growth_N_per_s_last_s"] > 5e-3
    assert imp.summary["penetration_m"] > 0.0  # Kelvin–Voigt: force ↔ penetration
    kv = imp.kv_force[:, 0]
    assert np.min(kv) >= 0.0
    assert frz.summary["frozen_fraction"] > 0.1
    assert frz.summary["final_contact_force_N"] < imp.summary["final_contact_force_N"]
    assert np.max(frz.signals["log/f_e"][frz.signals["log/t"] > 6.0]) < 0.3


@pytest.mark.slow
def test_the_two_kelvin_voigt_walls_agree_and_friction_acts_on_the_compliant_rows(compliant):
    """The explicit smooth force (surface=compliant) and the compliant rows of the step
    problem (surface=compliant-coulomb, μ = 0) are two discretisations of one wall: measured
    max force 2.372 vs 2.361 N (0.8 %), end penetration equal to 6e-9 m. With μ = 0.5 the
    tangential impulse stays in the cone at every step."""
    a = compliant
    b, _ = _run(surface="compliant-coulomb")
    fa, fb = a.signals["log/f_e"], b.signals["log/f_e"]
    assert np.abs(fa - fb).max() < 0.02 * fa.max()
    assert b.summary["penetration_m"] == pytest.approx(a.summary["penetration_m"], rel=1e-3)
    assert np.all(b.status == 0) and b.residual.max() <= 1e-9
    c, _ = _run(surface="compliant-coulomb", mu=0.5)
    assert np.all(c.status == 0) and np.abs(c.lambda_t).max() > 0.0
    assert np.all(np.abs(c.lambda_t) <= 0.5 * c.lambda_n + 1e-15)


def test_bad_contact_input():
    with pytest.raises(ValueError, match="divide"):
        _run(t_final=0.01, surface="none") if False else tc.run(dict(tc.DEFAULTS), h=3e-4,
                                                                 t_final=0.01)
    with pytest.raises(ValueError, match="surface"):
        tc.build(dict(tc.DEFAULTS, surface="glass"))
    with pytest.raises(ValueError, match="compliant-coulomb"):
        tc.build(dict(tc.DEFAULTS, surface="compliant", mu=0.3))
    with pytest.raises(ValueError, match="gap0"):
        tc.build(dict(tc.DEFAULTS, gap0=0.0))
    with pytest.raises(ValueError, match="reach"):
        tc.build(dict(tc.DEFAULTS, x0=2.0))
