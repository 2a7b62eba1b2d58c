"""Set-valued joint Coulomb friction (thesis §2.8) as box rows of the engine's step problem.

The scene is a pendulum: one link of a planar chain (mass ``m``, centre of mass at ``l_c``
from the joint, inertia ``I_O = I_c + m l_c²`` about the joint) with a joint Coulomb friction
torque bound ``τ_c``. The chain angle ``θ`` is measured from the world ``x`` axis, so the
centre of mass is at height ``l_c sin θ`` and the gravity torque is ``τ_g = -m g l_c cos θ``;
below, ``φ = θ + π/2`` is the angle from the hanging position. With
``-τ_f ∈ τ_c Sign(θ̇)``:

* **first stop** — released at rest from ``φ_0 > 0`` with ``m g l_c sin φ_0 > τ_c``, the
  pendulum swings with ``θ̇ < 0`` until ``θ̇ = 0`` again. Over that swing the friction does
  the work ``-τ_c |φ_1 − φ_0|`` and the kinetic energy is zero at both ends, so the energy
  balance ``m g l_c (−cos φ_1) − m g l_c (−cos φ_0) = −τ_c |φ_1 − φ_0|`` gives the stop angle
  as the root in ``(−φ_0, φ_0)`` of

  ``m g l_c (cos φ_1 − cos φ_0) = τ_c (φ_0 − φ_1)``;

  it stays there when ``m g l_c |sin φ_1| <= τ_c`` (stick), otherwise it swings back;
* **stick** — at rest where ``|τ_g| < τ_c``, the joint holds: ``θ̇ = 0`` and the friction
  impulse balances gravity, ``Λ_F = −h τ_g`` with ``|Λ_F| < h τ_c``;
* **break-away** — at rest where ``|τ_g| > τ_c``, the joint slips with
  ``θ̈ = (τ_g − τ_c sign τ_g) / I_O`` and ``Λ_F = −h τ_c sign(θ̇)`` every step.

Each step's friction impulse (``Trajectory.lambda_f``) and end-of-step joint velocity
(``u``) are checked against the relay law ``-Λ_F ∈ h τ_c Sign(θ̇_E)`` at every step, and the
compiled prox and Lemke solvers agree on the trajectory.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from nsmb.model import ChainBody, Model, State
from nsmb.robots.planar import PlanarChain
from nsmb.simulate import simulate

M, LC, LEN, G = 1.0, 0.5, 1.0, 9.81
IC = M * LEN**2 / 12.0
IO = IC + M * LC**2  # inertia about the joint (kg m²)
MGL = M * G * LC  # largest gravity torque (N m)
H = 1e-3


def _pendulum(tau_c: float) -> Model:
    chain = PlanarChain(lengths=[LEN], com=[LC], masses=[M], inertias=[IC], gravity=G)
    return Model(bodies=(ChainBody("link", chain, joint_coulomb=(tau_c,)),),
                 gravity=(0.0, -G), name="friction-pendulum")


def _run(tau_c: float, phi0: float, t_final: float, h: float = H, solver: str = "prox"):
    theta0 = phi0 - math.pi / 2
    return simulate(_pendulum(tau_c), State(0.0, np.array([theta0]), np.array([0.0])),
                    h=h, t_final=t_final, solver=solver)


def _check_relay_every_step(traj, tau_c: float, h: float) -> None:
    """``|Λ_F| <= h τ_c``; ``|Λ_F| < h τ_c`` ⇒ ``θ̇_E = 0``; ``θ̇_E != 0`` ⇒ ``Λ_F = −h τ_c
    sign θ̇_E`` — at every step, to the solver's tolerance 1e-9 (the residual of the
    step problem is in velocity and impulse units; its data are O(1))."""
    lf = traj.lambda_f[:, 0]
    ue = traj.u[1:, 0]
    b = h * tau_c
    assert np.all(traj.status == 0) and traj.residual.max() <= 1e-9
    assert np.all(np.abs(lf) <= b * (1.0 + 1e-12))
    stick = np.abs(lf) < b * (1.0 - 1e-9)
    assert np.all(np.abs(ue[stick]) <= 1e-9), np.abs(ue[stick]).max()
    slip = np.abs(ue) > 1e-9
    np.testing.assert_allclose(lf[slip], -b * np.sign(ue[slip]), rtol=1e-12, atol=0.0)


def _stop_angle(tau_c: float, phi0: float) -> float:
    def f(p: float) -> float:
        return MGL * (math.cos(p) - math.cos(phi0)) - tau_c * (phi0 - p)

    return brentq(f, -phi0, phi0 - 1e-9, xtol=1e-15)


def test_first_stop_follows_the_energy_balance_and_sticks():
    tau_c, phi0 = 2.0, 1.0
    phi1 = _stop_angle(tau_c, phi0)
    assert MGL * abs(math.sin(phi1)) < tau_c  # the scene sticks at the first stop
    traj = _run(tau_c, phi0, 1.5)
    _check_relay_every_step(traj, tau_c, H)
    phi = traj.q[:, 0] + math.pi / 2
    u = traj.u[:, 0]
    assert u[1] < 0.0
    k_stop = int(np.argmax(u[1:] >= 0.0)) + 1  # first state with the swing over
    assert 0.2 < traj.t[k_stop] < 1.2
    assert abs(phi[k_stop] - phi1) <= _stop_bound(tau_c, phi1, H), (phi[k_stop], phi1)
    # then it sticks: the joint velocity is zero (measured: exactly 0.0), the angle stays
    assert np.all(np.abs(u[k_stop:]) <= 1e-15), np.abs(u[k_stop:]).max()
    assert np.ptp(phi[k_stop:]) <= 1e-15
    # and the friction impulse holds gravity: Λ_F = −h τ_g(φ) with τ_g = m g l_c sin φ on
    # the φ axis (restoring), below the bound
    lf = traj.lambda_f[k_stop:, 0]
    np.testing.assert_allclose(lf, H * MGL * np.sin(phi[k_stop:-1]), rtol=1e-9)
    assert np.all(np.abs(lf) < H * tau_c)


def _stop_bound(tau_c: float, phi1: float, h: float) -> float:
    """How far the first stop of the discrete run may lie from the energy balance: the
    stop falls inside a step, whose last slipping part moves the angle by at most
    ``a h²/2`` with the deceleration ``a = (τ_c + m g l_c |sin φ_1|)/I_O`` there; the
    smooth swing before it is integrated to O(h²) (the energy test). Bound: ``a h²``."""
    return (tau_c + MGL * abs(math.sin(phi1))) / IO * h**2


@pytest.mark.parametrize("h", [2e-3, 5e-4])
def test_stop_angle_within_the_step_bound(h):
    """Measured |φ_stop − φ_1|: 5e-9 (h = 2e-3), 1.7e-7 (1e-3), 1.1e-7 (5e-4), all below
    the bound ``a h²`` (3e-5 ... 2e-6)."""
    tau_c, phi0 = 2.0, 1.0
    phi1 = _stop_angle(tau_c, phi0)
    traj = _run(tau_c, phi0, 0.9, h=h)
    _check_relay_every_step(traj, tau_c, h)
    u = traj.u[:, 0]
    k = int(np.argmax(u[1:] >= 0.0)) + 1
    assert abs(traj.q[k, 0] + math.pi / 2 - phi1) <= _stop_bound(tau_c, phi1, h)


def _energy_drift(h: float) -> float:
    """``max |E(t) + τ_c ∫|θ̇| dt − E(0)|`` over the first swing and the stick after it
    (kinetic plus potential energy plus the friction work)."""
    tau_c = 2.0
    traj = _run(tau_c, 1.0, 1.2, h=h)
    theta, u = traj.q[:, 0], traj.u[:, 0]
    energy = 0.5 * IO * u**2 + MGL * np.sin(theta)
    work = tau_c * np.concatenate([[0.0], np.cumsum(np.abs(np.diff(theta)))])
    return float(np.abs(energy + work - energy[0]).max())


def test_energy_balance_is_second_order():
    """The energy balance with the friction work holds to O(h²): measured drift 7.5e-6,
    1.9e-6, 4.7e-7 J for h = 2e-3, 1e-3, 5e-4 (the energy exchanged is ≈ 2.3 J), i.e. a
    factor 4 per halving; the test asks for at least 3 and for the drift at h = 1e-3 to
    stay below ``m g l_c h²`` (4.9e-6 J)."""
    d = [_energy_drift(h) for h in (2e-3, 1e-3, 5e-4)]
    assert d[0] > 3.0 * d[1] > 9.0 * d[2], d
    assert d[1] < MGL * H**2, d


@pytest.mark.parametrize("phi0", [0.2, -0.3])
def test_holds_still_below_the_friction_bound(phi0):
    tau_c = 2.0
    assert MGL * abs(math.sin(phi0)) < tau_c
    traj = _run(tau_c, phi0, 0.5)
    _check_relay_every_step(traj, tau_c, H)
    # stick: zero joint velocity (measured: exactly 0.0; allowed: the round-off of
    # u_free + M⁻¹ Λ_F, eps h |τ_g| / I_O ≈ 1e-18)
    assert np.all(np.abs(traj.u[:, 0]) <= 1e-15)
    assert np.ptp(traj.q[:, 0]) <= 1e-15
    lf = traj.lambda_f[:, 0]
    np.testing.assert_allclose(lf, H * MGL * math.sin(phi0), rtol=1e-9)
    assert np.all(np.abs(lf) < H * tau_c)


@pytest.mark.parametrize("tau_c", [1.0, 3.0])
def test_breaks_away_above_the_friction_bound(tau_c):
    """From rest at the horizontal (θ = 0, τ_g = −m g l_c), the joint slips with
    ``θ̈ = (τ_g + τ_c) / I_O`` and the friction impulse is ``+h τ_c`` every step."""
    T = 0.02
    traj = _run(tau_c, math.pi / 2, T)
    _check_relay_every_step(traj, tau_c, H)
    alpha = (-MGL + tau_c) / IO
    t, u, q = traj.t, traj.u[:, 0], traj.q[:, 0]
    # over T the angle moves by |α| T²/2 <= 3e-3 rad, so τ_g = −m g l_c cos θ changes by at
    # most MGL θ²/2 <= 2.5e-5 N m: the relative error of θ̇ = α t is below 1e-5
    np.testing.assert_allclose(u[1:], alpha * t[1:], rtol=1e-5)
    np.testing.assert_allclose(q[1:], 0.5 * alpha * t[1:] ** 2, rtol=1e-4)
    np.testing.assert_array_equal(traj.lambda_f[:, 0], np.full(len(t) - 1, H * tau_c))


def test_prox_and_lemke_agree():
    tau_c, phi0 = 2.0, 1.0
    a = _run(tau_c, phi0, 1.2, solver="prox")
    b = _run(tau_c, phi0, 1.2, solver="lemke")
    _check_relay_every_step(b, tau_c, H)
    assert np.all(b.method == 2)  # Lemke gave every step's answer
    # the one-row problem has a unique solution, which both solvers reach up to round-off
    # (measured: the same bits over the 1200 steps)
    np.testing.assert_allclose(a.q, b.q, atol=1e-10)
    np.testing.assert_allclose(a.u, b.u, atol=1e-10)
    np.testing.assert_allclose(a.lambda_f, b.lambda_f, atol=1e-12)


@pytest.mark.parametrize("solver", ["osqp", "clarabel"])
def test_contact_solve_methods_through_the_hook(solver):
    """The box rows reach the Python solvers too (``contact.solve`` through the solver
    hook): the swing and the stick after it as with the compiled prox. Each step is solved
    to the relative residual 1e-9 of impulses of size h τ_c = 2e-3 N m s; measured
    differences: 3e-12 rad (Clarabel), 0 (OSQP) over 1000 steps."""
    tau_c, phi0 = 2.0, 1.0
    a = _run(tau_c, phi0, 1.0)
    b = _run(tau_c, phi0, 1.0, solver=solver)
    assert np.all(b.method == 3) and np.all(b.status == 0)
    np.testing.assert_allclose(b.q, a.q, atol=1e-9)
    np.testing.assert_allclose(b.lambda_f, a.lambda_f, atol=1e-11)


def test_a_model_without_joint_friction_has_no_rows():
    chain = PlanarChain(lengths=[LEN], com=[LC], masses=[M], inertias=[IC], gravity=G)
    for jc in (None, (0.0,)):
        model = Model(bodies=(ChainBody("link", chain, joint_coulomb=jc),), gravity=(0.0, -G))
        assert model.n_joint_friction == 0
        traj = simulate(model, State(0.0, np.array([0.0]), np.array([0.0])), h=H,
                        t_final=0.01)
        assert traj.lambda_f is None


@pytest.mark.parametrize(
    ("value", "match"),
    [((-1.0,), r"link\.joint_coulomb must be finite and >= 0"),
     ((np.nan,), r"link\.joint_coulomb must be finite and >= 0"),
     ((1.0, 2.0), r"link\.joint_coulomb must have 1 entries"),
     ("abc", r"link\.joint_coulomb must be 1 numbers")],
)
def test_joint_coulomb_is_validated(value, match):
    chain = PlanarChain(lengths=[LEN], com=[LC], masses=[M], inertias=[IC], gravity=G)
    with pytest.raises(ValueError, match=match):
        ChainBody("link", chain, joint_coulomb=value)


def test_compiled_loop_matches_the_reference_step_with_contacts():
    """An RR arm with joint friction on both joints pushes a disk lying on the ground
    under a PD controller with gravity compensation (the scene of
    ``tests/engine/test_chains_and_reference.py``): contact rows and joint friction rows in
    one problem, joint 1 holding and joint 2 slipping. The compiled loop against the numpy
    reference step (finite-difference Jacobians, ``contact.solve``;
    ``tests/engine/reference_step.py``)."""
    from tests.engine.reference_step import reference_run
    from tests.engine.test_chains_and_reference import HoldPD, arm_and_disk

    chain, plain, q0 = arm_and_disk()
    arm = ChainBody("arm", chain, tip_radius=0.02, joint_coulomb=(0.5, 0.05))
    model = Model(bodies=(arm, plain.bodies[1]), obstacles=plain.obstacles,
                  contacts=plain.contacts)
    s0 = State(0.0, q0, np.zeros(5))
    n, h = 150, 1e-3

    def ctl():
        return HoldPD(chain, model.body_slice("arm"), 5, q_ref=q0[:2] + [0.0, 0.05])

    tr = simulate(model, s0, h=h, t_final=n * h, controller=ctl())
    lf_ref: list = []
    Q, U, LN, LT = reference_run(model, s0, h, n, controller=ctl(), friction_out=lf_ref)
    assert tr.n_unconverged == 0
    lf = tr.lambda_f
    assert lf.shape == (n, 2) and model.joint_friction_dofs == [0, 1]
    b = h * np.array([0.5, 0.05])
    stick = np.abs(lf) < b * (1 - 1e-6)
    assert stick[:, 0].mean() > 0.5 and (~stick[:, 1]).any(), stick.mean(0)
    assert np.abs(tr.lambda_n[:, 1]).max() > 1e-4  # the finger pushes the disk
    # the tolerances of the comparison without joint friction (FD Jacobians)
    np.testing.assert_allclose(tr.q, Q, atol=1e-7)
    np.testing.assert_allclose(tr.lambda_n, LN, atol=1e-7)
    np.testing.assert_allclose(lf, np.array(lf_ref), atol=1e-7)
