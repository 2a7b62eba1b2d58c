"""Set-valued joint Coulomb friction (thesis §2.8) in the spatial family: box rows of the
spatial step problem (:attr:`nsmb.spatial.SpatialModel.joint_coulomb`).

The scene is the pendulum of ``tests/engine/test_joint_friction.py`` built as a spatial
:class:`nsmb.robots.SerialChain` of one revolute joint about the world ``z`` axis, gravity
along ``−y``: the link's centre of mass at ``(l_c, 0, 0)`` in the link frame, so the joint
angle ``θ`` is the planar chain's angle from the world ``x`` axis, the gravity torque is
``τ_g = −m g l_c cos θ`` and ``φ = θ + π/2`` is the angle from the hanging position. The
same analytic answers hold — the first stop from the energy balance, stick with zero joint
velocity, break-away with ``θ̈ = (τ_g − τ_c sign τ_g)/I_O`` — the relay law
``-Λ_F ∈ h τ_c Sign(θ̇_E)`` is checked at every step, and the planar family's run of the
same system gives the same trajectory to round-off (both take the midpoint step with the
same one-row problem).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nsmb.robots import SerialChain
from nsmb.spatial import SpatialModel, simulate
from tests.engine.test_joint_friction import (
    IC,
    IO,
    LC,
    MGL,
    G,
    H,
    M,
    _stop_angle,
    _stop_bound,
)
from tests.engine.test_joint_friction import _run as _run_planar


def _chain() -> SerialChain:
    return SerialChain.from_placements([np.eye(4)], [[0.0, 0.0, 1.0]], ("revolute",), [M],
                                       [[LC, 0.0, 0.0]], [[0.0, IC, IC]],
                                       gravity=[0.0, -G, 0.0], name="link")


def _pendulum(tau_c: float) -> SpatialModel:
    return SpatialModel(chains=(_chain(),), gravity=[0.0, -G, 0.0],
                        joint_coulomb=((tau_c,),), name="spatial-friction-pendulum")


def _run(tau_c: float, phi0: float, t_final: float, h: float = H, solver: str = "prox"):
    model = _pendulum(tau_c)
    return simulate(model, model.state(chain_q=[[phi0 - math.pi / 2]]), h=h,
                    t_final=t_final, solver=solver)


def _check_relay_every_step(res, tau_c: float, h: float) -> None:
    """``|Λ_F| <= h τ_c``; ``|Λ_F| < h τ_c`` ⇒ ``θ̇_E = 0``; ``θ̇_E != 0`` ⇒ ``Λ_F = −h τ_c
    sign θ̇_E``, every step, to the solver's tolerance 1e-9 (velocity and impulse units,
    data O(1))."""
    lf = res.lambda_f[:, 0]
    ue = res.u[1:, 0]
    b = h * tau_c
    assert res.status == "ok" and np.all(res.step_status == 0)
    assert res.residual.max() <= 1e-9
    assert np.all(res.method == 1)  # prox_spatial_box: the direct solve is not used
    assert np.all(np.abs(lf) <= b * (1.0 + 1e-12))
    stick = np.abs(lf) < b * (1.0 - 1e-9)
    assert np.all(np.abs(ue[stick]) <= 1e-9), np.abs(ue[stick]).max()
    slip = np.abs(ue) > 1e-9
    np.testing.assert_allclose(lf[slip], -b * np.sign(ue[slip]), rtol=1e-12, atol=0.0)


def test_first_stop_follows_the_energy_balance_and_sticks():
    tau_c, phi0 = 2.0, 1.0
    phi1 = _stop_angle(tau_c, phi0)
    assert MGL * abs(math.sin(phi1)) < tau_c  # the scene sticks at the first stop
    res = _run(tau_c, phi0, 1.5)
    _check_relay_every_step(res, tau_c, H)
    phi = res.q[:, 0] + math.pi / 2
    u = res.u[:, 0]
    assert u[1] < 0.0
    k_stop = int(np.argmax(u[1:] >= 0.0)) + 1
    assert 0.2 < res.t[k_stop] < 1.2
    assert abs(phi[k_stop] - phi1) <= _stop_bound(tau_c, phi1, H), (phi[k_stop], phi1)
    # stick: zero joint velocity, the angle stays
    assert np.all(np.abs(u[k_stop:]) <= 1e-15), np.abs(u[k_stop:]).max()
    assert np.ptp(phi[k_stop:]) <= 1e-15
    # the friction impulse holds gravity, Λ_F = h m g l_c sin φ, below the bound
    lf = res.lambda_f[k_stop:, 0]
    np.testing.assert_allclose(lf, H * MGL * np.sin(phi[k_stop:-1]), rtol=1e-9)
    assert np.all(np.abs(lf) < H * tau_c)


@pytest.mark.parametrize("phi0", [0.2, -0.3])
def test_holds_still_below_the_friction_bound(phi0):
    tau_c = 2.0
    assert MGL * abs(math.sin(phi0)) < tau_c
    res = _run(tau_c, phi0, 0.5)
    _check_relay_every_step(res, tau_c, H)
    assert np.all(np.abs(res.u[:, 0]) <= 1e-15)
    assert np.ptp(res.q[:, 0]) <= 1e-15
    np.testing.assert_allclose(res.lambda_f[:, 0], H * MGL * math.sin(phi0), rtol=1e-9)


@pytest.mark.parametrize("tau_c", [1.0, 3.0])
def test_breaks_away_above_the_friction_bound(tau_c):
    """From rest at the horizontal (θ = 0, τ_g = −m g l_c) the joint slips with
    ``θ̈ = (τ_g + τ_c)/I_O``; ``Λ_F = +h τ_c`` every step. Over 0.02 s the angle moves by at
    most 3e-3 rad, so ``τ_g`` changes by at most ``m g l_c θ²/2 <= 2.5e-5`` N m: relative
    error of ``θ̇ = α t`` below 1e-5."""
    T = 0.02
    res = _run(tau_c, math.pi / 2, T)
    _check_relay_every_step(res, tau_c, H)
    alpha = (-MGL + tau_c) / IO
    t, u, q = res.t, res.u[:, 0], res.q[:, 0]
    np.testing.assert_allclose(u[1:], alpha * t[1:], rtol=1e-5)
    np.testing.assert_allclose(q[1:], 0.5 * alpha * t[1:] ** 2, rtol=1e-4)
    np.testing.assert_array_equal(res.lambda_f[:, 0], np.full(len(t) - 1, H * tau_c))


def test_same_trajectory_as_the_planar_family():
    """The planar chain and the spatial chain of the same pendulum: the same midpoint step
    and the same one-row friction problem; the dynamics are computed by different kernels
    (planar closed form, spatial recursive Newton–Euler), so they need only agree to
    round-off: the tolerances allow 1e-12 rad, 1e-11 rad/s and 1e-14 N m s (impulses
    ≤ 2e-3 N m s) over the 1500 steps of the swing, the stop and the stick; measured: the
    same bits."""
    tau_c, phi0 = 2.0, 1.0
    a = _run(tau_c, phi0, 1.5)
    b = _run_planar(tau_c, phi0, 1.5)
    np.testing.assert_allclose(a.q[:, 0], b.q[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.u[:, 0], b.u[:, 0], rtol=0, atol=1e-11)
    np.testing.assert_allclose(a.lambda_f[:, 0], b.lambda_f[:, 0], rtol=0, atol=1e-14)


def test_contact_solve_method_through_the_hook():
    """The box rows reach the Python solvers (``contact.solve`` through the solver hook,
    Clarabel's Anitescu relaxation, exact for a single box row): the same swing, stop and
    stick as the compiled prox (measured over 1000 steps: 3.3e-12 rad, 6.2e-13 N m s;
    each step is solved to the relative residual 1e-9 of impulses of size h τ_c = 2e-3)."""
    tau_c, phi0 = 2.0, 1.0
    a = _run(tau_c, phi0, 1.0)
    b = _run(tau_c, phi0, 1.0, solver="clarabel")
    assert np.all(b.method == 3) and np.all(b.step_status == 0)
    np.testing.assert_allclose(b.q, a.q, atol=1e-9)
    np.testing.assert_allclose(b.lambda_f, a.lambda_f, atol=1e-11)


def test_a_model_without_joint_friction_has_no_rows():
    for jc in ((), (None,), ((0.0,),)):
        model = SpatialModel(chains=(_chain(),), gravity=[0.0, -G, 0.0], joint_coulomb=jc)
        assert model.n_joint_friction == 0
        res = simulate(model, model.state(), h=H, t_final=0.01)
        assert res.lambda_f.shape == (10, 0)


@pytest.mark.parametrize(
    ("value", "match"),
    [(((-1.0,),), r"joint_coulomb\[0\] must be finite and >= 0"),
     (((np.nan,),), r"joint_coulomb\[0\] must be finite and >= 0"),
     (((1.0, 2.0),), r"joint_coulomb\[0\] must have 1 entries"),
     ((("abc",),), r"joint_coulomb\[0\] must be None or 1 numbers"),
     (((1.0,), (1.0,)), r"joint_coulomb must have one entry per chain \(1\), got 2"),
     (3.0, r"joint_coulomb must be a sequence")],
)
def test_joint_coulomb_is_validated(value, match):
    with pytest.raises(ValueError, match=match):
        SpatialModel(chains=(_chain(),), gravity=[0.0, -G, 0.0], joint_coulomb=value)




def test_cholesky_solver_takes_prox_on_box_rows():
    """``solver="cholesky"``: steps with joint friction rows go to the box-aware prox (the
    direct solve's predicted active set has no box rows), so the run is the prox run."""
    a = _run(2.0, 1.0, 0.5)
    b = _run(2.0, 1.0, 0.5, solver="cholesky")
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.lambda_f, b.lambda_f)


def test_rows_follow_the_contacts_and_the_chains():
    """Two chains (friction on the second only) and a sphere resting on the ground with a
    rigid Coulomb contact, in one model: the rows are ``[normal, t_1, t_2, joint friction]``
    with the friction row on the second chain's velocity column. The problem is block
    diagonal (no coupling between the sphere and the chains), so each part moves as alone:
    the friction pendulum as the one-chain run (to the solver tolerance 1e-9 on impulses
    of 2e-3 N m s, 1e-10 rad allowed), the frictionless pendulum as a model without
    friction rows, and the sphere stays at rest on its normal impulse ``m g h`` (measured:
    the same bits in all four comparisons, prox converging in at most 2 sweeps)."""
    from nsmb.spatial import Frame, FreeBody, PointContact

    tau_c, phi0, T = 2.0, 1.0, 1.0
    ball = FreeBody.solid_sphere(0.5, 0.1)
    contact = PointContact(Frame.body(0), 0.1, [0.0, -2.0, 0.0], [0.0, 1.0, 0.0], mu=0.5)
    model = SpatialModel(chains=(_chain(), _chain()), bodies=(ball,), contacts=(contact,),
                         gravity=[0.0, -G, 0.0], joint_coulomb=(None, (tau_c,)))
    assert model.flatten().jf_dof.tolist() == [1] and model.n_joint_friction == 1
    th0 = phi0 - math.pi / 2
    s0 = model.state(chain_q=[[th0], [th0]], body_x=[[0.0, -1.9, 0.0]])
    res = simulate(model, s0, h=H, t_final=T)
    assert res.status == "ok" and np.all(res.step_status == 0)
    assert np.all(res.n_active == 1)
    alone = _run(tau_c, phi0, T)
    np.testing.assert_allclose(res.q[:, 1], alone.q[:, 0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(res.lambda_f[:, 0], alone.lambda_f[:, 0], rtol=0, atol=1e-12)
    free = SpatialModel(chains=(_chain(),), gravity=[0.0, -G, 0.0])
    swing = simulate(free, free.state(chain_q=[[th0]]), h=H, t_final=T)
    np.testing.assert_allclose(res.q[:, 0], swing.q[:, 0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(res.lambda_n[:, 0], 0.5 * G * H, rtol=1e-9)
    np.testing.assert_allclose(res.q[:, 2:5], np.tile([0.0, -1.9, 0.0], (len(res.t), 1)),
                               rtol=0, atol=1e-12)
