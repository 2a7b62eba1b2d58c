"""Force elements of the planar model (:class:`nsmb.model.Spring`, :class:`JointSpring`).

Checked against analytic answers: the period ``2π sqrt(m/k)`` and the decay rate ``d/2m``
of a mass on a spring, the equilibrium of a joint spring against gravity and of a pendulum
hung from a spring, second order of the midpoint scheme and of the θ-method (θ = 1/2) in
``h``, and the energy of an undamped spring pendulum.
"""

import math

import numpy as np
import pytest

from nsmb.forces import flat_smooth_forces
from nsmb.model import (
    ChainBody,
    Disk,
    JointSpring,
    Model,
    RigidBody,
    Spring,
    State,
)
from nsmb.robots.planar import planar_rr
from nsmb.simulate import simulate

G0 = 9.81


def _mass_on_spring(k=100.0, d=0.0, m=2.0, x0=0.1, g=0.0):
    body = RigidBody("m", m, 0.01, Disk(0.05))
    model = Model(bodies=(body,), forces=(Spring("world", "m", k=k, d=d),), gravity=(0.0, -g))
    return model, State(0.0, [x0, 0.0, 0.0], [0.0, 0.0, 0.0])


def _exact_x(t, k, d, m, x0):
    """Damped oscillator ``m x'' + d x' + k x = 0``, ``x(0) = x0``, ``x'(0) = 0``."""
    a = d / (2 * m)
    w = math.sqrt(k / m - a * a)
    return x0 * np.exp(-a * t) * (np.cos(w * t) + a / w * np.sin(w * t))


def test_mass_on_spring_has_period_two_pi_sqrt_m_over_k():
    k, m, x0 = 100.0, 2.0, 0.1
    model, s0 = _mass_on_spring(k=k, m=m, x0=x0)
    T = 2 * math.pi * math.sqrt(m / k)
    h = T / 2000
    tr = simulate(model, s0, h=h, t_final=3 * T)
    x = tr.q[:, 0]
    # upward zero crossings of the velocity (minima of x): spaced by one period
    v = tr.u[:, 0]
    idx = np.nonzero((v[:-1] < 0) & (v[1:] >= 0))[0]
    tc = tr.t[idx] + h * (-v[idx]) / (v[idx + 1] - v[idx])
    assert np.diff(tc) == pytest.approx(T, rel=1e-5)
    # the whole motion: midpoint error O((ω h)²) ≈ 1e-5 of the amplitude
    assert np.max(np.abs(x - _exact_x(tr.t, k, 0.0, m, x0))) < 2e-4 * x0


@pytest.mark.parametrize("scheme, order", [("midpoint", 1), ("theta", 2)])
def test_damped_spring_decays_at_d_over_2m(scheme, order):
    # the midpoint scheme evaluates h at (q_M, u_A): the damping force is explicit in u, so
    # the damped motion converges at first order; the θ-method (θ = 1/2) takes C = dh/du
    # into its iteration matrix (trapezoidal damping) and converges at second order
    k, d, m, x0 = 100.0, 0.8, 2.0, 0.1
    model, s0 = _mass_on_spring(k=k, d=d, m=m, x0=x0)
    errs = []
    for h in (1e-3, 5e-4, 2.5e-4):
        tr = simulate(model, s0, h=h, t_final=5.0, scheme=scheme)
        x = tr.q[:, 0]
        errs.append(np.max(np.abs(x - _exact_x(tr.t, k, d, m, x0))))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(np.abs(ratios - 2 ** order) < 0.25 * 2 ** order), (errs, ratios)
    # successive maxima shrink by exp(-d/2m · T_d): the rate to the scheme's accuracy
    # (errs[-1] relative to the amplitude, 1e-4 and below)
    i = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[0] + 1
    rate = -np.diff(np.log(x[i])) / np.diff(tr.t[i])
    assert rate == pytest.approx(d / (2 * m), rel=1e-3)


def test_spring_is_along_the_line_of_the_points_with_the_rest_length():
    # a body point off the centre: the spring pulls along the line and gives a moment
    body = RigidBody("b", 1.0, 0.1)
    sp = Spring("world", "b", a_point=(0.0, 1.0), b_point=(0.2, 0.0), k=50.0, d=3.0,
                rest_length=0.5)
    model = Model(bodies=(body,), forces=(sp,), gravity=(0.0, 0.0))
    q = np.array([0.3, -0.4, 0.7])
    u = np.array([0.2, -0.1, 0.5])
    hq, _ = flat_smooth_forces(model.flatten(), q, u)
    c, s = math.cos(q[2]), math.sin(q[2])
    r = np.array([0.2 * c, 0.2 * s])
    p = q[:2] + r
    dvec = p - np.array([0.0, 1.0])
    ell = np.linalg.norm(dvec)
    n = dvec / ell
    vp = u[:2] + u[2] * np.array([-r[1], r[0]])
    f = 50.0 * (ell - 0.5) + 3.0 * n @ vp
    F = -f * n  # on b
    expect = np.array([F[0], F[1], r[0] * F[1] - r[1] * F[0]])
    assert hq == pytest.approx(expect, rel=1e-12, abs=1e-12)


def test_pendulum_hung_from_a_spring_rests_at_mg_over_k_and_swings_at_its_length():
    k, m, L0 = 200.0, 1.5, 0.3
    d = 2.0 * math.sqrt(k * m)  # critical radial damping: the bounce dies in ~1 s
    Leq = L0 + m * G0 / k
    body = RigidBody("bob", m, 0.01)
    model = Model(bodies=(body,), forces=(Spring("world", "bob", k=k, d=d, rest_length=L0),),
                  gravity=(0.0, -G0))
    # released straight below at the rest length: it settles at the static stretch m g / k
    tr = simulate(model, State(0.0, [0.0, -L0, 0.0], [0.0, 0.0, 0.0]), h=1e-3, t_final=10.0)
    assert tr.q[-1, 0] == 0.0
    assert -tr.q[-1, 1] == pytest.approx(Leq, rel=1e-9)
    # released 0.01 rad aside: the damping acts along the spring only, so the swing keeps
    # its amplitude and has the simple pendulum's period 2π sqrt(L_eq / g) (the finite
    # amplitude changes it by θ0²/16 ≈ 6e-6, the swing's centrifugal stretch by ~1e-4)
    th0 = 0.01
    s0 = State(0.0, [Leq * math.sin(th0), -Leq * math.cos(th0), 0.0], [0.0, 0.0, 0.0])
    h = 1e-4
    tr = simulate(model, s0, h=h, t_final=8.0)
    x = tr.q[:, 0]
    idx = np.nonzero((x[:-1] > 0) & (x[1:] <= 0))[0]
    tc = tr.t[idx] + h * x[idx] / (x[idx] - x[idx + 1])
    assert np.diff(tc) == pytest.approx(2 * math.pi * math.sqrt(Leq / G0), rel=1e-3)
    assert np.abs(x).max() == pytest.approx(Leq * th0, rel=1e-3)


def _arm(q0s, k, d):
    arm = planar_rr()
    model = Model(bodies=(ChainBody("arm", arm),),
                  forces=tuple(JointSpring("arm", j, k=k, d=d, q0=q0s[j]) for j in range(2)),
                  gravity=(0.0, -float(arm.gravity)))
    return arm, model


def test_joint_spring_holds_the_arm_at_its_static_equilibrium():
    # d = 0.5 N m s: the explicit damping of the midpoint step is stable for the arm's
    # smallest inertia, h d / 0.007 kg m² = 0.07 < 2, and decays the motion by e^-20 in 40 s
    kj = 20.0
    arm, model = _arm((0.0, 0.0), k=kj, d=0.5)
    tr = simulate(model, State(0.0, [-1.0, 0.3], [0.0, 0.0]), h=1e-3, t_final=40.0)
    q = tr.q[-1]
    assert np.abs(tr.u[-1]).max() < 1e-7
    # at rest the spring torques balance gravity: h(q, 0) without springs = k q
    bare = Model(bodies=(ChainBody("arm", arm),), gravity=model.gravity)
    hg, _ = flat_smooth_forces(bare.flatten(), q, np.zeros(2))
    assert kj * q == pytest.approx(hg, rel=1e-6, abs=1e-7)
    # and gravity's torque is not zero there (the spring carries a load)
    assert np.abs(hg).max() > 1.0


def _spring_pendulum(d=0.0):
    body = RigidBody("bob", 1.0, 0.02)
    model = Model(bodies=(body,), forces=(Spring("world", "bob", b_point=(0.1, 0.0), k=80.0,
                                                 d=d, rest_length=0.4),), gravity=(0.0, -G0))
    return model, State(0.0, [0.35, -0.3, 0.4], [0.0, 0.5, 1.0])


def _energy(model, q, u):
    sp = model.forces[0]
    c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
    px = q[:, 0] + sp.b_point[0] * c
    py = q[:, 1] + sp.b_point[0] * s
    ell = np.hypot(px, py)
    b = model.bodies[0]
    return (0.5 * b.mass * (u[:, 0] ** 2 + u[:, 1] ** 2) + 0.5 * b.inertia * u[:, 2] ** 2
            + b.mass * G0 * q[:, 1] + 0.5 * sp.k * (ell - sp.rest_length) ** 2)


@pytest.mark.parametrize("scheme", ["midpoint", "theta"])
def test_second_order_in_h_and_energy_is_conserved(scheme):
    model, s0 = _spring_pendulum()
    T = 1.0
    ref = simulate(model, s0, h=T / 8000, t_final=T, scheme=scheme)
    errs, drifts = [], []
    for n in (500, 1000, 2000):
        tr = simulate(model, s0, h=T / n, t_final=T, scheme=scheme)
        errs.append(np.abs(tr.q[-1] - ref.q[-1]).max())
        E = _energy(model, tr.q, tr.u)
        drifts.append(np.abs(E - E[0]).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 3.5) & (ratios < 4.5)), (errs, ratios)
    # no damping: the energy error is O(h²) and bounded (no secular drift)
    E0 = _energy(model, s0.q[None], s0.u[None])[0]
    assert drifts[-1] < 1e-4 * abs(E0) + 1e-5
    assert drifts[0] / drifts[-1] > 3.0


@pytest.mark.parametrize("kw, field", [
    ({"k": -1.0}, "k"), ({"d": float("nan")}, "d"), ({"rest_length": -0.1}, "rest_length"),
    ({"a_point": (1.0,)}, "a_point"),
])
def test_spring_bad_input_names_the_field(kw, field):
    with pytest.raises(ValueError, match=field):
        Spring("world", "b", **kw)


def test_spring_and_joint_spring_bad_references():
    body = RigidBody("b", 1.0, 0.1)
    with pytest.raises(ValueError, match="a and b"):
        Spring("b", "b")
    with pytest.raises(ValueError, match="world"):
        Model(bodies=(body,), forces=(Spring("world", "world"),))
    with pytest.raises(ValueError, match="nobody"):
        Model(bodies=(body,), forces=(Spring("world", "nobody"),))
    with pytest.raises(ValueError, match="chain body"):
        Model(bodies=(body,), forces=(JointSpring("b", 0, k=1.0),))
    with pytest.raises(ValueError, match="joint"):
        JointSpring("arm", -1)
    with pytest.raises(ValueError, match="joint must be < 2"):
        Model(bodies=(ChainBody("arm", planar_rr()),), forces=(JointSpring("arm", 2, k=1.0),),
              gravity=(0.0, -float(planar_rr().gravity)))
    with pytest.raises(ValueError, match="q0"):
        JointSpring("arm", 0, q0=float("inf"))
