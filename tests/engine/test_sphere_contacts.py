"""Sphere–sphere contacts of the spatial step (:class:`nsmb.spatial.SphereContact`) against
analytic answers: a head-on elastic impact exchanges the velocities; an oblique one between
free spheres keeps the momentum and the kinetic energy (e_N = 1, one frictionless contact);
a ball sliding off a fixed frictionless sphere feels N = m g (3 cos θ − 2 cos θ0), the
scheme converging to it at first order in h; a ball resting on
a fixed ball carries its weight there; bad input names the parameter.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nsmb.spatial import Frame, FreeBody, SpatialModel, SphereContact, simulate

G = 9.81
BALL = FreeBody.solid_sphere(1.0, 0.05)


def test_head_on_elastic_impact_exchanges_the_velocities():
    m = SpatialModel(bodies=(BALL, BALL), gravity=(0, 0, 0), contacts=(
        SphereContact(Frame.body(0), 0.05, Frame.body(1), 0.05, e_N=1.0),))
    r = simulate(m, m.state(body_x=[(0, 0, 0), (0.2, 0, 0)], body_v=[(1, 0, 0), (0, 0, 0)]),
                 h=1e-3, t_final=0.3)
    assert r.status == "ok" and r.unconverged_steps == 0
    np.testing.assert_allclose(r.u[-1, :3], 0.0, atol=1e-15)
    np.testing.assert_allclose(r.u[-1, 6:9], (1.0, 0.0, 0.0), atol=1e-15)


def test_oblique_elastic_impact_keeps_momentum_and_energy():
    m = SpatialModel(bodies=(BALL, FreeBody.solid_sphere(2.0, 0.05)), gravity=(0, 0, 0),
                     contacts=(SphereContact(Frame.body(0), 0.05, Frame.body(1), 0.05,
                                             e_N=1.0),))
    r = simulate(m, m.state(body_x=[(0, 0, 0), (0.2, 0.06, 0.02)],
                            body_v=[(1.0, 0.0, 0.0), (-0.2, 0.0, 0.0)]), h=1e-3, t_final=0.3)
    assert r.status == "ok" and r.unconverged_steps == 0
    assert r.lambda_n[:, 0].max() > 0  # they collided
    p = 1.0 * r.u[:, :3] + 2.0 * r.u[:, 6:9]
    np.testing.assert_allclose(p, np.broadcast_to(p[0], p.shape), rtol=0, atol=1e-15)
    ke = 0.5 * np.sum(r.u[:, :3] ** 2, axis=1) + 1.0 * np.sum(r.u[:, 6:9] ** 2, axis=1)
    # a frictionless contact exerts no moment (its lever arm r n is along the impulse: a
    # spin of round-off, 4e-15 rad/s), so the energy is the translational one; Newton's
    # e_N = 1 on one contact conserves it to round-off
    assert np.abs(r.u[:, 3:6]).max() < 1e-13 and np.abs(r.u[:, 9:12]).max() < 1e-13
    np.testing.assert_allclose(ke, ke[0], rtol=1e-14)
    assert abs(r.u[-1, 1]) > 0.05  # deflected sideways: the impact was oblique


def _normal_force_error(h, theta0=0.05, R=0.5, r=0.05):
    """Largest difference, over 10 ms windows while the ball is well on the sphere, between
    the mean recorded normal force Λ_N/h and N(θ) = m g (3 cos θ − 2 cos θ0), in m g."""
    top = SphereContact(Frame.body(0), r, Frame.world((0, 0, 0)), R)  # frictionless
    m = SpatialModel(bodies=(FreeBody.solid_sphere(1.0, r),), contacts=(top,))
    x0 = (R + r) * np.array([math.sin(theta0), 0.0, math.cos(theta0)])
    res = simulate(m, m.state(body_x=[x0]), h=h, t_final=1.5)
    assert res.status == "ok" and res.unconverged_steps == 0
    xm = res.q[:-1, :3] + 0.5 * h * res.u[:-1, :3]  # the midpoints, where the rows are
    c = xm[:, 2] / np.linalg.norm(xm, axis=1)
    on = np.flatnonzero(c > 2.0 / 3.0 * math.cos(theta0) + 0.05)  # before it leaves
    w = int(round(0.01 / h))
    k = (len(on) // w) * w
    lam = (res.lambda_n[on[:k], 0] / h).reshape(-1, w).mean(axis=1)
    N = (G * (3 * c[on[:k]] - 2 * math.cos(theta0))).reshape(-1, w).mean(axis=1)
    return float(np.abs(lam - N).max() / G)


def test_a_ball_sliding_off_a_frictionless_sphere_feels_the_analytic_normal_force():
    """Energy, m g (R + r)(cos θ0 − cos θ) = ½ m v², and the normal balance give
    N = m g (3 cos θ − 2 cos θ0) (zero, the ball leaves, at cos θ = 2/3 cos θ0). The
    velocity-level contact on a curved surface leaves the ball a step's drift off it now
    and then (1e-7 m), so single steps carry 0 or twice the impulse; averaged over 10 ms the
    force converges at first order: 0.95 % of m g at h = 1e-4, 0.24 % at 2.5e-5
    (measured)."""
    errs = [_normal_force_error(h) for h in (1e-4, 2.5e-5)]
    assert errs[0] < 1.5e-2 and errs[1] < 4e-3
    assert errs[0] / errs[1] > 3.0  # first order: h / 4 -> error / 4


def test_a_ball_resting_on_a_fixed_ball_carries_its_weight():
    top = SphereContact(Frame.body(0), 0.05, Frame.world((0, 0, 0)), 0.1, mu=0.5)
    m = SpatialModel(bodies=(BALL,), contacts=(top,))
    h = 1e-3
    r = simulate(m, m.state(body_x=[(0, 0, 0.15)]), h=h, t_final=2.0)
    assert r.status == "ok" and np.all(r.n_active == 1)
    np.testing.assert_allclose(r.lambda_n[:, 0], G * h, rtol=0, atol=1e-9)
    assert np.abs(r.q[:, :3] - r.q[0, :3]).max() < 1e-12  # balanced exactly on top


def test_bad_sphere_contacts_are_refused():
    with pytest.raises(ValueError, match="radius_b"):
        SphereContact(Frame.body(0), 0.05, Frame.body(1), -1.0)
    with pytest.raises(ValueError, match="mu"):
        SphereContact(Frame.body(0), 0.05, Frame.body(1), 0.05, mu=-1)
    with pytest.raises(ValueError, match="a must be"):
        SphereContact("body 0", 0.05, Frame.body(1), 0.05)
    with pytest.raises(ValueError, match="contacts\\[0\\].b"):
        SpatialModel(bodies=(BALL,), contacts=(
            SphereContact(Frame.body(0), 0.05, Frame.body(4), 0.05),))
