"""Prescribed motion of obstacles: ``HalfPlane(..., velocity=v, amplitude=a, ...)``.

A conveyor belt (tangential surface velocity) and a moving wall (normal velocity, boundary
``p(t) = p0 + v t``) enter the step problem as the known term of the contact velocity
``γ = Wᵀu − v``. Checked against the analytic answers: a box put on a belt accelerates at
``μ g`` until it moves with the belt at ``t = v / (μ g)`` and then sticks; a ball hit by a
wall approaching at ``V`` leaves with its relative velocity reversed and scaled by ``e``:
at ``-V - e (u0 + V)`` from ``u0`` (``(1 + e) V`` from rest). A table shaken as
``a sin(ω t)``: up and down below ``a ω² = g`` a box rides on it (its midpoints on the
table to round-off), above it the box leaves where the table's acceleration passes ``-g``;
sideways the box sticks below ``a ω² = μ g`` and slips from the phase where it passes it.
"""

import math

import numpy as np
import pytest

from nsmb.model import Box, Contact, Disk, HalfPlane, Model, RigidBody, State
from nsmb.simulate import simulate

G0 = 9.81


def test_box_on_a_belt_accelerates_at_mu_g_then_sticks():
    vb, mu, m = 1.0, 0.5, 1.0
    a, b = 0.1, 0.05
    box = RigidBody("box", m, m * (4 * a * a + 4 * b * b) / 12.0, Box(a, b))
    belt = HalfPlane("belt", velocity=(vb, 0.0))
    model = Model(bodies=(box,), obstacles=(belt,), contacts=(Contact("box", "belt", mu=mu),),
                  gravity=(0.0, -G0))
    h = 1e-3
    tr = simulate(model, State(0.0, [0.0, b, 0.0], [0.0, 0.0, 0.0]), h=h, t_final=0.5)
    assert tr.n_unconverged == 0
    ts = vb / (mu * G0)
    vx = tr.u[:, 0]
    slip = tr.t[1:] < ts - h
    # sliding: the friction force μ m g forward, a constant acceleration (exact per step)
    assert vx[1:][slip] == pytest.approx(mu * G0 * tr.t[1:][slip], abs=1e-9)
    # the step that reaches the belt speed is at most one step late; then it sticks
    stick = tr.t > ts + h
    assert np.abs(vx[stick] - vb).max() < 1e-9
    k = int(np.argmax(vx >= vb - 1e-9))
    assert abs(tr.t[k] - ts) <= h
    # the box neither lifts nor tilts, and the belt (a tangential velocity) does not move it
    # up: the normal row is unchanged
    assert np.abs(tr.q[:, 1] - b).max() < 1e-9
    assert np.abs(tr.q[:, 2]).max() < 1e-9


@pytest.mark.parametrize("e, u0", [(1.0, 0.0), (0.5, 0.0), (0.0, 0.0), (0.8, 1.5)])
def test_ball_hit_by_an_approaching_wall_bounces_with_the_relative_velocity(e, u0):
    V, r, x_wall = 2.0, 0.1, 0.5
    ball = RigidBody("ball", 1.0, 0.4 * r * r, Disk(r))
    # the wall x = x_wall - V t moving left, outward normal -x; no gravity
    wall = HalfPlane("wall", point=(x_wall, 0.0), normal=(-1.0, 0.0), velocity=(-V, 0.0))
    model = Model(bodies=(ball,), obstacles=(wall,), contacts=(Contact("ball", "wall", e_N=e),),
                  gravity=(0.0, 0.0))
    h = 1e-4
    tr = simulate(model, State(0.0, [0.0, 0.0, 0.0], [u0, 0.0, 0.0]), h=h, t_final=0.5)
    t_hit = (x_wall - r) / (V + u0)
    before = tr.t < t_hit - 2 * h
    assert np.all(tr.u[before, 0] == u0)
    after = tr.t > t_hit + 2 * h
    # Newton's law on the relative normal velocity γ = −u_x − V (normal −x, wall speed
    # n·v = V): γ_A = −(u0 + V), γ_E = e (u0 + V), so the ball leaves at
    # u_x = −V − e (u0 + V)
    assert tr.u[after, 0] == pytest.approx(-V - e * (u0 + V), rel=1e-9)
    # the gap to the moving wall never goes (beyond a step's approach) negative
    xw = x_wall - V * tr.t
    gap = xw - tr.q[:, 0] - r
    assert gap.min() > -(V + u0) * h
    if e == 0.0:
        # plastic: the ball rides on the wall
        assert np.abs(gap[after]).max() < V * h


def test_moving_half_plane_validation():
    with pytest.raises(ValueError, match="velocity"):
        HalfPlane("belt", velocity=(1.0, math.nan))
    ball = RigidBody("ball", 1.0, 0.004, Disk(0.1))
    model = Model(bodies=(ball,), obstacles=(HalfPlane("belt", velocity=(1.0, 0.0)),),
                  contacts=(Contact("ball", "belt"),))
    with pytest.raises(ValueError, match="projection"):
        simulate(model, State(0.0, [0, 0.1, 0], [0, 0, 0]), h=1e-3, t_final=0.01,
                 projection=True)
    from nsmb.model import CompliantContact
    with pytest.raises(ValueError, match="velocity"):
        Model(bodies=(ball,), obstacles=(HalfPlane("belt", velocity=(1.0, 0.0)),),
              compliant=(CompliantContact("ball", "belt", k=1e4),))


def secant(a: float, w: float, t0: float, h: float) -> np.ndarray:
    """The table's velocity over the steps that the engine imposes, ``(p(t_M + h) −
    p(t_M))/h`` for the midpoints ``t_M`` in ``t0`` (``p = a sin(ω t)``)."""
    return a * (np.sin(w * (t0 + h)) - np.sin(w * t0)) / h


def shaking_table(direction: str, a: float, w: float, h: float, mu: float = 0.5):
    """A 1 kg box (0.2 × 0.1 m) resting on a table shaken along ``direction`` ("y": up and
    down, "x": sideways) as ``a sin(ω t)``; rigid, plastic contact (``e_N = 0``). It starts
    on the table moving with it: its velocity the table's over ``[−h/2, h/2]``, so its
    first midpoint is on the table."""
    amp = (0.0, a) if direction == "y" else (a, 0.0)
    table = HalfPlane("table", amplitude=amp, angular_frequency=w)
    box = RigidBody("box", 1.0, (0.2**2 + 0.1**2) / 12, Box(0.1, 0.05))
    model = Model(bodies=(box,), obstacles=(table,), contacts=(Contact("box", "table", mu=mu),))
    v0 = float(secant(a, w, -0.5 * h, h))
    u0 = [0.0, v0, 0.0] if direction == "y" else [v0, 0.0, 0.0]
    return model, State(0.0, [0.0, 0.05, 0.0], u0)


def test_box_rides_a_table_shaken_gently_up_and_down():
    """``a ω² < g``: the table never pulls away faster than gravity, the box stays on it.
    Each step's end velocity is the table's over the step, ``u_E = (p(t_M + h) − p(t_M))/h``
    (the rigid row imposes ``γ_N = 0`` on the contact's relative velocity), so the box's
    midpoint is on the table, ``a sin(ω t_M)``, to round-off, and the two corners carry
    ``m (g h + Δu)``: the weight plus the table's push."""
    a, w, h = 0.01, 20.0, 1e-3  # a ω² = 4 m/s² < g
    model, s0 = shaking_table("y", a, w, h)
    tr = simulate(model, s0, h=h, t_final=1.0)
    t, q, u = np.asarray(tr.t), np.asarray(tr.q), np.asarray(tr.u)
    tm = t[:-1] + 0.5 * h
    # the solver's tolerance (1e-9) on impulses of 1e-2 N s: 1e-9 m/s on the 1 kg box
    np.testing.assert_allclose(u[1:, 1], secant(a, w, tm, h), rtol=0, atol=1e-8)
    y_mid = q[:-1, 1] + 0.5 * h * u[:-1, 1]
    # each step's velocity error (the tolerance, 1e-9 m/s) moves the next midpoint by h
    # times it: at most 1e-9 m over the 1000 steps (3.4e-11 m measured)
    np.testing.assert_allclose(y_mid - 0.05, a * np.sin(w * tm), rtol=0, atol=1e-9)
    LN = np.asarray(tr.lambda_n).sum(axis=1)
    np.testing.assert_allclose(LN, G0 * h + np.diff(u[:, 1]), rtol=0, atol=1e-8)
    assert LN.min() > 0.5 * G0 * h and np.all(np.asarray(tr.status) == 0)


def test_box_leaves_a_table_shaken_hard_when_its_acceleration_passes_minus_g():
    """``a ω² > g``: the box lifts off when the table's acceleration ``-a ω² sin(ω t)``
    first falls below ``-g``, at ``t* = arcsin(g / (a ω²)) / ω``, within a step (the
    discrete acceleration of the secants is the second difference of ``p``)."""
    a, w, h = 0.01, 40.0, 1e-4  # a ω² = 16 m/s²
    model, s0 = shaking_table("y", a, w, h)
    tr = simulate(model, s0, h=h, t_final=0.05)
    LN = np.asarray(tr.lambda_n).sum(axis=1)
    t_star = math.asin(G0 / (a * w * w)) / w
    k = int(np.flatnonzero(LN == 0.0)[0])  # the first step without a contact impulse
    assert abs(k * h - t_star) <= 2 * h
    assert np.all(LN[:k] > 0.0)


@pytest.mark.parametrize("a_w2", [3.0, 6.0])
def test_box_on_a_table_shaken_sideways_sticks_below_mu_g_and_slips_above(a_w2):
    """Sideways ``a sin(ω t)`` with ``μ g = 4.9 m/s²``: at ``a ω² = 3`` the box moves with the
    table; at 6 it slips once the friction the table must supply, ``m a ω² |sin(ω t)|``,
    passes ``μ m g``: at ``t* = arcsin(μ g / (a ω²)) / ω``, then the friction impulse is
    ``μ Λ_N`` on the cone's rim."""
    w, h, mu = 20.0, 1e-4, 0.5
    a = a_w2 / w**2
    model, s0 = shaking_table("x", a, w, h, mu=mu)
    tr = simulate(model, s0, h=h, t_final=0.1)
    t, u = np.asarray(tr.t), np.asarray(tr.u)
    rel = u[1:, 0] - secant(a, w, t[:-1] + 0.5 * h, h)
    LN = np.asarray(tr.lambda_n).sum(axis=1)
    LT = np.asarray(tr.lambda_t).sum(axis=1)
    # no vertical motion: the weight per step, to the solver tolerance 1e-9 N s
    np.testing.assert_allclose(LN, G0 * h, rtol=0, atol=1e-9)
    if a_w2 < mu * G0:
        assert np.abs(rel).max() < 1e-8
    else:
        slip = np.abs(rel) > 1e-7
        k = int(np.flatnonzero(slip)[0])
        assert abs(k * h - math.asin(mu * G0 / a_w2) / w) <= 2 * h
        np.testing.assert_allclose(np.abs(LT[slip]), mu * LN[slip], rtol=1e-6)


def test_oscillating_half_plane_validation():
    with pytest.raises(ValueError, match="angular_frequency"):
        HalfPlane("table", amplitude=(0.0, 0.01))
    with pytest.raises(ValueError, match="amplitude"):
        HalfPlane("table", amplitude=(0.0, math.inf), angular_frequency=1.0)
    with pytest.raises(ValueError, match="phase"):
        HalfPlane("table", amplitude=(0.0, 0.01), angular_frequency=1.0, phase=math.nan)
    model, s0 = shaking_table("y", 0.01, 20.0, 1e-3)
    with pytest.raises(ValueError, match="amplitude"):
        simulate(model, s0, h=1e-3, t_final=0.01, projection=True)
