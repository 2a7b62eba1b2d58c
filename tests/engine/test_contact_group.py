"""A :class:`nsmb.model.ContactGroup` on the engine's sparse path (:mod:`nsmb.engine.sparse`).

* three disks of different radius and mass in a box: the group on the sparse path and the same
  scene with one explicit :class:`nsmb.model.Contact` per pair on the dense path give the same
  trajectory to the solvers' tolerance;
* at every step of that run the impulses and the velocities satisfy the Signorini–Coulomb law
  with Newton's impact law, checked from the state with numpy (independently of the kernels);
* a head-on collision of two free disks with ``e = 1``: momentum and kinetic energy conserved,
  the post-impact velocities the analytic ones;
* bad groups raise ``ValueError`` naming the field.
"""

import math

import numpy as np
import pytest

from nsmb.engine import (
    CTRL_NONE,
    SOLVER_PROX,
    Records,
    StepControl,
    StepOptions,
    run_steps,
)
from nsmb.engine.sparse import make_sparse_work
from nsmb.model import (
    Box,
    ChainBody,
    Contact,
    ContactGroup,
    Disk,
    HalfPlane,
    Model,
    Pin,
    RigidBody,
    State,
)
from nsmb.robots.planar import planar_rr
from nsmb.simulate import simulate
from nsmb.stepping import make_work

TOL = 1e-10  # natural-map residual of both solvers (m/s)
RADII = (0.05, 0.04, 0.06)
MASSES = (1.0, 0.6, 1.5)
MU, E = 0.3, 0.5
PLANES = (HalfPlane("floor"), HalfPlane("left", (-0.3, 0.0), (1.0, 0.0)),
          HalfPlane("right", (0.3, 0.0), (-1.0, 0.0)))


def _disks():
    return tuple(RigidBody(f"d{i}", m, 0.5 * m * r * r, Disk(r))
                 for i, (r, m) in enumerate(zip(RADII, MASSES, strict=True)))


def _state0():
    # d0 rolls right along the floor into d1 at rest; d2 falls onto them and bounces
    q = np.array([-0.15, 0.05, 0.0, 0.1, 0.04, 0.0, 0.0, 0.3, 0.0])
    u = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2, -0.5, 3.0])
    return State(0.0, q, u)


def _group_model():
    bodies = _disks()
    return Model(bodies, PLANES, group=ContactGroup(tuple(b.name for b in bodies),
                                                    tuple(p.name for p in PLANES), mu=MU,
                                                    e=E))


def _dense_model():
    bodies = _disks()
    names = [b.name for b in bodies]
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    pairs += [(a, p.name) for a in names for p in PLANES]
    return Model(bodies, PLANES, contacts=tuple(Contact(a, b, mu=MU, e_N=E) for a, b in pairs))


@pytest.fixture(scope="module")
def runs():
    kw = {"h": 1e-3, "t_final": 0.6, "tol": TOL, "max_iter": 100_000}
    sparse = simulate(_group_model(), _state0(), **kw)
    dense = simulate(_dense_model(), _state0(), **kw)
    return sparse, dense


def test_group_equals_explicit_contacts_on_the_dense_path(runs):
    """The two paths solve the same per-step problems (the same index sets: both activate at
    ``g_N(q_M) <= gap_tol``, 1e-9 m, so that the disks resting on the floor after the impacts,
    whose gaps are ±1e-14 by round-off, stay closed on both) to the natural-map residual
    ``TOL``: each step's velocities differ by at most about ``|G| TOL`` (``|G|`` ≈ 3 here),
    600 steps by at most 2e-7 m/s, the positions by ``h`` times that sum. Observed:
    2.5e-9 m/s and 2.2e-10 m."""
    sparse, dense = runs
    assert np.all(sparse.status == 0) and np.all(dense.status == 0)
    assert np.all(sparse.residual <= TOL)
    n_dense = np.count_nonzero(dense.gap <= 1e-9, axis=1)  # the dense path's index sets
    np.testing.assert_array_equal(sparse.n_active, n_dense)
    # d0 hits d1 and d2 lands on them: disk-disk contacts beside the two on the floor
    assert sparse.n_active.max() == 3 and np.all(np.any(dense.gap[:, :3] <= 1e-9, axis=0))
    np.testing.assert_allclose(sparse.u, dense.u, atol=2e-7)
    np.testing.assert_allclose(sparse.q, dense.q, atol=1e-3 * 600 * 2e-7)
    assert sparse.lambda_n.shape == (600, 0)  # a group's contacts have no columns


def _contacts(q):
    """Brute-force index set at ``q``: ``(a, b, n, gap)`` (b = -1 - plane), normal b -> a."""
    out = []
    xy = q.reshape(-1, 3)[:, :2]
    for a in range(3):
        for j, p in enumerate(PLANES):
            n = np.array(p.normal)
            g = n @ (xy[a] - np.array(p.point)) - RADII[a]
            if g <= 0:
                out.append((a, -1 - j, n, g))
        for b in range(a + 1, 3):
            d = xy[a] - xy[b]
            dist = np.hypot(*d)
            if dist < RADII[a] + RADII[b]:
                out.append((a, b, d / dist, dist - RADII[a] - RADII[b]))
    return out


def _rel(c, u):
    """``(γ_N, γ_T)`` of contact ``c`` at velocities ``u`` (tangent ``(-n_y, n_x)``)."""
    a, b, n, _ = c
    t = np.array([-n[1], n[0]])
    ua = u.reshape(-1, 3)
    v = ua[a, :2].copy()
    w = -RADII[a] * ua[a, 2]
    if b >= 0:
        v -= ua[b, :2]
        w -= RADII[b] * ua[b, 2]
    return n @ v, t @ v + w


def test_complementarity_at_every_step():
    """Step by step through ``run_steps``: the impulses of the step's contacts (``Λ_N ≥ 0``,
    ``|Λ_T| ≤ μ Λ_N``) and ``ξ_N = γ_N^E + e γ_N^A ≥ 0``, ``Λ_N ξ_N = 0``, stick or slip
    opposite to the slip, all to the tolerance scale ``1e-9`` (``TOL`` on ``ξ`` times
    ``G``'s scale of about 100); ``u_E = u_free + M⁻¹ W Λ`` rebuilt with numpy."""
    model = _group_model()
    fm = model.flatten()
    s0 = _state0()
    w = make_work(fm)
    sw = make_sparse_work(fm, s0.q)
    opts = StepOptions(h=1e-3, solver=SOLVER_PROX, tol=TOL, max_iter=100_000, beta=0.0,
                       gap_tol=0.0)
    ctrl = StepControl(mode=CTRL_NONE, tau=np.zeros(9))
    e0 = np.zeros((1, 0))
    rec = Records(np.zeros((2, 9)), np.zeros((2, 9)), e0, e0, e0, e0, e0, e0, e0, e0,
                  np.zeros(1), *(np.zeros(1, np.int64) for _ in range(4)), np.zeros(1),
                  np.zeros(1, np.int64), PEN=np.zeros(1))
    q, u = s0.q.copy(), s0.u.copy()
    minv = np.array([[1 / m, 1 / m, 1 / (0.5 * m * r * r)] for r, m in
                     zip(RADII, MASSES, strict=True)]).ravel()
    checked = loaded = 0
    for _ in range(600):
        h = 1e-3
        qM = q + 0.5 * h * u
        cs = _contacts(qM)
        rec.Q[0], rec.U[0] = q, u
        assert run_steps(fm, w, opts, rec, 0, 1, 0.0, ctrl, pw=sw) == 1
        assert rec.STAT[0] == 0 and rec.NACT[0] == len(cs)
        got = {(int(sw.ca[c]), int(sw.cb[c])): (sw.ln[c], sw.lt[c]) for c in range(len(cs))}
        assert set(got) == {(a, b) for a, b, _, _ in cs}
        uf = u.copy()
        uf[1::3] -= h * 9.81
        uE = uf.copy()
        for c in cs:  # u_E = u_free + M^-1 W Λ
            a, b, n, _ = c
            ln, lt = got[(a, b)]
            t = np.array([-n[1], n[0]])
            p = ln * n + lt * t
            for body, sg in ((a, 1.0), (b, -1.0)):
                if body >= 0:
                    uE[3 * body:3 * body + 2] += sg * p * minv[3 * body]
                    uE[3 * body + 2] -= RADII[body] * lt * minv[3 * body + 2]
        np.testing.assert_allclose(rec.U[1], uE, atol=1e-12)
        for c in cs:
            ln, lt = got[(c[0], c[1])]
            gn_e, gt_e = _rel(c, uE)
            gn_a, _ = _rel(c, u)
            xi = gn_e + E * gn_a
            assert ln >= 0.0 and xi >= -1e-9 and abs(ln * xi) <= 1e-9 * max(ln, 1e-3)
            assert abs(lt) <= MU * ln + 1e-15
            if abs(lt) < MU * ln - 1e-9:
                assert abs(gt_e) <= 1e-9  # sticking
            elif abs(gt_e) > 1e-9 and ln > 0.0:
                assert lt * gt_e < 0.0  # sliding: friction opposes the slip
            checked += 1
            loaded += ln > 0.0
        q, u = rec.Q[1].copy(), rec.U[1].copy()
    assert checked >= 1000 and loaded >= 500


@pytest.mark.parametrize("m2", [1.0, 3.0])
def test_head_on_collision_with_e_1_conserves_momentum_and_energy(m2):
    """Two free disks on the x axis approach at ±1 m/s (no gravity, no planes). Newton's law
    with ``e = 1`` on the one impact step: ``v1' = ((m1 - e m2) v1 + (1 + e) m2 v2)/(m1 + m2)``
    and likewise ``v2'``; momentum exact to round-off (equal and opposite impulses), energy
    to the solver tolerance; no friction impulse (no tangential slip)."""
    m1, r = 1.0, 0.05
    bodies = (RigidBody("a", m1, 0.5 * m1 * r * r, Disk(r)),
              RigidBody("b", m2, 0.5 * m2 * r * r, Disk(r)))
    model = Model(bodies, gravity=(0.0, 0.0),
                  group=ContactGroup(("a", "b"), mu=0.5, e=1.0))
    s0 = State(0.0, np.array([-0.2, 0.0, 0.0, 0.2, 0.0, 0.0]),
               np.array([1.0, 0.0, 0.0, -1.0, 0.0, 0.0]))
    tr = simulate(model, s0, h=1e-3, t_final=0.3, tol=1e-12)
    assert np.all(tr.status == 0) and tr.n_active.sum() >= 1
    v1, v2 = 1.0, -1.0
    v1e = ((m1 - m2) * v1 + 2 * m2 * v2) / (m1 + m2)
    v2e = ((m2 - m1) * v2 + 2 * m1 * v1) / (m1 + m2)
    np.testing.assert_allclose(tr.u[-1], [v1e, 0, 0, v2e, 0, 0], atol=1e-11)
    p = m1 * tr.u[:, 0] + m2 * tr.u[:, 3]
    np.testing.assert_allclose(p, m1 * v1 + m2 * v2, atol=1e-14)
    ke = 0.5 * m1 * tr.u[:, 0] ** 2 + 0.5 * m2 * tr.u[:, 3] ** 2
    np.testing.assert_allclose(ke, 0.5 * m1 + 0.5 * m2, rtol=1e-11)
    assert tr.q[-1, 0] < tr.q[-1, 3]  # apart again, in order


def test_sparse_options_reach_the_step():
    """A fixed sweep cap (``max_iter``) and no Lemke fallback: no step sweeps more."""
    tr = simulate(_group_model(), _state0(), h=1e-3, t_final=0.3, tol=1e-14, max_iter=3,
                  sparse_options={"lemke_max": -1})
    assert tr.iterations.max() == 3 and np.all(tr.method == 1)
    assert np.all((tr.status == 1) == (tr.residual > 1e-14))


@pytest.mark.parametrize("kw,field", [
    ({"bodies": ()}, "bodies"), ({"bodies": "d0"}, "bodies"), ({"mu": -1.0}, "mu"),
    ({"e": 2.0}, "e"), ({"grid": (0.0, 0.0, -1.0, 1.0)}, "grid"),
])
def test_bad_group_fields_raise(kw, field):
    base = {"bodies": ("d0", "d1"), "planes": (), "mu": 0.1, "e": 0.0}
    with pytest.raises(ValueError, match=field):
        ContactGroup(**{**base, **kw})


def test_group_members_are_checked_against_the_model():
    disks = _disks()
    box = RigidBody("box", 1.0, 1.0, Box(0.1, 0.1))
    with pytest.raises(ValueError, match="Disk shape.*'box'"):
        Model((*disks, box), PLANES, group=ContactGroup(("d0", "box")))
    with pytest.raises(ValueError, match="Disk shape.*'nope'"):
        Model(disks, PLANES, group=ContactGroup(("d0", "nope")))
    with pytest.raises(ValueError, match="fixed HalfPlanes.*'belt'"):
        Model(disks, (HalfPlane("belt", velocity=(1.0, 0.0)),),
              group=ContactGroup(("d0",), ("belt",)))
    with pytest.raises(ValueError, match="fixed HalfPlanes.*'table'"):
        Model(disks, (HalfPlane("table", amplitude=(0.0, 0.01), angular_frequency=20.0),),
              group=ContactGroup(("d0",), ("table",)))
    with pytest.raises(ValueError, match="contacts="):
        Model(disks, PLANES, contacts=(Contact("d0", "floor"),),
              group=ContactGroup(("d0", "d1")))
    with pytest.raises(ValueError, match="constraints="):
        Model(disks, constraints=(Pin("d0", "world"),), group=ContactGroup(("d0",)))
    chain = ChainBody("arm", planar_rr(1.0, 1.0, 1.0, 1.0, gravity=9.81))
    with pytest.raises(ValueError, match="rigid bodies.*ChainBody 'arm'"):
        Model((*disks, chain), group=ContactGroup(("d0",)))
    with pytest.raises(ValueError, match="solver"):
        simulate(_group_model(), _state0(), h=1e-3, t_final=0.01, solver="lemke")
    with pytest.raises(ValueError, match="sparse_options"):
        simulate(_dense_model(), _state0(), h=1e-3, t_final=0.01, sparse_options={})
    assert math.isnan(_group_model().flatten().cg_par[2])  # no grid: the start's bounding box
