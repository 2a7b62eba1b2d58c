"""Analytic checks of block-incline, disk-incline, Newton's cradle; energy; convergence in h."""

import math

import numpy as np
import pytest

from nsmb.studies import run_scene


def downslope(tr, theta_deg):
    t = math.radians(theta_deg)
    d = tr.q[:, :2] - tr.q[0, :2]
    return -(d @ np.array([math.cos(t), math.sin(t)]))


@pytest.mark.parametrize("mu,theta", [(0.5, 20.0), (0.364, 20.0), (0.8, 38.0)])
def test_block_sticks_when_tan_theta_le_mu(mu, theta):
    assert math.tan(math.radians(theta)) <= mu
    tr = run_scene("block-incline", {"mu": mu, "theta_deg": theta}, h=1e-3, t_final=1.0)
    assert np.abs(tr.q - tr.q[0]).max() < 1e-9
    assert tr.n_unconverged == 0
    # sticking friction stays inside the cone, strictly
    ln, lt = tr.lambda_n.sum(1), tr.lambda_t.sum(1)
    assert np.all(np.abs(lt) <= mu * ln + 1e-12)


@pytest.mark.parametrize("mu,theta", [(0.5, 30.0), (0.2, 30.0), (0.0, 45.0)])
def test_block_slides_with_analytic_acceleration(mu, theta):
    tr = run_scene("block-incline", {"mu": mu, "theta_deg": theta}, h=1e-3, t_final=1.0)
    t = math.radians(theta)
    a = 9.81 * (math.sin(t) - mu * math.cos(t))
    s = downslope(tr, theta)
    assert s[-1] == pytest.approx(0.5 * a * tr.t[-1] ** 2, rel=1e-9)
    assert abs(tr.q[-1, 2] - tr.q[0, 2]) < 1e-9          # no tipping
    assert tr.n_unconverged == 0


def test_disk_rolls_or_slides():
    g = 9.81
    roll = run_scene("disk-incline", {"mu": 0.3, "theta_deg": 30.0}, h=1e-3, t_final=1.0)
    t = math.radians(30.0)
    assert downslope(roll, 30.0)[-1] == pytest.approx(0.5 * (2 / 3) * g * math.sin(t), rel=1e-6)
    r = roll.metadata["parameters"]["r"]
    # rolling without slip: down-slope speed = r omega (omega > 0 rolling towards -x)
    v = -(roll.u[-1, :2] @ np.array([math.cos(t), math.sin(t)]))
    assert v == pytest.approx(r * roll.u[-1, 2], rel=1e-6)
    slide = run_scene("disk-incline", {"mu": 0.1, "theta_deg": 30.0}, h=1e-3, t_final=1.0)
    a = g * (math.sin(t) - 0.1 * math.cos(t))
    assert downslope(slide, 30.0)[-1] == pytest.approx(0.5 * a, rel=1e-6)
    assert not any(e["type"] == "slip_to_stick" for e in slide.events)


def test_newtons_cradle_touching_and_with_gaps():
    tr = run_scene("newtons-cradle", {"gap": 0.0, "e": 1.0}, h=1e-4, t_final=0.05)
    assert tr.u[-1, ::3] == pytest.approx([-1 / 3, 2 / 3, 2 / 3], abs=1e-9)
    tr = run_scene("newtons-cradle", {"gap": 1e-3, "e": 1.0}, h=1e-4, t_final=0.1)
    assert tr.u[-1, ::3] == pytest.approx([0.0, 0.0, 1.0], abs=1e-9)
    E = tr.kinetic_energy()
    assert E[-1] == pytest.approx(E[0], rel=1e-9)


@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
def test_kinetic_energy_never_increases_over_impacts(e):
    tr = run_scene("newtons-cradle", {"n": 4, "gap": 2e-3, "e": e}, h=1e-4, t_final=0.1)
    T = tr.kinetic_energy()
    assert np.all(np.diff(T) <= 1e-12 * T[0])


def test_passive_frictional_energy_never_increases():
    tr = run_scene("block-incline", {"mu": 0.3, "theta_deg": 30.0}, h=1e-3, t_final=0.5)
    E = tr.energy()
    assert np.all(np.diff(E) <= 1e-12)
    assert E[-1] < E[0] - 1e-3           # friction dissipates
    tr = run_scene("disk-incline", {"mu": 0.1, "theta_deg": 30.0}, h=1e-3, t_final=0.5)
    assert np.all(np.diff(tr.energy()) <= 1e-12)


def test_first_order_convergence_in_h():
    """Rest (Zeno) time of the bouncing ball converges like O(h) (Moreau is first order)."""
    p = {"e": 0.5}
    tinf = math.sqrt(2 / 9.81) * (1 + 0.5) / (1 - 0.5)
    errs = []
    for h in (4e-3, 2e-3, 1e-3, 5e-4):
        tr = run_scene("bouncing-ball", p, h=h, t_final=2.5)
        y = tr.q[:, 1] - 0.1
        above = np.nonzero(y > 10 * 9.81 * h * h)[0]
        errs.append(abs(tr.t[above[-1]] - tinf))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates > 0.5) and np.mean(rates) == pytest.approx(1.0, abs=0.35), (errs, rates)
