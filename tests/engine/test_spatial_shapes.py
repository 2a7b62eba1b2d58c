"""Boxes and capsules on planes (nsmb.spatial.shapes): multi-point contact patches of the
spatial step against analytic answers, on world planes and on planes fixed to a moving body.

A box resting on a face has four closed contacts and neither creeps nor rotates over 10 s
(drift at round-off, total normal impulse = m g h per step to the solver tolerance); on an
incline it stays below tan θ = μ and slides above it with a = g (sin θ − μ cos θ); a capsule
lying across an incline rolls with a = g sin θ / (1 + I/(m r²)) on its two end contacts or,
on a slippery plane, slides with the Coulomb acceleration; a box dropped on an edge comes to
rest on a face, having lost energy (flat to round-off with the position projection;
without it, sunk by at most one step's approach).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from nsmb.spatial import Frame, FreeBody, SpatialModel, simulate
from nsmb.spatial.shapes import Box, Capsule, plane_contacts

G = 9.81
BOX = Box(Frame.body(0), (0.1, 0.05, 0.02))
MASS = 2.0
TOL = 1e-9  # the step problems' natural-map residual tolerance (impulses, N s)


def _incline(deg):
    th = math.radians(deg)
    n = np.array([-math.sin(th), 0.0, math.cos(th)])
    down = np.array([-math.cos(th), 0.0, -math.sin(th)])
    q = Rotation.from_rotvec([0.0, -th, 0.0]).as_quat()  # body z along n
    return th, n, down, (q[3], q[0], q[1], q[2])


def test_box_resting_on_a_face_has_four_contacts_and_neither_creeps_nor_rotates():
    m = SpatialModel(bodies=(BOX.body(MASS),),
                     contacts=plane_contacts(BOX, (0, 0, 0), (0, 0, 1), mu=0.5))
    h = 1e-3
    r = simulate(m, m.state(body_x=[(0, 0, 0.02)]), h=h, t_final=10.0, tol=TOL)
    assert r.status == "ok" and r.unconverged_steps == 0 and r.residual.max() <= TOL
    assert np.all(r.n_active == 4)
    assert np.all(r.lambda_n[:, 1::2] == 0.0)  # the four top corners never touch
    # the total normal impulse carries the weight to the tolerance of each step's solve
    assert np.abs(r.lambda_n.sum(axis=1) - MASS * G * h).max() <= TOL
    # no creep, no rotation: the step's velocities are the solve's residual, which the next
    # step removes again (measured 3e-13 m and 2e-12 over 10 000 steps)
    assert np.abs(r.q[:, :3] - r.q[0, :3]).max() < 1e-10
    assert np.abs(r.q[:, 3:7] - r.q[0, 3:7]).max() < 1e-10
    # no tangential load: the friction impulses sum to zero (each corner's alone is not
    # determined: a self-equilibrated set within the cones is as much a solution)
    assert np.abs(r.lambda_t.sum(axis=1)).max() < TOL


@pytest.mark.parametrize("deg", [25.0, 28.0, 35.0])
def test_box_on_an_incline_slides_exactly_when_tan_theta_exceeds_mu(deg):
    mu = 0.5  # tan θ = μ at 26.57°
    th, n, down, quat = _incline(deg)
    m = SpatialModel(bodies=(BOX.body(MASS),), contacts=plane_contacts(BOX, (0, 0, 0), n, mu=mu))
    r = simulate(m, m.state(body_x=[0.02 * n], body_quat=[quat]), h=1e-3, t_final=1.0, tol=TOL)
    assert r.status == "ok" and r.unconverged_steps == 0 and np.all(r.n_active == 4)
    s = (r.q[:, :3] - 0.02 * n) @ down
    assert np.abs(r.q[:, :3] @ n - 0.02).max() < 1e-11  # stays on its face
    if math.tan(th) < mu:
        assert np.abs(s).max() < 1e-10
    else:  # a constant force: the midpoint steps give s = a t²/2 exactly
        a = G * (math.sin(th) - mu * math.cos(th))
        np.testing.assert_allclose(s, 0.5 * a * r.t ** 2, rtol=1e-9, atol=1e-11)
        # each sliding corner's friction is μ times its normal impulse
        np.testing.assert_allclose(np.linalg.norm(r.lambda_t, axis=2)[:, 0::2],
                                   mu * r.lambda_n[:, 0::2], rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("mu, rolls", [(0.5, True), (0.05, False)])
def test_capsule_across_an_incline_rolls_or_slides(mu, rolls):
    radius, half = 0.05, 0.1
    cap = Capsule(Frame.body(0), half, radius, axis=1)  # axis horizontal, across the slope
    i_axis = 0.5 * 1.0 * radius ** 2  # a solid cylinder about its axis
    i_cross = 1.0 * (half ** 2 / 3 + radius ** 2 / 4)
    body = FreeBody(1.0, np.diag([i_cross, i_axis, i_cross]))
    th, n, down, _ = _incline(30.0 if not rolls else 20.0)
    m = SpatialModel(bodies=(body,), contacts=plane_contacts(cap, (0, 0, 0), n, mu=mu))
    r = simulate(m, m.state(body_x=[radius * n]), h=1e-3, t_final=0.5, tol=TOL)
    assert r.status == "ok" and r.unconverged_steps == 0 and np.all(r.n_active == 2)
    s = (r.q[:, :3] - radius * n) @ down
    if rolls:  # no slip at either end: a = g sin θ / (1 + I/(m r²))
        a = G * math.sin(th) / (1.0 + i_axis / radius ** 2)
        assert np.abs(r.gamma_t).max() < 1e-8
        assert np.all(np.linalg.norm(r.lambda_t, axis=2) <= mu * r.lambda_n + 1e-15)
    else:
        a = G * (math.sin(th) - mu * math.cos(th))
        assert np.abs(r.gamma_t).max() > 0.1
    np.testing.assert_allclose(s, 0.5 * a * r.t ** 2, rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize("projection", [False, True])
def test_box_dropped_on_an_edge_comes_to_rest_on_a_face_losing_energy(projection):
    m = SpatialModel(bodies=(BOX.body(MASS),),
                     contacts=plane_contacts(BOX, (0, 0, 0), (0, 0, 1), mu=0.8))
    tilt = Rotation.from_rotvec([0.4, 0.0, 0.0]).as_quat()
    z0 = 0.05 * math.sin(0.4) + 0.02 * math.cos(0.4) + 0.01  # the lowest edge 1 cm up
    h = 1e-3
    r = simulate(m, m.state(body_x=[(0, 0, z0)], body_quat=[(tilt[3], *tilt[:3])]), h=h,
                 t_final=2.0, tol=TOL, projection=projection)
    assert r.status == "ok" and r.unconverged_steps == 0
    # the patches in order: none (falling), the lower edge (2), then the face (4), for good
    changes = np.flatnonzero(np.diff(r.n_active))
    assert [int(r.n_active[i + 1]) for i in changes] == [2, 4]
    assert np.abs(r.u[-1]).max() < 1e-12  # at rest
    R = Rotation.from_quat(np.c_[r.q[:, 4:7], r.q[:, 3]])
    tilt_end = np.linalg.norm(R[-1].as_rotvec())
    inertia = BOX.body(MASS).inertia
    omega = r.u[:, 3:6]  # body-frame angular velocity
    energy = (0.5 * MASS * np.sum(r.u[:, :3] ** 2, axis=1)
              + 0.5 * np.einsum("ki,ij,kj->k", omega, inertia, omega) + MASS * G * r.q[:, 2])
    drop = z0 - 0.02
    if projection:  # the projection closes every active gap: flat on the face, at z = c
        assert tilt_end < 1e-10 and r.q[-1, 2] == pytest.approx(0.02, abs=1e-10)
        assert r.gap[-1].min() > -1e-12
    else:
        # velocity-level contact: a corner enters the problem once its midpoint gap closes,
        # so it may penetrate by one step's approach, h times its speed, which the energy
        # bounds: |v| <= sqrt(2 g Δz), |ω| <= sqrt(2 m g Δz / I_min), corner radius 0.114 m
        v_max = math.sqrt(2 * G * drop)
        w_max = math.sqrt(2 * MASS * G * drop / np.linalg.eigvalsh(inertia)[0])
        depth = -r.gap.min()
        assert 0.0 < depth <= h * (v_max + w_max * np.linalg.norm(BOX.half_extents))
    # in the air (no rotation yet) the midpoint step keeps the energy to round-off; a step
    # with contact changes it by ½ (γ_E + γ_A)·Λ (γ at q_M), which e_N = 0 and friction make
    # a loss overall but not at every step of a rotating body (γ_A of a closing corner may
    # point out of the plane): at rest the box has lost more than half the drop
    air = slice(0, int(np.argmax(r.n_active > 0)))
    assert np.abs(energy[air] - energy[0]).max() < 1e-13
    assert energy[-1] < energy[0] - 0.5 * MASS * G * drop


LOW = Box(Frame.body(0), (0.2, 0.2, 0.05))  # a plate on the ground
TOP = Box(Frame.body(1), (0.1, 0.05, 0.02))  # a box on the plate's top face
M_LOW, M_TOP = 5.0, 2.0


def _stack(mu_top, mu_ground=0.0):
    ground = plane_contacts(LOW, (0, 0, 0), (0, 0, 1), mu=mu_ground, name="low")
    on_low = plane_contacts(TOP, (0, 0, 0.05), (0, 0, 1), mu=mu_top, name="top",
                            plane_frame=Frame.body(0))
    return SpatialModel(bodies=(LOW.body(M_LOW), TOP.body(M_TOP)), contacts=ground + on_low)


def test_box_resting_on_a_box_neither_creeps_nor_rotates():
    m = _stack(0.5, 0.5)
    h = 1e-3
    r = simulate(m, m.state(body_x=[(0, 0, 0.05), (0.05, 0, 0.12)]), h=h, t_final=10.0, tol=TOL)
    assert r.status == "ok" and r.unconverged_steps == 0 and np.all(r.n_active == 8)
    assert np.abs(r.q - r.q[0]).max() < 1e-10  # both boxes: positions and quaternions
    # the ground carries both boxes, the plate's face the top one
    assert np.abs(r.lambda_n[:, :8].sum(axis=1) - (M_LOW + M_TOP) * G * h).max() <= 2 * TOL
    assert np.abs(r.lambda_n[:, 8:].sum(axis=1) - M_TOP * G * h).max() <= TOL


@pytest.mark.parametrize("force", [10.0, 50.0])
def test_box_on_a_pushed_plate_sticks_or_slips_as_coulomb_says(force):
    """A plate on frictionless ground pushed by ``force``; the box on it (μ = 0.5) moves with
    it while ``F/(m_1 + m_2) <= μ g`` and slips otherwise, at ``μ g`` while the plate
    accelerates at ``(F − μ m_2 g)/m_1``: the friction rows of a plane on a moving body."""
    mu = 0.5
    m = _stack(mu)
    tau = np.zeros(m.n_u)
    tau[0] = force  # along x on the plate's centre
    r = simulate(m, m.state(body_x=[(0, 0, 0.05), (0.0, 0, 0.12)]), h=1e-3, t_final=0.5,
                 tau=tau, tol=TOL)
    assert r.status == "ok" and r.unconverged_steps == 0 and np.all(r.n_active == 8)
    if force / (M_LOW + M_TOP) <= mu * G:
        a_low = a_top = force / (M_LOW + M_TOP)
        assert np.abs(r.gamma_t[:, 8:]).max() < 1e-9  # no slip on the plate
    else:
        a_top, a_low = mu * G, (force - mu * M_TOP * G) / M_LOW
    # constant accelerations: x = a t²/2; the solves' tolerance leaves 1e-9 relative
    np.testing.assert_allclose(r.q[:, 0], 0.5 * a_low * r.t ** 2, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(r.q[:, 7], 0.5 * a_top * r.t ** 2, rtol=1e-8, atol=1e-12)


def test_a_sphere_leaves_a_bounded_face_at_its_edge_and_falls():
    """A frictionless sphere sliding at 1 m/s on a face bounded to |x| <= 0.5 m: the contact
    holds it (z constant) until its centre passes the edge at t = 0.5 s; from then on the
    contact reports INACTIVE_GAP and the sphere falls freely (the midpoint step is exact for
    constant gravity, from the last supported step on)."""
    from nsmb.model import INACTIVE_GAP
    from nsmb.spatial import PointContact

    r0 = 0.05
    ct = PointContact(Frame.body(0), r0, (0, 0, 0), (0, 0, 1), face=(0.5, math.inf, math.inf))
    m = SpatialModel(bodies=(FreeBody.solid_sphere(1.0, r0),), contacts=(ct,))
    s0 = m.state(body_x=[(0.0, 0.0, r0)], body_v=[(1.0, 0.0, 0.0)])
    h = 1e-3
    r = simulate(m, s0, h=h, t_final=0.8, tol=TOL)
    assert r.status == "ok" and r.unconverged_steps == 0
    x_mid = r.q[:-1, 0] + 0.5 * h * r.u[:-1, 0]
    on = x_mid <= 0.5
    assert np.all(r.gap[~on, 0] == INACTIVE_GAP) and np.all(r.gap[on, 0] < 1e-12)
    np.testing.assert_allclose(r.q[:, 0], r.t, atol=1e-12)  # no friction: x = v0 t
    k = int(np.flatnonzero(~on)[0])  # the first step off the face
    t_off = r.t[k]
    assert np.abs(r.q[: k + 1, 2] - r0).max() < 1e-12
    fall = r.t[k:] - t_off
    np.testing.assert_allclose(r.q[k:, 2], r0 - 0.5 * G * fall ** 2, atol=1e-12)


def test_a_box_mesh_hull_is_the_box():
    """The convex hull of trimesh's box mesh has the Box's inertia (uniform density) and,
    on the 28° incline, slides exactly as the Box does (the same eight corners, in another
    order: the same motion to round-off)."""
    import trimesh

    from nsmb.spatial import ConvexHull

    hull = ConvexHull.from_mesh(Frame.body(0), trimesh.creation.box(extents=(0.2, 0.1, 0.04)))
    assert len(hull.vertices) == 8
    np.testing.assert_allclose(hull.body(MASS).inertia, BOX.body(MASS).inertia,
                               rtol=1e-12, atol=1e-18)
    th, n, down, quat = _incline(28.0)
    runs = []
    for shape in (BOX, hull):
        m = SpatialModel(bodies=(shape.body(MASS) if shape is BOX else hull.body(MASS),),
                         contacts=plane_contacts(shape, (0, 0, 0), n, mu=0.5))
        runs.append(simulate(m, m.state(body_x=[0.02 * n], body_quat=[quat]), h=1e-3,
                             t_final=0.5, tol=TOL))
    assert all(r.unconverged_steps == 0 for r in runs)
    np.testing.assert_allclose(runs[1].q, runs[0].q, rtol=0, atol=1e-12)


def test_an_icosahedron_rests_on_a_face_with_three_contacts():
    """A regular icosahedron (trimesh's, scaled to 5 cm circumradius) dropped flat on a face
    rests on that face's three corners, each carrying a third of the weight."""
    import trimesh

    from nsmb.spatial import ConvexHull

    ico = trimesh.creation.icosahedron()
    ico.apply_scale(0.05)
    n_face = ico.face_normals[0]
    R = Rotation.align_vectors([(0, 0, -1)], [n_face])[0]  # that face down
    ico.apply_transform(np.block([[R.as_matrix(), np.zeros((3, 1))], [np.zeros((1, 3)), 1]]))
    hull = ConvexHull.from_mesh(Frame.body(0), ico)
    depth = -hull.vertices[:, 2].min()
    m = SpatialModel(bodies=(hull.body(1.0),),
                     contacts=plane_contacts(hull, (0, 0, 0), (0, 0, 1), mu=0.5))
    h = 1e-3
    r = simulate(m, m.state(body_x=[(0, 0, depth)]), h=h, t_final=2.0, tol=TOL)
    assert r.status == "ok" and r.unconverged_steps == 0 and np.all(r.n_active == 3)
    bottom = np.flatnonzero(np.abs(hull.vertices[:, 2] + depth) < 1e-12)
    assert len(bottom) == 3 and set(np.flatnonzero(r.lambda_n[-1])) == set(bottom)
    # three corners of an equilateral triangle around the centre of mass: a statically
    # determinate split, m g h / 3 each (to the solver tolerance)
    np.testing.assert_allclose(r.lambda_n[-1, bottom], G * h / 3, rtol=0, atol=TOL)
    assert np.abs(r.q - r.q[0]).max() < 1e-10


def test_a_sphere_launched_without_spin_rolls_at_five_sevenths_after_two_v0_over_seven_mu_g():
    """A solid sphere launched at v0 without spin on a rough plane slides, friction μ m g
    slowing it (x = v0 t − μ g t²/2) and spinning it up, until it rolls at t* = 2 v0/(7 μ g);
    then it rolls at 5/7 v0 for good. The angular momentum about the contact line is
    conserved through the slip (friction acts at the contact point), so the rolling speed is
    exactly 5/7 v0 whatever the step; the rolling starts within the step containing t*."""
    from nsmb.spatial import PointContact

    r0, v0, mu = 0.1, 2.0, 0.3
    ct = PointContact(Frame.body(0), r0, (0, 0, 0), (0, 0, 1), mu=mu)
    m = SpatialModel(bodies=(FreeBody.solid_sphere(1.0, r0),), contacts=(ct,))
    h = 1e-3
    r = simulate(m, m.state(body_x=[(0, 0, r0)], body_v=[(v0, 0, 0)]), h=h, t_final=0.5,
                 tol=TOL)
    assert r.status == "ok" and r.unconverged_steps == 0
    t_star = 2 * v0 / (7 * mu * G)
    slide = r.t < t_star - h
    np.testing.assert_allclose(r.q[slide, 0], v0 * r.t[slide] - 0.5 * mu * G * r.t[slide] ** 2,
                               rtol=0, atol=1e-12)
    rolling = r.t > t_star + h
    np.testing.assert_allclose(r.u[rolling, 0], 5.0 / 7.0 * v0, rtol=0, atol=1e-12)
    # rolling without slip: v = ω r (ω about y, body axes = world axes for a spin about y
    # from the identity; the contact point's velocity is v − ω_y r)
    slip = r.u[:, 0] - r.u[:, 4] * r0
    assert np.abs(slip[rolling]).max() < 1e-12
    k = int(np.argmax(np.abs(slip) < 1e-12))  # the first rolling state
    assert t_star <= r.t[k] < t_star + h


def test_bad_shapes_are_refused_naming_the_parameter():
    with pytest.raises(ValueError, match="half_extents"):
        Box(Frame.body(0), (0.1, -0.05, 0.02))
    with pytest.raises(ValueError, match="half_extents"):
        Box(Frame.body(0), (0.1, 0.05))
    with pytest.raises(ValueError, match="radius"):
        Box(Frame.body(0), (0.1, 0.05, 0.02), radius=-1)
    with pytest.raises(ValueError, match="axis"):
        Capsule(Frame.body(0), 0.1, 0.05, axis=3)
    with pytest.raises(ValueError, match="half_length"):
        Capsule(Frame.body(0), 0.0, 0.05)
    with pytest.raises(ValueError, match="frame"):
        Box("body", (0.1, 0.1, 0.1))
    with pytest.raises(ValueError, match="shape"):
        plane_contacts("box", (0, 0, 0), (0, 0, 1))
    from nsmb.spatial import ConvexHull

    with pytest.raises(ValueError, match="vertices"):
        ConvexHull(Frame.body(0), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="could not be read"):
        ConvexHull.from_mesh(Frame.body(0), "no-such-mesh.stl")
    with pytest.raises(ValueError, match="no volume"):
        ConvexHull.from_mesh(Frame.body(0), np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0],
                                                      [1, 1, 0.0]]))
    with pytest.raises(ValueError, match="plane_frame"):
        plane_contacts(BOX, (0, 0, 0), (0, 0, 1), plane_frame="body 0")
    with pytest.raises(ValueError, match="face"):
        plane_contacts(BOX, (0, 0, 0), (0, 0, 1), face=(0.1, -1.0, math.inf))
    with pytest.raises(ValueError, match="plane_frame"):  # a body the model does not have
        SpatialModel(bodies=(BOX.body(1.0),),
                     contacts=plane_contacts(BOX, (0, 0, 0), (0, 0, 1), plane_frame=Frame.body(3)))
