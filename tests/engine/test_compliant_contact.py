"""Compliant (Kelvin–Voigt) contacts as rows of the step problem, with Coulomb friction.

A :class:`nsmb.model.Contact` with a finite stiffness ``k`` carries the force
``max(0, k δ + d δ̇)`` evaluated at the end of the step; its tangential row is the same
Coulomb law as a rigid contact's. Checked against analytic answers (static deflection, stick
and slide on an incline), against the explicit smooth-force model :class:`CompliantContact`
(frictionless), against the rigid limit, and against the plain-numpy reference step.
"""

import math

import numpy as np
import pytest

from nsmb.model import Box, CompliantContact, Contact, Disk, HalfPlane, Model, RigidBody, State
from nsmb.simulate import simulate
from tests.engine.reference_step import reference_run

G0 = 9.81


def _ball(contact, r=0.1, m=1.0, y0=None, v0=0.0):
    ball = RigidBody("ball", m, 0.4 * m * r * r, Disk(r))
    kw = {"contacts": (contact,)} if isinstance(contact, Contact) else {"compliant": (contact,)}
    model = Model(bodies=(ball,), obstacles=(HalfPlane("ground"),), gravity=(0.0, -G0), **kw)
    return model, State(0.0, [0.0, r if y0 is None else y0, 0.0], [0.0, v0, 0.0])


def _block_on_incline(theta, mu, k, d, m=1.0):
    a, b = 0.1, 0.05
    block = RigidBody("block", m, m * (4 * a * a + 4 * b * b) / 12.0, Box(a, b))
    plane = HalfPlane.incline("incline", theta)
    model = Model(bodies=(block,), obstacles=(plane,),
                  contacts=(Contact("block", "incline", mu=mu, k=k, d=d),), gravity=(0.0, -G0))
    c = b * np.asarray(plane.normal)
    return model, State(0.0, [c[0], c[1], theta], [0.0, 0.0, 0.0])


def test_static_deflection_is_mg_over_k_and_every_step_solved():
    k, m = 1e4, 1.0
    d = 2.0 * 0.5 * math.sqrt(k * m)  # damping ratio 0.5: settles in ~0.1 s
    model, s0 = _ball(Contact("ball", "ground", k=k, d=d), m=m)
    tr = simulate(model, s0, h=1e-3, t_final=1.0)
    assert np.all(tr.status == 0) and tr.residual.max() <= 1e-9
    r = 0.1
    # at rest the implicit force balance is exact: k δ = m g
    assert r - tr.q[-1, 1] == pytest.approx(m * G0 / k, rel=1e-9)
    assert tr.lambda_n[-1, 0] == pytest.approx(m * G0 * 1e-3, rel=1e-9)
    assert abs(tr.u[-1, 1]) < 1e-12


def test_converges_at_first_order_to_the_explicit_kelvin_voigt_solution():
    # a 1 m/s drop onto k = 1e4 N/m, d = 20 N s/m: a 1 cm deep, 31 ms contact, then flight.
    # The explicit smooth force (CompliantContact, midpoint) and the compliant row (force at
    # the step's end: unconditionally stable, first order) converge to the same motion.
    k, d, T = 1e4, 20.0, 0.06

    def run(kind, h):
        c = kind("ball", "ground", k=k, d=d)
        return simulate(*_ball(c, y0=0.1, v0=-1.0), h=h, t_final=T)

    ref_row, ref_force = run(Contact, 1e-5), run(CompliantContact, 1e-5)
    assert abs(ref_row.q[-1, 1] - ref_force.q[-1, 1]) < 2e-5
    errs = [abs(run(Contact, h).u[-1, 1] - ref_force.u[-1, 1]) for h in (2e-4, 1e-4)]
    assert errs[0] < 0.012  # of a 0.45 m/s rebound
    assert errs[0] / errs[1] == pytest.approx(2.0, rel=0.15)


def test_undamped_bounce_never_gains_energy():
    # d = 0: the continuous contact is elastic; the end-of-step force can only dissipate
    losses = []
    for h in (1e-4, 5e-5):
        tr = simulate(*_ball(Contact("ball", "ground", k=1e5), y0=0.1, v0=-1.0), h=h,
                      t_final=0.05)
        energy = 0.5 * tr.u[:, 1] ** 2 + G0 * tr.q[:, 1] + 0.5 * 1e5 * np.maximum(
            0.1 - tr.q[:, 1], 0.0) ** 2
        assert np.all(tr.status == 0)
        assert np.all(np.diff(energy) <= 1e-12)
        assert np.all(tr.lambda_n >= 0.0)  # no adhesion
        losses.append((energy[0] - energy[-1]) / 0.5)  # of the impact kinetic energy
    # the bounce (≈ 10 ms of contact) loses 5 % at h = 1e-4, halving with h
    assert losses[0] < 0.06
    assert losses[0] / losses[1] == pytest.approx(2.0, rel=0.1)


@pytest.mark.parametrize("theta_deg,mu", [(20.0, 0.5), (30.0, 0.2)])
def test_compliant_block_sticks_or_slides_as_coulomb_says(theta_deg, mu):
    th = math.radians(theta_deg)
    k, m = 1e5, 1.0
    d = 2.0 * math.sqrt(k * m / 2.0)  # critically damped per corner
    model, s0 = _block_on_incline(th, mu, k, d, m)
    h, T = 1e-3, 0.6
    tr = simulate(model, s0, h=h, t_final=T)
    assert np.all(tr.status == 0) and tr.residual.max() <= 1e-9
    t_dir = np.array([math.cos(th), math.sin(th)])
    v_t = tr.u[:, :2] @ t_dir
    if math.tan(th) <= mu:  # sticks: exactly zero tangential velocity after the transient
        assert np.abs(v_t[int(0.3 / h):]).max() < 1e-9
    else:
        a = -G0 * (math.sin(th) - mu * math.cos(th))
        acc = np.diff(v_t[int(0.3 / h):]) / h
        assert acc == pytest.approx(np.full_like(acc, a), abs=1e-6)
    # friction bound: |Λ_T| <= μ Λ_N at every step
    assert np.all(np.abs(tr.lambda_t) <= mu * tr.lambda_n + 1e-12)


def test_stiff_limit_approaches_the_rigid_contact():
    th, mu = math.radians(30.0), 0.2
    rigid = simulate(*_block_on_incline(th, mu, math.inf, 0.0), h=1e-3, t_final=0.3)
    devs = []
    for k in (1e5, 1e6, 1e7):
        tr = simulate(*_block_on_incline(th, mu, k, 2.0 * math.sqrt(k / 2.0)), h=1e-3,
                      t_final=0.3)
        devs.append(np.abs(tr.q[:, :2] - rigid.q[:, :2]).max())
    assert devs[0] > devs[1] > devs[2]
    assert devs[2] < 5e-6


def test_compiled_loop_matches_the_reference_step():
    th = math.radians(30.0)
    model, s0 = _block_on_incline(th, 0.2, 1e5, 300.0)
    h, n = 1e-3, 60
    tr = simulate(model, s0, h=h, t_final=n * h)
    Q, U, LN, LT = reference_run(model, s0, h, n)
    assert tr.q == pytest.approx(Q, abs=1e-9)
    assert tr.u == pytest.approx(U, abs=1e-8)
    assert tr.lambda_n == pytest.approx(LN, abs=1e-9)
    assert tr.lambda_t == pytest.approx(LT, abs=1e-9)


@pytest.mark.parametrize("kw,msg", [({"k": 0.0}, "k must be > 0"),
                                    ({"k": -1.0}, "k must be > 0"),
                                    ({"k": float("nan")}, "k must be > 0"),
                                    ({"k": 1e4, "d": -1.0}, "d must be"),
                                    ({"d": 1.0}, "d must be 0 for a rigid"),
                                    ({"k": 1e4, "e_N": 0.5}, "e_N must be 0 for a compliant")])
def test_bad_compliance_is_a_clear_error(kw, msg):
    with pytest.raises(ValueError, match=msg):
        Contact("ball", "ground", **kw)
