"""Serial chains from joint placements (revolute + prismatic) against independent references.

* a plain-numpy forward kinematics (``X_i · Exp(q_i [a_i]×)`` / ``X_i · Trans(q_i a_i)``,
  scipy's rotation vectors) and, from it, the kinetic and potential energies by central
  differences: ``M`` from the kinetic energy's polarisation, ``g = ∂V/∂q``, the Jacobian and
  ``J̇ q̇`` — none of them through nsmb's kernels;
* the Coriolis torque of RNEA against the Christoffel form ``Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q`` of the
  (separately checked) CRBA mass matrix;
* the polar ``R–P`` arm's textbook equations (``(I + m r²) θ̈ + 2 m r ṙ θ̇``, ``m r̈ − m r θ̇²``);
* DH chains rewritten as placements (:meth:`SerialChain.as_placements`) give the same ``M``,
  bias, tool pose, Jacobian and ``J̇ q̇``;
* the spatial engine's frame Jacobians of a prismatic chain equal :func:`jacobian`, and an
  unactuated ``R–P`` arm with a ball welded to its slider keeps its angular momentum.

Finite-difference steps ``ε = 1e-5`` (positions) leave ``O(ε²) ≈ 1e-10`` truncation and
``1e-16/ε ≈ 1e-11`` round-off relative to the quantities' scale, hence the ``1e-7`` checks.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from nsmb.robots import SerialChain, coop_arm, puma560
from nsmb.robots import dynamics as D

EPS = 1e-5
RTOL_FD = 1e-7


def _rand_rot(rng):
    return Rotation.from_rotvec(rng.normal(0, 1.5, 3)).as_matrix()


def _rand_inertia(rng):
    p = rng.uniform(0.01, 0.1, 3)
    p[2] = rng.uniform(abs(p[0] - p[1]) + 1e-3, p[0] + p[1])
    R = _rand_rot(rng)
    return R @ np.diag(p) @ R.T


def mixed_chain(seed=3, gravity=(0.4, -1.1, -9.7)):
    """Five joints R P R R P; axes ±z, x and random; rotated placements, base and tool."""
    rng = np.random.default_rng(seed)
    types = ("revolute", "prismatic", "revolute", "revolute", "prismatic")
    axes = [[0, 0, 1.0], [1.0, 0, 0], [0, 0, -1.0], rng.normal(size=3), rng.normal(size=3)]
    axes = [np.asarray(a) / np.linalg.norm(a) for a in axes]
    X = np.tile(np.eye(4), (5, 1, 1))
    for i in range(5):
        X[i, :3, :3] = _rand_rot(rng)
        X[i, :3, 3] = rng.normal(0, 0.2, 3)
    base, tool = np.eye(4), np.eye(4)
    base[:3, :3], base[:3, 3] = _rand_rot(rng), rng.normal(0, 0.3, 3)
    tool[:3, :3], tool[:3, 3] = _rand_rot(rng), [0.02, -0.05, 0.11]
    return SerialChain.from_placements(
        X, axes, types, masses=rng.uniform(0.3, 2.5, 5), com=rng.normal(0, 0.1, (5, 3)),
        inertia=np.array([_rand_inertia(rng) for _ in range(5)]),
        offset=rng.uniform(-0.5, 0.5, 5), armature=rng.uniform(0, 0.2, 5), base=base,
        tool=tool, gravity=gravity, name="mixed")


def ref_frames(ch, q):
    """Plain-numpy link frames [base, U_1..U_n] from the chain's constructor inputs."""
    T = [ch.base.copy()]
    for i in range(ch.n):
        M = np.eye(4)
        v = q[i] + ch.offset[i]
        if ch.joint_types[i] == "revolute":
            M[:3, :3] = Rotation.from_rotvec(v * ch.axes[i]).as_matrix()
        else:
            M[:3, 3] = v * ch.axes[i]
        T.append(T[-1] @ ch.placements[i] @ M)
    return np.array(T)


def _ref_velocities(ch, q, qd):
    """World CoM velocities and body angular velocities of every link, central differences."""
    Tp, Tm = ref_frames(ch, q + EPS * qd), ref_frames(ch, q - EPS * qd)
    T0 = ref_frames(ch, q)
    v, w = [], []
    for k in range(ch.n):
        cp = Tp[k + 1, :3, :3] @ ch.com[k] + Tp[k + 1, :3, 3]
        cm = Tm[k + 1, :3, :3] @ ch.com[k] + Tm[k + 1, :3, 3]
        v.append((cp - cm) / (2 * EPS))
        Rdot = (Tp[k + 1, :3, :3] - Tm[k + 1, :3, :3]) / (2 * EPS)
        W = T0[k + 1, :3, :3].T @ Rdot  # body-frame skew matrix
        w.append(0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]))
    return np.array(v), np.array(w)


def ref_kinetic(ch, q, qd):
    v, w = _ref_velocities(ch, q, qd)
    links = sum(0.5 * ch.masses[k] * v[k] @ v[k] + 0.5 * w[k] @ ch.inertia[k] @ w[k]
                for k in range(ch.n))
    return links + 0.5 * np.sum(ch.armature * qd**2)


def ref_mass_matrix(ch, q):
    E = np.eye(ch.n)
    Ti = [ref_kinetic(ch, q, E[i]) for i in range(ch.n)]
    M = np.empty((ch.n, ch.n))
    for i in range(ch.n):
        for j in range(ch.n):
            M[i, j] = Ti[i] * 2 if i == j else (ref_kinetic(ch, q, E[i] + E[j]) - Ti[i] - Ti[j])
    return M


def ref_potential(ch, q):
    T = ref_frames(ch, q)
    c = [T[k + 1, :3, :3] @ ch.com[k] + T[k + 1, :3, 3] for k in range(ch.n)]
    return -sum(ch.masses[k] * ch.gravity @ c[k] for k in range(ch.n))


def _rel(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-12)


@pytest.fixture(scope="module")
def mixed():
    return mixed_chain()


def test_fk_matches_plain_numpy_placements(mixed):
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = rng.uniform(-2, 2, mixed.n)
        np.testing.assert_allclose(D.fk(mixed, q), ref_frames(mixed, q), rtol=0, atol=1e-14)
        np.testing.assert_allclose(D.ee_pose(mixed, q), ref_frames(mixed, q)[-1] @ mixed.tool,
                                   rtol=0, atol=1e-14)


def test_mass_matrix_and_gravity_from_energies(mixed):
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(-2, 2, mixed.n)
        assert _rel(D.crba(mixed, q), ref_mass_matrix(mixed, q)) < RTOL_FD
        g_fd = np.array([(ref_potential(mixed, q + EPS * e) - ref_potential(mixed, q - EPS * e))
                         / (2 * EPS) for e in np.eye(mixed.n)])
        assert _rel(D.gravity_torque(mixed, q), g_fd) < RTOL_FD
        qd = rng.normal(0, 1.5, mixed.n)
        np.testing.assert_allclose(D.kinetic_energy(mixed, q, qd), ref_kinetic(mixed, q, qd),
                                   rtol=RTOL_FD)
        np.testing.assert_allclose(D.potential_energy(mixed, q), ref_potential(mixed, q),
                                   rtol=1e-13)


def test_rnea_coriolis_is_the_christoffel_form_of_crba(mixed):
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-2, 2, mixed.n)
        qd = rng.normal(0, 1.5, mixed.n)
        Mdot = (D.crba(mixed, q + EPS * qd) - D.crba(mixed, q - EPS * qd)) / (2 * EPS)
        dKdq = np.array([qd @ (D.crba(mixed, q + EPS * e) - D.crba(mixed, q - EPS * e)) @ qd
                         / (4 * EPS) for e in np.eye(mixed.n)])
        assert _rel(D.coriolis(mixed, q, qd), Mdot @ qd - dKdq) < RTOL_FD
        qdd = rng.normal(0, 1.0, mixed.n)
        M, b = D.mass_bias(mixed, q, qd)
        np.testing.assert_allclose(D.rnea(mixed, q, qd, qdd), M @ qdd + b, rtol=0,
                                   atol=1e-12 * np.max(np.abs(M @ qdd + b)))


def test_jacobian_and_jdot_qdot_by_differences(mixed):
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = rng.uniform(-2, 2, mixed.n)
        qd = rng.normal(0, 1.5, mixed.n)
        for link, point in ((None, None), (2, np.array([0.05, -0.1, 0.2])),
                            (1, np.array([0.1, 0.0, -0.03]))):
            k = mixed.n - 1 if link is None else link

            def p_R(qq, k=k, point=point):
                T = ref_frames(mixed, qq)[k + 1]
                if point is None:
                    T = T @ mixed.tool
                    return T[:3, 3], T[:3, :3]
                return T[:3, :3] @ point + T[:3, 3], T[:3, :3]

            J = D.jacobian(mixed, q, link, point)
            assert np.all(J[:, k + 1:] == 0.0)
            for j in range(mixed.n):
                e = np.eye(mixed.n)[j]
                (pp, Rp), (pm, Rm) = p_R(q + EPS * e), p_R(q - EPS * e)
                W = ((Rp - Rm) / (2 * EPS)) @ p_R(q)[1].T
                col = np.concatenate([(pp - pm) / (2 * EPS),
                                      0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0],
                                                      W[1, 0] - W[0, 1]])])
                np.testing.assert_allclose(J[:, j], col, rtol=0, atol=RTOL_FD)
            fd = (D.jacobian(mixed, q + EPS * qd, link, point)
                  - D.jacobian(mixed, q - EPS * qd, link, point)) @ qd / (2 * EPS)
            assert _rel(D.jdot_qdot(mixed, q, qd, link, point), fd) < RTOL_FD


def polar_arm(m=1.3, I_hub=0.02, Iz=0.004):
    """Revolute about world z, then a slider along the rotating x axis; gravity along -z."""
    return SerialChain.from_placements(
        np.tile(np.eye(4), (2, 1, 1)), [[0, 0, 1.0], [1.0, 0, 0]], ("revolute", "prismatic"),
        masses=[1.0, m], com=[[0, 0, 0], [0, 0, 0]],
        inertia=[[I_hub, I_hub, I_hub], [Iz, Iz, Iz]], name="polar")


def test_polar_arm_textbook_equations():
    m, I_hub, Iz = 1.3, 0.02, 0.004
    ch = polar_arm(m, I_hub, Iz)
    rng = np.random.default_rng(5)
    for _ in range(10):
        th, r = rng.uniform(-3, 3), rng.uniform(0.1, 1.0)
        thd, rd, thdd, rdd = rng.normal(0, 2, 4)
        tau = D.rnea(ch, [th, r], [thd, rd], [thdd, rdd])
        expect = [(I_hub + Iz + m * r * r) * thdd + 2 * m * r * rd * thd,
                  m * rdd - m * r * thd**2]
        np.testing.assert_allclose(tau, expect, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(D.crba(ch, [th, r]), np.diag([I_hub + Iz + m * r * r, m]),
                                   rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(D.gravity_torque(ch, [th, r]), 0.0, atol=1e-15)
        # tip: J = [[-r s, c], [r c, s], [0, 0]; [0, 0], [0, 0], [1, 0]]
        c, s = np.cos(th), np.sin(th)
        np.testing.assert_allclose(
            D.jacobian(ch, [th, r]), [[-r * s, c], [r * c, s], [0, 0], [0, 0], [0, 0], [1, 0]],
            rtol=0, atol=1e-15)
        # J̇q̇ = centripetal + Coriolis of the tip: [-r θ̇² c - 2 ṙ θ̇ s, -r θ̇² s + 2 ṙ θ̇ c, 0]
        np.testing.assert_allclose(
            D.jdot_qdot(ch, [th, r], [thd, rd])[:3],
            [-r * thd**2 * c - 2 * rd * thd * s, -r * thd**2 * s + 2 * rd * thd * c, 0.0],
            rtol=1e-13, atol=1e-14)


def test_prismatic_under_gravity_and_armature():
    """One slider along a tilted axis: M = m + armature, g = -m g·a, no bias velocity terms."""
    a = np.array([1.0, -2.0, 2.0]) / 3.0
    ch = SerialChain.from_placements([np.eye(4)], [a], ("prismatic",), masses=[2.0],
                                     com=[[0.1, 0.2, 0.3]], inertia=[[0.01, 0.01, 0.01]],
                                     armature=[0.5], offset=[0.3])
    for q in (-1.0, 0.0, 2.5):
        np.testing.assert_allclose(D.crba(ch, [q]), [[2.5]], rtol=1e-15)
        np.testing.assert_allclose(D.bias(ch, [q], [3.0]), [-2.0 * (ch.gravity @ a)],
                                   rtol=1e-14)
        np.testing.assert_allclose(D.fk(ch, [q])[1, :3, 3], (q + 0.3) * a, rtol=0, atol=1e-15)


@pytest.mark.parametrize("factory", [puma560, lambda: coop_arm(2)])
def test_dh_chains_rewritten_as_placements(factory):
    ch = factory()
    pl = ch.as_placements()
    assert pl.convention == "placements" and pl.dh is None
    rng = np.random.default_rng(6)
    for _ in range(10):
        q, qd = rng.uniform(-3, 3, ch.n), rng.normal(0, 2, ch.n)
        M, b = D.mass_bias(ch, q, qd)
        M2, b2 = D.mass_bias(pl, q, qd)
        assert _rel(M2, M) < 1e-13 and _rel(b2, b) < 1e-13
        np.testing.assert_allclose(D.ee_pose(pl, q), D.ee_pose(ch, q), rtol=0, atol=1e-15)
        assert _rel(D.jacobian(pl, q), D.jacobian(ch, q)) < 1e-13
        assert _rel(D.jdot_qdot(pl, q, qd), D.jdot_qdot(ch, q, qd)) < 1e-13


def test_dh_link_transforms_are_reproduced_exactly():
    """The packed DH rows give the DH link transforms Rz Tz Tx Rx (standard) and
    Rx Tx Rz Tz (modified), here against matrices multiplied out in numpy."""
    def rz(t):
        return np.array([[np.cos(t), -np.sin(t), 0, 0], [np.sin(t), np.cos(t), 0, 0],
                         [0, 0, 1, 0], [0, 0, 0, 1]])

    def rx(t):
        return np.array([[1, 0, 0, 0], [0, np.cos(t), -np.sin(t), 0],
                         [0, np.sin(t), np.cos(t), 0], [0, 0, 0, 1]])

    def tr(x, y, z):
        T = np.eye(4)
        T[:3, 3] = (x, y, z)
        return T

    rng = np.random.default_rng(8)
    n = 4
    a, al, d, off = (rng.uniform(-1, 1, n) for _ in range(4))
    kw = dict(masses=np.ones(n), com=np.zeros((n, 3)), inertia=np.full((n, 3), 0.01))
    q = rng.uniform(-3, 3, n)
    for conv in ("standard", "modified"):
        ch = SerialChain(a=a, alpha=al, d=d, offset=off, convention=conv, **kw)
        T = np.eye(4)
        Tk = D.fk(ch, q)
        for i in range(n):
            th = q[i] + off[i]
            if conv == "standard":
                T = T @ rz(th) @ tr(0, 0, d[i]) @ tr(a[i], 0, 0) @ rx(al[i])
            else:
                T = T @ rx(al[i]) @ tr(a[i], 0, 0) @ rz(th) @ tr(0, 0, d[i])
            np.testing.assert_allclose(Tk[i + 1], T, rtol=0, atol=1e-14)


def test_engine_frame_jacobians_of_a_prismatic_chain(mixed):
    from nsmb.spatial import Frame, FreeBody, SpatialModel, Weld
    from nsmb.spatial.kinematics import chain_fk, frames_at

    frames = (Frame.chain(0, 1, (0.05, -0.02, 0.1)), Frame.chain(0, 4, (0.1, 0.0, 0.0)),
              Frame.chain(0))
    m = SpatialModel(chains=(mixed,), bodies=(FreeBody.solid_sphere(1.0, 0.1),),
                     welds=tuple(Weld(f, Frame.body(0)) for f in frames), gravity=mixed.gravity)
    fl = m.flatten()
    rng = np.random.default_rng(9)
    q = np.zeros(fl.n_q)
    q[:mixed.n] = rng.uniform(-2, 2, mixed.n)
    q[mixed.n + 3] = 1.0
    nf = fl.fr_kind.shape[0]
    Tbuf = np.empty(16 * (mixed.n + 1))
    FP, FR, FJ = np.empty((nf, 3)), np.empty((nf, 3, 3)), np.empty((nf, 6, fl.n_u))
    chain_fk(fl, q, Tbuf, np.empty(mixed.n))
    frames_at(fl, q, Tbuf, FP, FR, FJ, True)
    for fr, (link, point) in zip(range(3), ((1, [0.05, -0.02, 0.1]), (4, [0.1, 0.0, 0.0]),
                                            (None, None)), strict=True):
        f = int(fl.wd_a[fr])
        J = D.jacobian(mixed, q[:mixed.n], link, point)
        np.testing.assert_allclose(FJ[f, :, :mixed.n], J, rtol=0, atol=1e-14)


def test_unactuated_polar_arm_with_welded_ball_converges_to_its_equations():
    """Gravity along the hub axis, a ball welded to the slider (total sliding mass m):
    ``(I + m r²) θ̈ + 2 m r ṙ θ̇ = 0``, ``r̈ = r θ̇²``. The engine's midpoint step takes the
    Coriolis forces at the start velocity, so its error is first order in ``h``: measured
    4.0e-4 m (h = 1e-3) and 2.0e-4 m (h = 5e-4) in ``r`` over 1 s while ``r`` grows from
    0.2 m to 0.68 m. A wrong prismatic term (Coriolis ``2 ω × a q̇``, the weld Jacobian)
    leaves an error that does not halve with ``h``."""
    from scipy.integrate import solve_ivp

    from nsmb.spatial import Frame, FreeBody, SpatialModel, Weld, simulate

    ch = polar_arm()
    ball = FreeBody.solid_sphere(0.5, 0.05)
    m = SpatialModel(chains=(ch,), bodies=(ball,), welds=(Weld(Frame.chain(0), Frame.body(0)),))
    r0, thd0 = 0.2, 3.0
    s0 = m.state(chain_q=[[0.0, r0]], chain_u=[[thd0, 0.0]], body_x=[(r0, 0, 0)],
                 body_v=[(0, r0 * thd0, 0)], body_omega=[(0, 0, thd0)])
    I0, mt = 0.02 + 0.004 + 0.4 * 0.5 * 0.05**2, 1.3 + 0.5

    def rhs(t, y):
        th, r, thd, rd = y
        return [thd, rd, -2 * mt * r * rd * thd / (I0 + mt * r * r), r * thd**2]

    err = {}
    for h in (1e-3, 5e-4):
        res = simulate(m, s0, h=h, t_final=1.0)
        assert res.status == "ok" and res.unconverged_steps == 0
        ref = solve_ivp(rhs, (0, 1.0), [0, r0, thd0, 0], t_eval=res.t, rtol=1e-12, atol=1e-12)
        err[h] = np.abs(res.q[:, :2] - ref.y[:2].T).max()
        assert res.q[-1, 1] > 3 * r0  # the slider really flew out
        assert res.drift[:, 0].max() < 1e-6  # the weld holds (measured 7.5e-7 m at h = 1e-3)
    assert err[5e-4] < 5e-4
    assert 1.8 < err[1e-3] / err[5e-4] < 2.2


@pytest.mark.parametrize("change, word", [
    (dict(placements=np.zeros((2, 4, 4))), "placements\\[0\\]"),
    (dict(placements=np.eye(4)), "placements must have shape"),
    (dict(axes=[[0, 0, 1.0], [0, 0, 2.0]]), "axes\\[1\\] must be a unit"),
    (dict(axes=[[0, 0, 1.0]]), "axes must have shape"),
    (dict(joint_types=("revolute", "helical")), "joint_types\\[1\\]"),
    (dict(joint_types=("revolute",)), "joint_types must have 2"),
    (dict(a=[0.1, 0.2]), "a is a DH parameter"),
    (dict(position_limits=[[0, 1], [1, 0]]), "position_limits"),
    (dict(velocity_limits=[1.0, 0.0]), "velocity_limits"),
    (dict(damping=[1.0, -1.0]), "damping"),
    (dict(joint_names=["j1"]), "joint_names"),
    (dict(link_names=["a", "b"]), "link_names"),
    (dict(collision=((), ())), "collision"),
])
def test_bad_placement_input(change, word):
    good = dict(placements=np.tile(np.eye(4), (2, 1, 1)), axes=[[0, 0, 1.0], [1.0, 0, 0]],
                joint_types=("revolute", "prismatic"), masses=[1.0, 1.0], com=np.zeros((2, 3)),
                inertia=np.full((2, 3), 0.01), convention="placements")
    with pytest.raises(ValueError, match=word):
        SerialChain(**{**good, **change})


def test_placements_need_their_convention():
    with pytest.raises(ValueError, match="placements needs convention='placements'"):
        SerialChain(a=[0.1], alpha=[0], d=[0], masses=[1], com=[[0, 0, 0]],
                    inertia=[[0.01] * 3], placements=[np.eye(4)])


def test_replace_keeps_a_placement_chain(mixed):
    r = mixed.replace(masses=2 * mixed.masses)
    assert r.convention == "placements" and r.joint_types == mixed.joint_types
    q = np.linspace(-1, 1, mixed.n)
    np.testing.assert_array_equal(D.fk(r, q), D.fk(mixed, q))
    assert np.all(r.prismatic == np.array([False, True, False, False, True]))
