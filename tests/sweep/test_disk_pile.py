"""``disk-pile`` (issue 10): N = 10 stays in the box with every step solved to tolerance; the
grid broad phase finds exactly the all-pairs contact set; the compiled residual agrees with
``contact``'s dense natural-map residual on the assembled ``G = W^T M^-1 W``."""

from pathlib import Path

import numpy as np
import pytest

import nsmb.engine.sparse as S
from contact.kernels import natural_map_residual_planar
from nsmb.model import ContactGroup, Disk, HalfPlane, Model, RigidBody
from nsmb.studies import run_scene
from nsmb.studies.disk_pile.scene import DEFAULTS, DiskPile, body_data, initial_positions
from tests.sweep.step_checks import assert_solves_step_like_lemke, contact_problem


@pytest.fixture(scope="module")
def traj10():
    return run_scene("disk-pile", {"n": 10})


def test_n10_inside_box_and_every_step_solved(traj10):
    md = traj10.metadata
    tol = DEFAULTS["tol"]
    assert traj10.n_steps == 2000
    assert np.all(traj10.status == 0), md
    assert np.all(traj10.residual <= tol)
    r, w = DEFAULTS["r"], md["width"]
    x, y = traj10.q[:, 0::3], traj10.q[:, 1::3]
    pen = md["max_penetration"]
    assert pen < 0.1 * r  # impacts at ~5 m/s with h = 1e-3 sink at most v h ~ 5 mm
    assert np.all(np.abs(x) <= w / 2 - r + pen + 1e-12)
    assert np.all(y >= r - pen - 1e-12)
    assert md["inside"]
    # the pile comes to rest (e = 0.5 dissipates): final kinetic energy ≪ the drop's
    v2 = traj10.u[-1, 0::3] ** 2 + traj10.u[-1, 1::3] ** 2
    drop = 10 * DEFAULTS["g"] * (y[0].mean() - r)
    assert 0.5 * v2.sum() < 1e-3 * drop
    # contacts at rest: at least every disk on something
    assert traj10.n_active[-1] >= 10


def test_start_matches_pymunk_peer_grid():
    xy, width = initial_positions(10, 0.05, 1)
    rng = np.random.default_rng(1)
    assert width == 1.0
    r = 0.05
    per_row = max(1, int(width / (2.4 * r)))  # the peer script's expressions, verbatim
    for i in range(10):
        row, col = divmod(i, per_row)
        assert xy[i, 0] == -width / 2 + 1.2 * r + col * 2.4 * r + rng.uniform(-0.1, 0.1) * r
        assert xy[i, 1] == 2 * r + row * 2.4 * r + 0.2


@pytest.mark.parametrize("unequal", [False, True])
def test_broad_phase_equals_all_pairs(unequal):
    """Equal disks, and radii drawn in [r/2, r] (the grid cell is the largest diameter)."""
    rng = np.random.default_rng(3)
    n, r, half_w = 300, 0.05, 1.0
    xm = rng.uniform(-half_w + 0.02, half_w - 0.02, n)
    ym = rng.uniform(0.01, 1.5, n)
    rad = rng.uniform(0.5 * r, r, n) if unequal else np.full(n, r)
    rad[0] = r
    planes = (HalfPlane("floor"), HalfPlane("left", (-half_w, 0.0), (1.0, 0.0)),
              HalfPlane("right", (half_w, 0.0), (-1.0, 0.0)))
    bodies = tuple(RigidBody(f"d{i}", 1.0, 1.0, Disk(rad[i])) for i in range(n))
    # grid lower than the disks: the top row clamps
    fm = Model(bodies, planes, group=ContactGroup(tuple(b.name for b in bodies),
                                                  ("floor", "left", "right"),
                                                  grid=(-half_w, 0.0, half_w, 1.0))).flatten()
    ws = S.make_sparse_work(fm, np.zeros(3 * n))
    nc = S.detect(xm, ym, n, fm.cg_bd, fm.cg_pp, fm.cg_pn, 0.0, ws.gf[0], ws.gf[1], ws.gf[2],
                  ws.gi[0], ws.gi[1], ws.cell_of, ws.cell_start, ws.cursor, ws.order, ws.ca,
                  ws.cb, ws.nx, ws.ny, ws.gap)
    got = set(zip(ws.ca[:nc].tolist(), ws.cb[:nc].tolist(), strict=True))
    assert len(got) == nc  # no pair twice
    d = np.hypot(xm[:, None] - xm[None], ym[:, None] - ym[None])
    want = {(i, j) for i in range(n) for j in range(i + 1, n) if d[i, j] < rad[i] + rad[j]}
    want |= {(i, -1) for i in range(n) if ym[i] - rad[i] <= 0}
    want |= {(i, -2) for i in range(n) if xm[i] + half_w - rad[i] <= 0}
    want |= {(i, -3) for i in range(n) if half_w - xm[i] - rad[i] <= 0}
    assert got == want
    assert len(want) > (200 if unequal else 400)  # a dense test, not an empty one
    for c in range(nc):
        a, b = ws.ca[c], ws.cb[c]
        if b >= 0:
            np.testing.assert_allclose(ws.gap[c], d[a, b] - rad[a] - rad[b], atol=1e-14)


def test_compiled_step_solves_contacts_dense_problem():
    p = dict(DEFAULTS, n=30)
    pile = DiskPile(p, 1e-3)
    for _ in range(700):  # into the impacts of the first layer
        pile.step(1)
        if pile._one["nc"][0] >= 8:
            break
    prob, nc = contact_problem(pile)
    assert nc >= 8
    pile.step(1)
    assert pile._one["st"][0] == 0
    ws = pile.sw
    lam = np.concatenate([ws.ln[:nc], ws.lt[:nc]])
    xi = np.zeros(2 * nc)
    res = natural_map_residual_planar(prob.G, prob.c, prob.mu, 0, lam, xi)
    assert res <= p["tol"]
    np.testing.assert_allclose(res, pile._one["res"][0], atol=1e-12)
    # the step's new velocity is u_free + M^-1 W lam
    assert np.all(lam[:nc] >= 0) and np.all(np.abs(lam[nc:]) <= 0.3 * lam[:nc] + 1e-15)


@pytest.mark.parametrize("key,val", [("n", 0), ("r", -1.0), ("mu", -0.1), ("e", 1.5),
                                     ("tol", 0.0), ("max_iter", 0), ("aa_mem", -1),
                                     ("aa_start", -2)])
def test_bad_parameters_raise(key, val):
    with pytest.raises(ValueError, match=key):
        DiskPile(dict(DEFAULTS, **{key: val}), 1e-3)


FIXTURES = Path(__file__).resolve().parent / "fixtures"


@pytest.mark.parametrize("aa_mem", [0, 10])
@pytest.mark.parametrize("name", ["disk_pile_hard_n30.npz", "disk_pile_hard_n100.npz"])
def test_hard_step_converges_and_agrees_with_lemke(name, aa_mem):
    """Saved hardest steps of N = 30 / 100 runs (tests/sweep/fixtures/make_disk_pile_fixtures.py).

    The previous solver (relaxation-halving guard + cold restart at max_iter/2) stalled on the
    N = 100 one at a residual of 2e-6 even with 1e5 sweeps; Siconos' own 2-D NSGS needs the
    same ~6e4 sweeps, its Lemke ~300 pivots. The step's solver (the default plain NSGS,
    ``aa_mem = 0``, and the Anderson-accelerated option) must converge, the residual
    recomputed by ``contact`` on the independently assembled dense problem must be <= tol, and
    the body velocities must agree with ``contact``'s Lemke solution (the impulses need not:
    the hexagonal pile is hyperstatic, G is rank deficient, the impulse set is not a point).
    """
    d = dict(np.load(FIXTURES / name))
    nc, n = int(d["nc"]), d["fx"].shape[0]
    tol = DEFAULTS["tol"]

    def solve(bd):
        """The solver on copies, with per-disk data ``bd`` (an array, or the equal disks'
        tuple: the specialisation the scene runs)."""
        ln, lt = d["ln"].copy(), d["lt"].copy()
        ux, uy, uw = np.zeros(n), np.zeros(n), np.zeros(n)
        args = (nc, d["ca"], d["cb"], d["nx"], d["ny"], d["gpre"], ln, lt, d["fx"], d["fy"],
                d["fw"], ux, uy, uw, bd, float(d["mu"]), float(d["e"]), tol,
                DEFAULTS["max_iter"], DEFAULTS["omega"])
        m2, z = 2 * nc, np.zeros
        if aa_mem == 0:
            out = S.pgs(*args, z((nc, 2)))
        else:
            out = S.nsgs_aa(*args, DEFAULTS["aa_start"], z(m2), z(m2), z(m2), z((aa_mem, m2)),
                            z((aa_mem, m2)), z((aa_mem, aa_mem)), z((aa_mem, aa_mem)),
                            z(aa_mem), z(aa_mem), z((nc, 2)))
        return out, ln, lt, ux, uy

    bd = body_data(d)
    (its, st, res), ln, lt, ux, uy = solve(bd)
    # the equal-disk specialisation executes the same operations: the same bits
    same = solve(tuple(bd[0]))
    assert same[0] == (its, st, res)
    for a, b in zip(same[1:], (ln, lt, ux, uy), strict=True):
        np.testing.assert_array_equal(a, b)
    assert st == S.CONVERGED and res <= tol, (its, st, res)
    assert_solves_step_like_lemke(d, np.concatenate([ln, lt]), res, ux, tol, uy=uy)
