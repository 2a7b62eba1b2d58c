"""Position projection of active contacts (``simulate(..., projection=True)``, nsmb.projection).

Physics checks: a penetration is removed by moving positions only (the velocities are those
of the unprojected scheme, so no energy is injected); over a long resting contact the gaps
stay within the projection tolerance; a disk sliding off a fixed peg (two curved profiles,
the grasp's situation) stays closed until the analytic detachment angle cos θ = 2/3 cos θ0
and converges at first order, where the plain velocity-level scheme opens and recloses the
contact a number of times ∝ 1/h; the compiled loop equals the numpy reference step.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from nsmb.model import (
    Box,
    ChainBody,
    Contact,
    Disk,
    FixedCircle,
    HalfPlane,
    Model,
    RigidBody,
    State,
    Weld,
)
from nsmb.projection import mixed_lcp_pgs
from nsmb.robots.planar import planar_rr
from nsmb.simulate import simulate
from nsmb.studies import get_scene
from tests.engine.reference_step import _mixed_lcp_enumerate, reference_run

G = 9.81


def _incline(delta=0.0, mu=0.5, theta_deg=20.0):
    sc = get_scene("block-incline")
    setup = sc.build(sc.params({"mu": mu, "theta_deg": theta_deg}))
    n = np.array(setup.model.obstacles[0].normal)
    q0 = np.array(setup.state0.q)
    q0[:2] -= delta * n                      # push the box into the incline by delta
    return setup.model, State(0.0, q0, np.zeros(3)), n


def test_penetration_is_removed_by_positions_only_and_stays_within_tol_over_20_s():
    """Box sticking on an incline (tan θ < μ), started 0.1 mm inside it, 20 s at h = 1e-3,
    loose solver tolerance 1e-6 (its velocity residue lets the plain scheme sink further)."""
    delta, h, tf, ptol = 1e-4, 1e-3, 20.0, 1e-11
    model, s0, n = _incline(delta)
    off = simulate(model, s0, h=h, t_final=tf, tol=1e-6)
    on = simulate(model, s0, h=h, t_final=tf, tol=1e-6, projection=True, projection_tol=ptol)
    # the plain scheme keeps the penetration for ever (velocity-level Signorini only)
    bottom = slice(0, 2)                     # the two lower corners carry the box
    assert off.gap[:, bottom].max() < -delta + 1e-8
    # projected: closed from the first step on, and within the tolerance for 20 s
    assert on.gap[1:, bottom].min() >= -ptol and on.gap[1:, bottom].max() <= ptol
    assert on.gap[:, 2:].min() > 0.09        # the upper corners never touch
    assert on.projection_residual.max() <= ptol and on.metadata["projection_steps"] >= 1
    # positions only: the velocities (and impulses) are those of the unprojected run, the
    # box was lifted along the normal by delta, nothing injected kinetic energy (equal up
    # to the solver's tolerance 1e-6 N s, whose iterates depend on the pose)
    np.testing.assert_allclose(on.u, off.u, rtol=0, atol=1e-9)
    np.testing.assert_allclose(on.lambda_n, off.lambda_n, rtol=0, atol=1e-9)
    np.testing.assert_allclose(on.q[-1, :2] - off.q[-1, :2], delta * n, rtol=0, atol=1e-8)
    assert abs(on.q[-1, 2] - off.q[-1, 2]) < 1e-8
    # the complementarity residual of the step problem is still measured every step
    assert on.residual.shape == (on.n_steps,) and on.residual.max() <= 1e-6
    assert np.all(on.status == 0)


def _peg_model(th0=0.1, r=0.05, R0=0.15):
    model = Model(bodies=(RigidBody("disk", 1.0, 0.5 * r * r, Disk(r)),),
                  obstacles=(FixedCircle("peg", (0.0, 0.0), R0),),
                  contacts=(Contact("disk", "peg", mu=0.0),), gravity=(0.0, -G))
    R = R0 + r
    return model, State(0.0, [R * math.sin(th0), R * math.cos(th0), 0.0], [0.0, 0.0, 0.0]), R


@pytest.fixture(scope="module")
def peg_runs():
    """Frictionless disk released 0.1 rad off the top of a fixed peg, to 0.45 s."""
    model, s0, R = _peg_model()
    out = {}
    for proj in (False, True):
        for h in (1e-3, 5e-4, 2.5e-4):
            out[proj, h] = simulate(model, s0, h=h, t_final=0.45, projection=proj)
    return out, R


def _theta(tr):
    return np.arctan2(tr.q[:, 0], tr.q[:, 1])


def test_disk_sliding_off_a_peg_stays_closed_until_the_analytic_detachment(peg_runs):
    runs, R = peg_runs
    th0 = 0.1
    th_d = math.acos(2.0 / 3.0 * math.cos(th0))     # N = m g (3 cos θ - 2 cos θ0) = 0
    sol = solve_ivp(lambda t, y: [y[1], G / R * math.sin(y[0])], (0.0, 1.0), [th0, 0.0],
                    rtol=1e-12, atol=1e-12, dense_output=True,
                    events=lambda t, y: y[0] - th_d)
    t_d = float(sol.t_events[0][0])
    det = {}
    for h in (1e-3, 5e-4, 2.5e-4):
        on, off = runs[True, h], runs[False, h]
        # plain scheme: the gap creeps open on the curved profiles, the disk flies one step
        # and recloses with an e = 0 impact, over and over, ∝ 1/h times
        n_open = sum(e["type"] == "open" for e in off.events)
        assert n_open >= 10 * (1e-3 / h)
        # projected: one close (t = 0) and one open (the detachment), nothing between
        assert [e["type"] for e in on.events] == ["close", "open"]
        loaded = np.nonzero(on.lambda_n[:, 0] > 0)[0]
        assert np.all(np.diff(loaded) == 1)          # loaded without a gap until it leaves
        assert on.gap[loaded].min() >= -1e-10 and on.gap[loaded].max() <= 1e-10
        k = loaded[-1]
        det[h] = (on.t[k], _theta(on)[k])
        assert on.residual.max() <= 1e-9 and np.all(on.status == 0)
    # the detachment converges to the analytic one, error ∝ h
    err = [abs(det[h][1] - th_d) for h in (1e-3, 5e-4, 2.5e-4)]
    assert err[0] < 0.01 and err[2] < err[0] / 3, err
    assert abs(det[2.5e-4][0] - t_d) < 2e-3
    # first order in h on the way (θ(0.3 s) against the ODE of the sliding disk)
    e = [abs(_theta(runs[True, h])[int(round(0.3 / h))] - sol.sol(0.3)[0])
         for h in (1e-3, 5e-4, 2.5e-4)]
    assert 1.7 < e[0] / e[1] < 2.3 and 1.7 < e[1] / e[2] < 2.3, e


def test_compiled_loop_equals_reference_step_with_projection():
    """Disk on the peg (one loaded row each step, curved: Newton on the gap) and a box
    dropped flat onto a plane (impact, corner rows), both against the numpy reference."""
    model, s0, _ = _peg_model(th0=0.3)
    n, h = 80, 1e-3
    tr = simulate(model, s0, h=h, t_final=n * h, projection=True, tol=1e-12)
    Q, U, LN, _ = reference_run(model, s0, h, n, projection=True)
    assert tr.metadata["projection_steps"] > n // 2
    assert tr.q == pytest.approx(Q, abs=1e-9)
    assert tr.u == pytest.approx(U, abs=1e-9)
    assert tr.lambda_n == pytest.approx(LN, abs=1e-9)
    box = Model(bodies=(RigidBody("box", 1.0, 0.01, Box(0.1, 0.05)),),
                obstacles=(HalfPlane("ground"),),
                contacts=(Contact("box", "ground", mu=0.3),), gravity=(0.0, -G))
    sb = State(0.0, [0.0, 0.0535, 0.02], [0.2, -0.3, 0.0])   # lower corner 1.5 mm up
    tr = simulate(box, sb, h=h, t_final=n * h, projection=True, tol=1e-12)
    Q, U, LN, _ = reference_run(box, sb, h, n, projection=True)
    # after any step in which a corner carried load, its next midpoint gap is >= -tol (the
    # impact step's own midpoint gap, before the projection, is the scheme's O(h v))
    assert tr.metadata["projection_steps"] >= 1
    assert tr.gap[1:][tr.lambda_n[:-1] > 0].min() >= -1e-10
    assert tr.gap.min() < -1e-5
    assert tr.q == pytest.approx(Q, abs=1e-9)
    assert tr.u == pytest.approx(U, abs=1e-9)


def test_projection_holds_bilateral_rows_and_matches_reference():
    """An arm with a disk welded to its tip falls onto the ground: the projection moves
    along the weld (W_B^T Δq = 0), its second-order remainder is closed again by the weld's
    own β-correction."""
    chain = planar_rr(base=(0.0, 0.5))
    q_arm = np.array([-1.3, 0.5])
    tip = chain.point(q_arm)
    phi = float(q_arm.sum())
    model = Model(bodies=(ChainBody("arm", chain), RigidBody("disk", 0.5, 0.0025, Disk(0.1))),
                  obstacles=(HalfPlane("ground", (0.0, tip[1] - 0.1 - 1e-3)),),
                  contacts=(Contact("disk", "ground", mu=0.3),),
                  constraints=(Weld("arm", "disk", (0.3, 0.0), (0.0, 0.0), phi),))
    s0 = State(0.0, [*q_arm, *tip, 0.0], np.zeros(5))
    n, h = 60, 1e-3
    tr = simulate(model, s0, h=h, t_final=n * h, projection=True, tol=1e-12)
    off = simulate(model, s0, h=h, t_final=n * h, tol=1e-12)
    assert tr.metadata["projection_steps"] >= 1
    assert tr.gap[1:][tr.lambda_n[:-1] > 0].min() >= -1e-10
    assert off.gap[1:][off.lambda_n[:-1] > 0].min() < -1e-5      # the impact's penetration
    weld = [np.linalg.norm(chain.point(q[:2]) - q[2:4]) for q in tr.q]
    weld_off = [np.linalg.norm(chain.point(q[:2]) - q[2:4]) for q in off.q]
    # the impact's 8e-5 m correction leaves O(Δq²/ℓ) ≈ 2e-8 m on top of the plain scheme's
    # remainder, gone at the end. The plain remainder at q_E is (1 − β) g_B(q_M) + h²κ/8 =
    # 3h²κ/8 with the default β = 1/2 (measured 3.72e-8; 1.34e-8 = h²κ/8 with β = 1, 2.8×);
    # the projection's part is 2.0e-8 (β = 1: 1.7e-8)
    assert max(weld_off) < 4e-8
    assert max(weld) < max(weld_off) + 2.5e-8
    assert weld[-1] < 1.1 * weld_off[-1] + 1e-10
    Q, U, _, _ = reference_run(model, s0, h, n, projection=True)
    assert tr.q == pytest.approx(Q, abs=1e-8)


def test_mixed_lcp_kernel_agrees_with_enumeration():
    rng = np.random.default_rng(5)
    for _ in range(50):
        m = int(rng.integers(1, 6))
        A = rng.normal(size=(m, m + 2))
        Gm = A @ A.T + 0.05 * np.eye(m)
        c = rng.normal(size=m)
        n_eq = int(rng.integers(0, m + 1))
        P, w = np.zeros(m), np.zeros(m)
        it, res = mixed_lcp_pgs(Gm, c, n_eq, P, w, 1e-13, 100_000)
        assert res <= 1e-13, (it, res)
        np.testing.assert_allclose(P, _mixed_lcp_enumerate(Gm, c, n_eq), atol=1e-9)


@pytest.mark.parametrize("kw,name", [({"projection": "yes"}, "projection"),
                                     ({"projection": 1}, "projection"),
                                     ({"projection": True, "projection_tol": 0.0},
                                      "projection_tol"),
                                     ({"projection": True, "projection_tol": float("nan")},
                                      "projection_tol"),
                                     ({"projection": True, "projection_max_iter": 0},
                                      "projection_max_iter"),
                                     ({"projection": True, "projection_max_iter": 2.5},
                                      "projection_max_iter")])
def test_bad_projection_input_names_the_parameter(kw, name):
    model, s0, _ = _incline()
    with pytest.raises(ValueError, match=name):
        simulate(model, s0, h=1e-3, t_final=0.01, **kw)


def test_default_off_writes_no_projection_arrays(tmp_path):
    from nsmb.trajectory import Trajectory

    model, s0, _ = _incline(1e-4)
    off = simulate(model, s0, h=1e-3, t_final=0.05)
    assert off.projection_residual is None and "projection_max_residual" not in off.stats()
    on = simulate(model, s0, h=1e-3, t_final=0.05, projection=True)
    back = Trajectory.load(on.save(tmp_path / "t.npz"))
    np.testing.assert_array_equal(back.projection_residual, on.projection_residual)
    np.testing.assert_array_equal(back.projection_iterations, on.projection_iterations)
    assert Trajectory.load(off.save(tmp_path / "o.npz")).projection_residual is None


def test_bouncing_ball_keeps_its_apexes_and_comes_to_rest_with_the_projection():
    """e = 0.8: a rebounding impact only gets the push-out row (closing it would pull the
    ball back to the ground), and Newton's law acts on resolvable impacts only, so the
    Zeno tail ends (t∞ ≈ 4.06 s) instead of bouncing at g h for ever."""
    sc = get_scene("bouncing-ball")
    setup = sc.build(sc.params({}))
    h = 1e-4
    runs = {p: simulate(setup.model, setup.state0, h=h, t_final=6.0, projection=p)
            for p in (False, True)}
    apex = {}
    for p, tr in runs.items():
        uy = tr.u[:, 1]
        k = np.nonzero((uy[:-1] > 0) & (uy[1:] <= 0))[0][:6]
        apex[p] = tr.q[k, 1]
    exact = 1.0 * 0.8 ** (2 * np.arange(1, 7)) + 0.1
    assert np.max(np.abs(apex[True] - exact) / exact) < 5e-4
    assert np.max(np.abs(apex[True] - apex[False])) < 5e-5
    on = runs[True]
    late = [e for e in on.events if e["time"] > 4.2]
    assert late == [] and len(on.events) <= len(runs[False].events)
    k = int(round(4.2 / h))
    assert np.abs(on.q[k:, 1] - 0.1).max() <= 1e-10 and np.abs(on.u[k:, 1]).max() < 1e-9
