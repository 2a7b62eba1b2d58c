"""The spatial Moreau step (nsmb.spatial) on cases with analytic answers.

Kelvin–Voigt static deflection mg/s and unilaterality, free fall, torque-free rotation on SO(3),
a pendulum closed by a weld (period, closure drift O(h²)), a sphere on an incline (sliding:
a = g(sin θ − μ cos θ); rolling: a = 5/7 g sin θ), an independent solver (Clarabel) on the same
step problems, bad input → ValueError naming the parameter.
"""

import numpy as np
import pytest

from nsmb.robots.serial import SerialChain
from nsmb.spatial import (
    Frame,
    FreeBody,
    KelvinVoigtContact,
    PointContact,
    SpatialModel,
    Weld,
    simulate,
)
from nsmb.spatial.kinematics import quat_to_rot

G = 9.81


def _sphere_on_kv(k=1e4, d=200.0, z0=0.2, clamp=False):
    kv = KelvinVoigtContact(Frame.body(0), 0.1, (0, 0, 0), (0, 0, 1), stiffness=k, damping=d,
                            clamp=clamp)
    m = SpatialModel(bodies=(FreeBody.solid_sphere(1.0, 0.1),), kelvin_voigt=(kv,))
    return m, m.state(body_x=[(0, 0, z0)])


def test_kelvin_voigt_static_deflection_and_free_fall():
    m, s0 = _sphere_on_kv()
    r = simulate(m, s0, h=1e-4, t_final=1.5)
    assert r.status == "ok"
    # free fall until the sphere touches (z = 0.1): exact for constant gravity (midpoint)
    t_touch = np.sqrt(2 * 0.1 / G)
    pre = r.t[:-1] < t_touch - 1e-3
    np.testing.assert_allclose(r.q[:-1][pre, 2], 0.2 - 0.5 * G * r.t[:-1][pre] ** 2, atol=1e-12)
    assert np.all(r.kv_force[pre] == 0.0)  # unilateral: no force while separated
    # rest: static deflection m g / s (critically damped, d = 2 sqrt(k m))
    np.testing.assert_allclose(r.q[-1, 2], 0.1 - 1.0 * G / 1e4, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.kv_force[-1, 0], G, rtol=1e-6)


def test_kelvin_voigt_clamp_never_pulls():
    m, s0 = _sphere_on_kv(k=1e4, d=20.0, z0=0.1, clamp=True)
    s0.u[2] = -2.0  # hits the surface and rebounds: the damper would pull on the way out
    r = simulate(m, s0, h=1e-4, t_final=0.3)
    assert r.kv_force.min() >= 0.0
    m2, s2 = _sphere_on_kv(k=1e4, d=20.0, z0=0.1, clamp=False)
    s2.u[2] = -2.0
    assert simulate(m2, s2, h=1e-4, t_final=0.3).kv_force.min() < -1.0


def test_torque_free_rotation_is_exact_on_so3():
    # spin about a principal axis: R(t) = R_0 Exp(Ω t), no gyroscopic drift
    b = FreeBody(1.0, np.diag([1.0, 2.0, 3.0]))
    m = SpatialModel(bodies=(b,), gravity=(0, 0, 0))
    s0 = m.state(body_omega=[(0, 0, 7.0)])
    r = simulate(m, s0, h=1e-2, t_final=1.0)
    R = np.empty((3, 3))
    quat_to_rot(r.q[-1], 3, R)
    th = 7.0 * r.t[-1]
    Rz = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    np.testing.assert_allclose(R, Rz, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(r.q[:, 3:7], axis=1), 1.0, atol=1e-14)


def _welded_pendulum(q0=-np.pi / 2 + 0.05, off=0.0):
    """1-link arm (joint axis horizontal) with a ball welded to its tip; the weld point is
    ``off`` from the ball's centre (along the link), so the ball's centre is at ``L + off``."""
    from scipy.spatial.transform import Rotation

    from nsmb.robots import ee_pose

    base = np.eye(4)
    base[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    base[:3, 3] = (0, 0, 1)
    L, ml, mb, rb = 0.5, 0.2, 0.5, 0.05
    ch = SerialChain(a=[L], alpha=[0], d=[0], masses=[ml], com=[[-L / 2, 0, 0]],
                     inertia=[[1e-4, ml * L * L / 12, ml * L * L / 12]], base=base)
    m = SpatialModel(chains=(ch,), bodies=(FreeBody.solid_sphere(mb, rb),),
                     welds=(Weld(Frame.chain(0), Frame.body(0, (-off, 0, 0))),))
    T = ee_pose(ch, [q0])
    x, y, z, w = Rotation.from_matrix(T[:3, :3]).as_quat()
    s0 = m.state(chain_q=[[q0]], body_x=[T[:3, 3] + off * T[:3, 0]], body_quat=[[w, x, y, z]])
    Lb = L + off
    I_O = ml * L * L / 12 + ml * (L / 2) ** 2 + 0.4 * mb * rb**2 + mb * Lb**2
    period = 2 * np.pi * np.sqrt(I_O / (G * (ml * L / 2 + mb * Lb)))
    return m, s0, period


def _period(t, x):
    s = np.sign(x)
    i = np.nonzero(np.diff(s))[0]
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])  # linear interpolation
    return 2 * np.mean(np.diff(tc))


def test_weld_closed_pendulum_period_and_drift():
    m, s0, T0 = _welded_pendulum()
    drift = {}
    for h in (1e-3, 5e-4):
        r = simulate(m, s0, h=h, t_final=2.0)
        assert r.status == "ok" and r.unconverged_steps == 0
        assert r.residual.max() <= 1e-9
        drift[h] = r.drift.max(axis=0)
        # amplitude 0.05 rad: T = T0 (1 + θ0²/16 + …)
        assert abs(_period(r.t, r.q[:, 0] + np.pi / 2) / (T0 * (1 + 0.05**2 / 16)) - 1) < 2e-4
    # closure drift: bounded, second order in h (measured 9.7e-9 m and 2.4e-9 m). With the
    # default β = 1/2 the error left at q_E is (1 − β) g(q_M) + h²κ/8 = 3h²κ/8 (the midpoint
    # error is h²κ/(4β)), three times β = 1's h²κ/8 (3.2e-9 m): checked against a β = 1 run
    assert drift[1e-3][0] < 1.5e-8 and drift[1e-3][1] < 1e-12
    assert 3.0 < drift[1e-3][0] / drift[5e-4][0] < 5.0
    old = simulate(m, s0, h=1e-3, t_final=2.0, beta=1.0)
    assert 2.7 < drift[1e-3][0] / old.drift[:, 0].max() < 3.3


def test_weld_to_an_off_centre_body_point():
    # the ball hangs from a point on its surface: exercises the body-frame Jacobian
    # v_o = v − R Λ(r) Ω and the weld's rotation rows
    m, s0, T0 = _welded_pendulum(off=0.05)
    r = simulate(m, s0, h=5e-4, t_final=2.0)
    assert r.status == "ok" and r.unconverged_steps == 0
    assert abs(_period(r.t, r.q[:, 0] + np.pi / 2) / (T0 * (1 + 0.05**2 / 16)) - 1) < 2e-4
    # 3h²κ/8 with the default β = 1/2 (measured 2.44e-9 m; β = 1: h²κ/8 = 8.1e-10 m)
    assert r.drift[:, 0].max() < 3e-9 and r.drift[:, 1].max() < 1e-8


@pytest.mark.parametrize("theta_deg, mu", [(30.0, 0.1), (20.0, 0.3)])
def test_sphere_on_incline_slides_or_rolls(theta_deg, mu):
    th = np.deg2rad(theta_deg)
    n = np.array([-np.sin(th), 0, np.cos(th)])
    r0 = 0.1
    ct = PointContact(Frame.body(0), r0, (0, 0, 0), n, mu=mu)
    m = SpatialModel(bodies=(FreeBody.solid_sphere(1.0, r0),), contacts=(ct,))
    res = simulate(m, m.state(body_x=[r0 * n]), h=1e-3, t_final=0.5)
    assert res.status == "ok" and res.unconverged_steps == 0
    down = np.array([-np.cos(th), 0, -np.sin(th)])
    s = (res.q[:, :3] - r0 * n) @ down
    a = 2 * s[-1] / res.t[-1] ** 2
    if np.tan(th) > 3.5 * mu:  # slides: friction μN opposes the slip
        expected = G * (np.sin(th) - mu * np.cos(th))
    else:  # rolls without slipping: a = 5/7 g sin θ (solid sphere)
        expected = 5.0 / 7.0 * G * np.sin(th)
        assert np.abs(res.gamma_t[10:]).max() < 1e-9
    np.testing.assert_allclose(a, expected, rtol=1e-9)
    assert np.abs(res.q[:, :3] @ n - r0).max() < 1e-12  # stays on the plane


def test_cholesky_steps_agree_with_prox_and_are_exact():
    m, s0, _ = _welded_pendulum()
    a = simulate(m, s0, h=1e-3, t_final=0.5)
    b = simulate(m, s0, h=1e-3, t_final=0.5, solver="cholesky")
    assert np.all(b.method == 2) and b.residual.max() < 1e-14 and np.all(b.iterations == 0)
    np.testing.assert_allclose(b.q, a.q, atol=1e-9)


def _sphere_on_incline(theta_deg, mu):
    th = np.deg2rad(theta_deg)
    n = np.array([-np.sin(th), 0, np.cos(th)])
    m = SpatialModel(bodies=(FreeBody.solid_sphere(1.0, 0.1),),
                     contacts=(PointContact(Frame.body(0), 0.1, (0, 0, 0), n, mu=mu),))
    return m, m.state(body_x=[0.1 * n]), th, n


def test_cholesky_solves_a_sticking_contact_directly():
    """A sphere rolling down a 20° incline (μ = 0.3: tan θ ≤ 3.5 μ, no slip): every step's
    predicted active set (contact closed, sticking) is the solution, solved exactly
    (method 2, no sweeps) with the rolling acceleration 5/7 g sin θ, and prox agrees."""
    m, s0, th, n = _sphere_on_incline(20.0, 0.3)
    a = simulate(m, s0, h=1e-3, t_final=0.2)
    b = simulate(m, s0, h=1e-3, t_final=0.2, solver="cholesky")
    assert np.all(b.method == 2) and np.all(b.iterations == 0) and b.unconverged_steps == 0
    assert b.residual.max() < 1e-14
    np.testing.assert_allclose(b.q, a.q, atol=1e-9)
    down = np.array([-np.cos(th), 0, -np.sin(th)])
    s = (b.q[:, :3] - 0.1 * n) @ down
    np.testing.assert_allclose(2 * s[-1] / b.t[-1] ** 2, 5.0 / 7.0 * G * np.sin(th), rtol=1e-9)


def test_cholesky_falls_back_to_prox_bit_for_bit_when_the_contact_slides():
    """On a 40° incline with μ = 0.1 the sphere slides: the sticking prediction leaves the
    cone, so every step is solved by prox from the same warm start as a prox run, with the
    same bits."""
    m, s0, _, _ = _sphere_on_incline(40.0, 0.1)
    a = simulate(m, s0, h=1e-3, t_final=0.1)
    b = simulate(m, s0, h=1e-3, t_final=0.1, solver="cholesky")
    assert np.all(b.method == 1) and b.unconverged_steps == 0
    np.testing.assert_array_equal(b.q, a.q)
    np.testing.assert_array_equal(b.u, a.u)


def test_clarabel_agrees_with_prox_on_the_weld_problem():
    m, s0, _ = _welded_pendulum()
    a = simulate(m, s0, h=1e-3, t_final=0.03)
    b = simulate(m, s0, h=1e-3, t_final=0.03, solver="clarabel", tol=1e-8)
    assert b.unconverged_steps == 0 and np.all(b.method == 3)
    np.testing.assert_allclose(b.q, a.q, atol=1e-9)
    np.testing.assert_allclose(b.lambda_b, a.lambda_b, atol=1e-8 * np.abs(a.lambda_b).max())


def test_bad_input_names_the_parameter():
    m, s0 = _sphere_on_kv()
    for kw, word in (({"h": -1.0}, "h"), ({"solver": "lemke"}, "planar-only"),
                     ({"solver": "osqp"}, "planar-only"), ({"solver": "pgs"}, "solver"),
                     ({"tol": 0.0}, "tol"), ({"beta": 2.0}, "beta"),
                     ({"max_iter": 0}, "max_iter"), ({"tau": np.zeros(3)}, "tau")):
        with pytest.raises(ValueError, match=word):
            simulate(m, s0, **{"h": 1e-3, "t_final": 0.01, **kw})
    bad = s0.copy()
    bad.q[3] = 2.0
    with pytest.raises(ValueError, match="quaternion"):
        simulate(m, bad, h=1e-3, t_final=0.01)
    with pytest.raises(ValueError, match="index"):
        SpatialModel(bodies=(FreeBody(1.0, np.eye(3)),), welds=(Weld(Frame.world(),
                                                                     Frame.body(1)),))
    with pytest.raises(ValueError, match="stiffness"):
        KelvinVoigtContact(Frame.body(0), 0.1, (0, 0, 0), (0, 0, 1), stiffness=-1.0)
    with pytest.raises(ValueError, match="plane_normal"):
        PointContact(Frame.body(0), 0.1, (0, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="inertia"):
        FreeBody(1.0, np.diag([1.0, -1.0, 1.0]))


def _link(viscous=None, base_rot=None, gravity=(0, 0, -9.81)):
    from nsmb.robots.friction import JointFriction

    base = np.eye(4)
    if base_rot is not None:
        base[:3, :3] = base_rot
    fr = None if viscous is None else JointFriction(viscous=[viscous], coulomb=[0.0])
    return SerialChain(a=[0.5], alpha=[0], d=[0], masses=[0.2], com=[[-0.25, 0, 0]],
                       inertia=[[1e-4, 0.2 * 0.25 / 12, 0.2 * 0.25 / 12]], base=base,
                       friction=fr, gravity=gravity)


def test_chain_joint_friction_decay():
    # vertical joint axis, no gravity torque: I θ̈ = −b θ̇ → θ̇ = θ̇0 exp(−b t / I)
    ch = _link(viscous=0.01, gravity=(0, 0, 0))
    m = SpatialModel(chains=(ch,), gravity=(0, 0, 0))
    r = simulate(m, m.state(chain_u=[[2.0]]), h=1e-4, t_final=0.5)
    I = 0.2 * 0.25 / 12 + 0.2 * 0.25**2
    # the friction force is explicit (at u_A): the step is exactly θ̇ ← (1 − b h / I) θ̇
    np.testing.assert_allclose(r.u[-1, 0], 2.0 * (1 - 0.01 * 1e-4 / I) ** 5000, rtol=1e-11)
    np.testing.assert_allclose(r.u[-1, 0], 2.0 * np.exp(-0.01 * 0.5 / I), rtol=2e-5)


def test_kelvin_voigt_on_a_chain_point_carries_half_the_link():
    # horizontal link pinned at the base, its tip resting on a compliant plane: at rest the tip
    # force is m g / 2 (uniform link, centre of mass at L/2)
    ch = _link(base_rot=[[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    kv = KelvinVoigtContact(Frame.chain(0), 0.0, (0.5, 0, -1e-3), (0, 0, 1), stiffness=1e5,
                            damping=50.0)
    m = SpatialModel(chains=(ch,), kelvin_voigt=(kv,))
    r = simulate(m, m.state(), h=1e-4, t_final=1.0)
    np.testing.assert_allclose(r.kv_force[-1, 0], 0.2 * G / 2, rtol=1e-6)
    np.testing.assert_allclose(r.u[-1, 0], 0.0, atol=1e-9)
