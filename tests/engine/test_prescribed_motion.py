"""Prescribed motion of obstacles: ``HalfPlane(..., velocity=v)``.

A conveyor belt (tangential surface velocity) and a moving wall (normal velocity, boundary
``p(t) = p0 + v t``) enter the step problem as the known term of the contact velocity
``γ = Wᵀu − v``. Checked against the analytic answers: a box put on a belt accelerates at
``μ g`` until it moves with the belt at ``t = v / (μ g)`` and then sticks; a ball hit by a
wall approaching at ``V`` leaves with its relative velocity reversed and scaled by ``e``:
at ``-V - e (u0 + V)`` from ``u0`` (``(1 + e) V`` from rest).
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
