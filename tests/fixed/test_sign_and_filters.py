"""B8 internal-force sign test, B10 object impedance filter, B4 motion loop."""

import numpy as np
import pytest

from nsmb.control.base import Sensors
from nsmb.control.cooperative import CascadeController, motion_control
from nsmb.grasp.so3 import L_matrix, exp_so3, rot_error
from nsmb.studies.fixed_grasp.setup import CHI_O0, R_O0, initial_joints
from tests.fixed.pointmass import simulate_squeeze_1d


def test_B8_normative_sign_converges():
    r = simulate_squeeze_1d("normative", t_final=1.5)
    assert not r.diverged
    late = r.t > 1.0
    np.testing.assert_allclose(r.h_I1[late], 5.0, atol=1e-6)
    assert np.abs(r.imp_err[late]).max() < 1e-9


def test_B8_literal_thesis_sign_diverges():
    r = simulate_squeeze_1d("thesis", t_final=1.5)
    assert r.diverged
    assert r.t[-1] < 0.05
    with pytest.raises(ValueError, match="sign"):
        simulate_squeeze_1d("plus")


def _filter_controller(arm_pair, commanded):
    return CascadeController(arm_pair, initial_joints(), CHI_O0, R_O0, commanded, lambda t: 0.0)


def test_B10_object_impedance_step_response(arm_pair):
    """Step of 1 cm in z_oc at t = 0⁺: Δx_ocd(t) = Δx0 (1 + ωt) e^{−ωt}, ω = 10π."""
    x0 = np.array([*CHI_O0, 0, 0, 0])
    step = np.array([0, 0, 0.01, 0, 0, 0.02])

    def commanded(t):
        return (x0 + step if t > 0 else x0), np.zeros(6), np.zeros(6)

    c = _filter_controller(arm_pair, commanded)
    q = np.concatenate(initial_joints())
    sens = Sensors(h=1e-4, extra={"wrench": np.zeros(12)})
    w = 10 * np.pi
    errs = []
    ts = np.arange(1, 3001) * 1e-4
    for t in ts:
        c(t, q, np.zeros(12), sens)
        errs.append(c.log.x_oc - c.log.x_od)
    errs = np.array(errs)
    exact = (1 + w * (ts - 1e-4)) * np.exp(-w * (ts - 1e-4))
    np.testing.assert_allclose(errs[:, 2] / 0.01, exact, atol=3e-3)  # semi-implicit Euler, h = 1e-4
    np.testing.assert_allclose(errs[:, 5] / 0.02, exact, atol=3e-3)
    t1 = ts[np.argmax(np.abs(errs[:, 2]) < 1e-4)]
    assert t1 == pytest.approx(0.21, abs=0.01)  # 1 % settling


def test_B10_smooth_command_passes_unchanged(arm_pair):
    def commanded(t):
        return (
            np.array([0.35, 0, 0.55 + 0.01 * np.sin(5 * t), 0, 0.1 * np.sin(3 * t), 0]),
            np.array([0, 0, 0.05 * np.cos(5 * t), 0, 0.3 * np.cos(3 * t), 0]),
            np.array([0, 0, -0.25 * np.sin(5 * t), 0, -0.9 * np.sin(3 * t), 0]),
        )

    c = _filter_controller(arm_pair, commanded)
    q = np.concatenate(initial_joints())
    sens = Sensors(h=1e-4, extra={"wrench": np.zeros(12)})
    worst = 0.0
    for k in range(2000):
        c(k * 1e-4, q, np.zeros(12), sens)
        worst = max(worst, np.abs(c.log.x_oc - c.log.x_od).max())
    assert worst < 1e-5  # O(h) discretization only; no filter dynamics are excited


def test_B4_motion_loop_single_arm(arm_pair):
    """Free arm, fixed reference, 1 cm / 0.05 rad initial error: Δx = Δx0 (1 + 50t) e^{−50t}."""
    arm = arm_pair[0]
    q0 = initial_joints()[0]
    ev0 = arm.evaluate(q0, np.zeros(6))
    d_chi = np.array([0.006, -0.008, 0.0])
    axis = np.array([0.0, 0.6, 0.8])
    chi_r, R_r = ev0.chi + d_chi, exp_so3(0.05 * axis) @ ev0.R
    Kp, Kv = 2500 * np.eye(6), 100 * np.eye(6)
    z3 = np.zeros(3)
    xi0 = rot_error(ev0.R, R_r)

    def f(y):
        q, qd = y[:6], y[6:]
        ev = arm.evaluate(q, qd)
        tau, *_ = motion_control(ev, qd, np.zeros(6), chi_r, R_r, z3, z3, z3, z3, Kp, Kv)
        return np.concatenate([qd, np.linalg.solve(ev.M, tau - ev.b)])

    y, h = np.concatenate([q0, np.zeros(6)]), 2e-4
    V_prev = np.inf
    for k in range(1, 1001):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if k % 50 == 0:
            t = k * h
            ev = arm.evaluate(y[:6], y[6:])
            s = (1 + 50 * t) * np.exp(-50 * t)
            np.testing.assert_allclose(chi_r - ev.chi, d_chi * s, atol=1e-6)
            np.testing.assert_allclose(rot_error(ev.R, R_r), xi0 * s, atol=1e-6)
            tw = ev.J @ y[6:]
            ed = np.concatenate([-tw[:3], -L_matrix(R_r, ev.R) @ tw[3:]])  # [Δχ̇; ξ̇]
            e = np.concatenate([chi_r - ev.chi, rot_error(ev.R, R_r)])
            V = 0.5 * ed @ ed + 0.5 * e @ Kp @ e  # V1 of (3.52)
            assert V <= V_prev * (1 + 1e-9)
            V_prev = V
