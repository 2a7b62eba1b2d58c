"""The bilateral rows' drift gain β (spatial and planar engines).

The weld rows impose ``W_Bᵀ u_E = −(2β/h) g_B(q_M)``, so to first order the weld error
propagates from midpoint to midpoint as ``g_B(q_M') = (1 − 2β) g_B(q_M)``. The default
β = 1/2 is deadbeat there; β = 1 leaves an undamped alternating
mode that a rigid contact in the loop turns into motion (docs/fixed-grasp.md, "Weld
stabilisation β").
"""

import dataclasses

import numpy as np
import pytest

from nsmb.model import ChainBody, Contact, Disk, HalfPlane, Model, RigidBody, State, Weld
from nsmb.robots import ee_pose
from nsmb.robots.planar import planar_rr
from nsmb.simulate import BILATERAL_BETA
from nsmb.simulate import simulate as simulate_planar
from nsmb.spatial import Frame, PointContact, SpatialModel, simulate
from nsmb.spatial.diagnostics import alternating_part, midpoint_weld_errors
from nsmb.spatial.simulate import BETA_DEFAULT
from tests.fixed.test_spatial_step import _welded_pendulum


def _midpoint_weld_errors(model, r, h):
    return midpoint_weld_errors(model, r.q, r.u, h)


def _perturbed_pendulum_at_rest():
    """The welded pendulum without gravity, at rest, its ball displaced 1 µm (and turned
    1 µrad) off the weld: the weld error is the only thing that moves it."""
    m0, s0, _ = _welded_pendulum()
    chain = dataclasses.replace(m0.chains[0], gravity=np.zeros(3))
    m = SpatialModel(chains=(chain,), bodies=m0.bodies, welds=m0.welds, gravity=np.zeros(3))
    q = np.array(s0.q, dtype=float)
    q[1:4] += (1e-6, -0.5e-6, 0.7e-6)  # ball position (after the one joint)
    q[5] += 0.5e-6                     # quaternion x: a ≈ 1 µrad turn
    q[4:8] /= np.linalg.norm(q[4:8])
    return m, type(s0)(s0.t, q, np.zeros_like(np.asarray(s0.u, dtype=float)))


@pytest.mark.parametrize("beta", [1.0, 0.5, 0.25, 0.0])
def test_midpoint_weld_error_recursion(beta):
    # g_B(q_M) of step k+1 = (1 − 2β) g_B(q_M) of step k, to first order in the 1e-6 error
    m, s0 = _perturbed_pendulum_at_rest()
    h = 1e-3
    r = simulate(m, s0, h=h, t_final=6 * h, beta=beta, tol=1e-14)
    g = _midpoint_weld_errors(m, r, h)
    e0 = np.abs(g[0]).max()
    assert e0 > 5e-7
    for k in range(1, 6):
        np.testing.assert_allclose(g[k], (1 - 2 * beta) ** k * g[0], rtol=0, atol=1e-5 * e0)


def test_default_beta_is_deadbeat_at_the_midpoints():
    # the default removes a weld error in one step instead of flipping its sign (β = 1)
    assert BETA_DEFAULT == 0.5 and BILATERAL_BETA == 0.5
    m, s0 = _perturbed_pendulum_at_rest()
    h = 1e-3
    r = simulate(m, s0, h=h, t_final=4 * h, tol=1e-14)
    assert r.meta["beta"] == 0.5
    g = _midpoint_weld_errors(m, r, h)
    assert np.abs(g[1:]).max() < 1e-5 * np.abs(g[0]).max()


def _pendulum_on_floor():
    m0, s0, _ = _welded_pendulum(q0=-np.pi / 2 + 0.5)
    z_floor = ee_pose(m0.chains[0], [-np.pi / 2 + 0.3])[2, 3] - 0.05
    floor = PointContact(Frame.body(0), 0.05, (0, 0, z_floor), (0, 0, 1))
    return SpatialModel(chains=m0.chains, bodies=m0.bodies, welds=m0.welds,
                        contacts=(floor,)), s0


def test_welded_pendulum_rests_on_a_rigid_floor_without_the_projection():
    # the welded pendulum swings from 0.5 rad onto a frictionless rigid floor meeting the ball
    # at 0.3 rad (e = 0), plain step. Default β = 1/2: it comes to rest on the floor (inside
    # it by the impact's velocity-level penetration, 2.4e-4 m), weld closed, Λ_N > 0 every
    # step. β = 1: Λ_N alternates with 0 and the ball walks out (measured |u| 5e-3 at 2 s)
    m, s0 = _pendulum_on_floor()
    h = 1e-3
    r = simulate(m, s0, h=h, t_final=1.5)
    assert r.status == "ok" and r.unconverged_steps == 0
    rest = r.t[1:] > 0.5
    assert np.all(r.lambda_n[rest, 0] > 0)
    assert np.abs(r.u[-1]).max() < 1e-7
    assert r.drift[rest].max() < 1e-10
    np.testing.assert_allclose(r.gap[-1, 0], -2.4e-4, atol=1e-5)  # the impact step's
    old = simulate(m, s0, h=h, t_final=1.5, beta=1.0)
    assert np.count_nonzero(old.lambda_n[rest, 0] == 0) > 0.4 * rest.sum()
    assert np.abs(old.u[-1]).max() > 1e-4


def _planar_weld(gravity=9.81, floor=True):
    chain = planar_rr(base=(0.0, 0.5), gravity=gravity)
    q_arm = np.array([-1.3, 0.5])
    tip = chain.point(q_arm)
    obst = (HalfPlane("ground", (0.0, tip[1] - 0.1 - 1e-3)),) if floor else ()
    cts = (Contact("disk", "ground", mu=0.3),) if floor else ()
    model = Model(bodies=(ChainBody("arm", chain), RigidBody("disk", 0.5, 0.0025, Disk(0.1))),
                  obstacles=obst, contacts=cts, gravity=(0.0, -gravity),
                  constraints=(Weld("arm", "disk", (0.3, 0.0), (0.0, 0.0), float(q_arm.sum())),))
    return model, chain, q_arm, tip


def _planar_weld_error(chain, q, phi):
    return np.array([*(chain.point(q[:2]) - q[2:4]), q[0] + q[1] - q[4] - phi])


@pytest.mark.parametrize("beta", [1.0, 0.5, 0.0])
def test_planar_midpoint_weld_error_recursion(beta):
    # the planar engine's bilateral rows: the same recursion (1 − 2β) at the midpoints
    model, chain, q_arm, tip = _planar_weld(gravity=0.0, floor=False)
    phi = float(q_arm.sum())
    q0 = np.array([*q_arm, *(tip + (1e-6, -0.6e-6)), 0.8e-6])
    h = 1e-3
    tr = simulate_planar(model, State(0.0, q0, np.zeros(5)), h=h, t_final=6 * h,
                         bilateral_beta=beta, tol=1e-14)
    g = np.array([_planar_weld_error(chain, tr.q[k] + 0.5 * h * tr.u[k], phi)
                  for k in range(6)])
    for k in range(1, 6):
        np.testing.assert_allclose(g[k], (1 - 2 * beta) ** k * g[0], rtol=0,
                                   atol=1e-5 * np.abs(g[0]).max())
    if beta == BILATERAL_BETA:
        assert np.abs(g[1:]).max() < 1e-5 * np.abs(g[0]).max()


def test_planar_welded_arm_rests_on_a_rigid_floor():
    # an RR arm with a disk welded to its tip falls onto a rigid floor (μ = 0.3) and sticks:
    # with the default β = 1/2 it is at rest (measured |u| 1.6e-9 after 2 s); β = 1's
    # alternating mode, rectified by the contact, keeps it creeping (measured 7.8e-4)
    model, chain, q_arm, tip = _planar_weld()
    s0 = State(0.0, [*q_arm, *tip, 0.0], np.zeros(5))
    h = 1e-3
    tr = simulate_planar(model, s0, h=h, t_final=1.5)
    assert tr.n_unconverged == 0 and tr.metadata["bilateral_beta"] == 0.5
    late = tr.t > 1.0
    assert np.abs(tr.u[late]).max() < 1e-7
    old = simulate_planar(model, s0, h=h, t_final=1.5, bilateral_beta=1.0)
    assert np.abs(old.u[late]).max() > 1e-4


@pytest.mark.parametrize("bad", [-0.1, 1.5, "x", None, True])
def test_planar_bilateral_beta_rejected(bad):
    model, chain, q_arm, tip = _planar_weld(floor=False)
    with pytest.raises(ValueError, match="bilateral_beta"):
        simulate_planar(model, State(0.0, [*q_arm, *tip, 0.0], np.zeros(5)), h=1e-3,
                        t_final=1e-3, bilateral_beta=bad)


def test_alternating_part_and_bad_input():
    k = np.arange(200.0)
    smooth = np.sin(0.001 * k)  # second difference / 4: 2.5e-7 sin
    x = np.column_stack([smooth, smooth + 3e-3 * (-1.0) ** k])
    a = alternating_part(x)
    assert a[0] < 3e-7 and abs(a[1] - 3e-3) < 1e-6
    m, s0 = _perturbed_pendulum_at_rest()
    with pytest.raises(ValueError, match="h must"):
        midpoint_weld_errors(m, np.array([s0.q, s0.q]), np.zeros((2, m.n_u)), 0.0)
    with pytest.raises(ValueError, match="state rows"):
        midpoint_weld_errors(m, np.array([s0.q]), np.zeros((2, m.n_u)), 1e-3)


def test_beta_study_script(tmp_path):
    # problems/fixed_grasp_beta.py (the docs' β tables) on its short parts
    import json

    from problems.fixed_grasp_beta import main

    assert main(["--out", str(tmp_path), "--set", "grasp=0", "t_pend=2.0", "beta=1,0.5"]) == 0
    rows = json.loads((tmp_path / "fixed_grasp_beta.json").read_text())
    free = {(r["beta"], r["h"]): r for r in rows if r["case"] == "pendulum-free"}
    # the end-of-step remainder 3h²κ/8 (β = 1/2) vs h²κ/8 (β = 1)
    assert 2.7 < free[0.5, 1e-3]["max_drift_E_m"] / free[1.0, 1e-3]["max_drift_E_m"] < 3.3
    assert abs(free[0.5, 1e-3]["period_s"] - free[1.0, 1e-3]["period_s"]) < 2e-6
    floor = {r["beta"]: r for r in rows if r["case"] == "pendulum-floor"}
    assert floor[0.5]["u_end"] < 1e-8 < 1e-4 < floor[1.0]["u_end"]
    with pytest.raises(SystemExit, match="beta"):
        main(["--out", str(tmp_path), "--set", "beta=1.5"])
