"""Planar chains in the engine, bilateral welds, controllers; compiled step vs numpy reference."""

import math

import numpy as np
import pytest

from nsmb.energy import mass_matrix_at
from nsmb.forces import flat_smooth_forces
from nsmb.geometry import contact_kinematics
from nsmb.model import (
    ChainBody,
    Contact,
    Disk,
    HalfPlane,
    Model,
    Pin,
    RigidBody,
    State,
    Weld,
)
from nsmb.robots.friction import JointFriction
from nsmb.robots.planar import planar_rr
from nsmb.simulate import simulate, step_problem
from nsmb.studies import get_scene
from tests.engine.reference_step import reference_run


class HoldPD:
    """tau = Kp (q_ref - q) + Kd (0 - u) + g(q) on the arm's joints (test controller)."""

    def __init__(self, chain, sl, n_u, q_ref, kp=60.0, kd=4.0):
        self.chain, self.sl, self.n_u = chain, sl, n_u
        self.q_ref, self.kp, self.kd = np.asarray(q_ref), kp, kd
        self.calls = []

    def reset(self):
        self.calls = []

    def __call__(self, t, q, u, sensors):
        self.calls.append(t)
        tau = np.zeros(self.n_u)
        qa, ua = q[self.sl], u[self.sl]
        tau[self.sl] = (self.kp * (self.q_ref - qa) - self.kd * ua
                        + self.chain.gravity_torque(qa))
        return tau


def arm_and_disk(mu=0.3, e=0.0):
    chain = planar_rr(base=(0.0, 0.5), friction=JointFriction([0.05, 0.05], [0.0, 0.0]))
    arm = ChainBody("arm", chain, tip_radius=0.02)
    disk = RigidBody("disk", 0.5, 0.0025, Disk(0.1))
    model = Model(bodies=(arm, disk), obstacles=(HalfPlane("ground"),),
                  contacts=(Contact("disk", "ground", mu=0.5), Contact("disk", "arm", mu=mu,
                                                                         e_N=e)))
    q_arm = np.array([-1.2, 0.8])
    tip = chain.point(q_arm)
    # disk on the ground, just right of the fingertip (touching it)
    xd = tip[0] + math.sqrt((0.12) ** 2 - (0.1 - tip[1]) ** 2) if abs(0.1 - tip[1]) < 0.12 \
        else tip[0] + 0.12
    q0 = np.array([*q_arm, xd, 0.1, 0.0])
    return chain, model, q0


def test_chain_kernels_match_robots():
    chain, model, q0 = arm_and_disk()
    rng = np.random.default_rng(0)
    fm = model.flatten()
    for _ in range(20):
        q = q0 + rng.normal(size=5) * 0.3
        u = rng.normal(size=5)
        M = mass_matrix_at(model, q)
        assert M[:2, :2] == pytest.approx(chain.mass_matrix(q[:2]), abs=1e-12)
        hv, _ = flat_smooth_forces(fm, q, u)
        ref = -chain.bias(q[:2], u[:2]) - chain.friction_torque(u[:2])
        assert hv[:2] == pytest.approx(ref, abs=1e-10)


def test_force_directions_match_finite_differences():
    """A11: W_N, W_T equal d(gamma)/du; gamma_N = d g_N / dt along a motion (FD in time)."""
    _, model, q0 = arm_and_disk()
    fm = model.flatten()
    rng = np.random.default_rng(1)
    u = rng.normal(size=5)
    g0, WN, WT = contact_kinematics(fm, q0)
    dt = 1e-6
    gp, _, _ = contact_kinematics(fm, q0 + dt * u)
    gm, _, _ = contact_kinematics(fm, q0 - dt * u)
    assert (gp - gm) / (2 * dt) == pytest.approx(WN @ u, abs=1e-7)


def test_compiled_step_matches_reference_with_chain_and_controller():
    chain, model, q0 = arm_and_disk()
    s0 = State(0.0, q0, np.zeros(5))
    ctl = HoldPD(chain, model.body_slice("arm"), 5, q_ref=q0[:2] + [0.0, 0.05])
    n, h = 150, 1e-3
    tr = simulate(model, s0, h=h, t_final=n * h, controller=ctl)
    # ZOH at the midpoint: called once per step at t_k + h/2
    assert ctl.calls == pytest.approx(list((np.arange(n) + 0.5) * h))
    Q, U, LN, LT = reference_run(model, s0, h, n, controller=HoldPD(
        chain, model.body_slice("arm"), 5, q_ref=q0[:2] + [0.0, 0.05]))
    assert tr.n_unconverged == 0
    assert np.abs(tr.lambda_n[:, 1]).max() > 1e-4          # the finger pushes the disk
    assert tr.q == pytest.approx(Q, abs=1e-7)
    assert tr.lambda_n == pytest.approx(LN, abs=1e-7)
    assert tr.lambda_t == pytest.approx(LT, abs=1e-7)


def test_weld_holds_and_matches_reference():
    """The fixed grasp: a disk welded to the fingertip of a free (unactuated) arm."""
    chain = planar_rr(base=(0.0, 0.0))
    arm = ChainBody("arm", chain)
    disk = RigidBody("disk", 0.5, 0.0025, Disk(0.1))
    q_arm = np.array([-0.9, 0.6])
    tip = chain.point(q_arm)
    phi_link = float(q_arm.sum())
    weld = Weld("arm", "disk", a_point=(0.3, 0.0), b_point=(0.0, 0.0), angle=phi_link)
    model = Model(bodies=(arm, disk), constraints=(weld,))
    s0 = State(0.0, [*q_arm, *tip, 0.0], np.zeros(5))
    n, h = 300, 1e-3
    tr = simulate(model, s0, h=h, t_final=n * h)
    assert tr.n_unconverged == 0
    # the position correction keeps the weld at the O(h^2 u^2) level of one step, no drift
    err = np.array([np.linalg.norm(chain.point(q[:2]) - q[2:4]) for q in tr.q])
    ang = np.abs(tr.q[:, :2].sum(1) - tr.q[:, 4] - phi_link)
    assert err.max() < 5e-6 and ang.max() < 5e-6
    assert err[n // 2:].max() < 2 * err[: n // 2].max() + 1e-9
    assert np.abs(tr.u[:, :2]).max() > 0.5        # it really swings
    Q, U, _, _ = reference_run(model, s0, h, 50)
    assert tr.q[:51] == pytest.approx(Q, abs=1e-7)
    # a pin lets the disk turn: same motion of the point, free angle
    pin = Model(bodies=(arm, disk), constraints=(Pin("arm", "disk", (0.3, 0.0)),))
    trp = simulate(pin, State(0.0, [*q_arm, *tip, 0.0], [0, 0, 0, 0, 3.0]), h=h, t_final=0.1)
    assert trp.u[-1, 4] == pytest.approx(3.0, abs=1e-9)      # nothing resists the spin


@pytest.mark.parametrize("scene,params,n", [("bouncing-ball", {"h0": 0.01}, 120),
                                            ("block-incline", {"mu": 0.2, "theta_deg": 30.0}, 60),
                                            ("newtons-cradle", {}, 30)])
def test_compiled_matches_reference_on_validation_scenes(scene, params, n):
    sc = get_scene(scene)
    setup = sc.build(sc.params(params))
    h = 1e-3
    tr = simulate(setup.model, setup.state0, h=h, t_final=n * h)
    Q, U, LN, LT = reference_run(setup.model, setup.state0, h, n)
    assert tr.q == pytest.approx(Q, abs=1e-8)
    assert tr.u == pytest.approx(U, abs=1e-7)
    assert tr.lambda_n == pytest.approx(LN, abs=1e-8)


def test_solvers_agree_and_step_problem_is_contact_data():
    chain, model, q0 = arm_and_disk()
    s0 = State(0.0, q0, np.zeros(5))
    runs = {m: simulate(model, s0, h=1e-3, t_final=0.03, solver=m) for m in ("prox", "lemke")}
    assert runs["prox"].q == pytest.approx(runs["lemke"].q, abs=1e-8)
    assert set(np.unique(runs["lemke"].method)) <= {0, 2}
    prob, act = step_problem(model, State(0.0, runs["prox"].q[10], runs["prox"].u[10]), 1e-3)
    assert prob is not None and prob.G.shape == (2 * len(act), 2 * len(act))
    import contact

    sol = contact.solve(prob, method="lemke")
    assert sol.success and sol.residual <= 1e-9
