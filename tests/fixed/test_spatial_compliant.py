"""Compliant (Kelvin–Voigt) point contacts as rows of the spatial step problem, with friction.

``PointContact(..., k=, d=)`` carries ``max(0, k δ + d δ̇)`` evaluated at the step's end (the
planar ``Contact(k=, d=)`` row, midpoint θ = 1/2). Checked against analytic answers (static
deflection, a tripod that sticks below tan⁻¹μ and slides with a = g(sin θ − μ cos θ) above),
against the explicit smooth force :class:`KelvinVoigtContact` (first-order convergence as
h → 0), against the rigid contact (k → ∞), for energy (d = 0 never gains), and bad input.
All cases use the one compiled ``run_steps`` specialisation of the other spatial tests.
"""

import math

import numpy as np
import pytest

from nsmb.spatial import Frame, FreeBody, KelvinVoigtContact, PointContact, SpatialModel, simulate

G = 9.81
R0 = 0.1


def _drop(contact_kw=None, kv=None, z0=R0, v0=0.0, m=1.0):
    """A sphere of radius R0 above the plane z = 0, either with a compliant PointContact
    (``contact_kw``) or with the explicit KelvinVoigtContact ``kv`` (stiffness, damping)."""
    body = FreeBody.solid_sphere(m, R0)
    if kv is not None:
        el = KelvinVoigtContact(Frame.body(0), R0, (0, 0, 0), (0, 0, 1), stiffness=kv[0],
                                damping=kv[1], clamp=True)
        model = SpatialModel(bodies=(body,), kelvin_voigt=(el,))
    else:
        el = PointContact(Frame.body(0), R0, (0, 0, 0), (0, 0, 1), **contact_kw)
        model = SpatialModel(bodies=(body,), contacts=(el,))
    s0 = model.state(body_x=[(0, 0, z0)], body_v=[(0, 0, v0)])
    return model, s0


def test_static_deflection_is_mg_over_k_and_every_step_solved():
    k, m = 1e4, 1.0
    d = 2.0 * 0.5 * math.sqrt(k * m)  # damping ratio 0.5
    model, s0 = _drop({"k": k, "d": d, "mu": 0.3}, m=m)
    h = 1e-3
    r = simulate(model, s0, h=h, t_final=1.0)
    assert r.status == "ok" and r.unconverged_steps == 0 and r.residual.max() <= 1e-9
    # at rest the end-of-step force balance is exact: k δ = m g
    assert R0 - r.q[-1, 2] == pytest.approx(m * G / k, rel=1e-9)
    assert r.lambda_n[-1, 0] == pytest.approx(m * G * h, rel=1e-9)
    assert abs(r.u[-1, 2]) < 1e-12
    assert np.abs(r.lambda_t).max() < 1e-12  # no tangential load, no friction


def _tripod(theta, mu, k, d, m=1.0, h=1e-3, t_final=0.6):
    """A body on three point feet (radius 0) on an incline of angle ``theta``: one foot
    down-slope on the axis, two mirrored up-slope (no yaw moment when sliding). Body axes:
    x up the slope, z along the incline normal n = (−sin θ, 0, cos θ)."""
    n = np.array([-math.sin(theta), 0.0, math.cos(theta)])
    a, b, c = 0.1, 0.08, 0.03  # foot layout; centre of mass c above the foot plane
    feet = ((-a, 0.0, -c), (0.5 * a, b, -c), (0.5 * a, -b, -c))
    kw = {"mu": mu} if math.isinf(k) else {"mu": mu, "k": k, "d": d}
    cts = tuple(PointContact(Frame.body(0, p), 0.0, (0, 0, 0), n, **kw) for p in feet)
    body = FreeBody(m, np.diag([4e-3, 5e-3, 8e-3]))
    model = SpatialModel(bodies=(body,), contacts=cts)
    quat = (math.cos(-theta / 2), 0.0, math.sin(-theta / 2), 0.0)  # R_y(−θ): z ↦ n
    s0 = model.state(body_x=[c * n], body_quat=[quat])
    return simulate(model, s0, h=h, t_final=t_final), n


@pytest.mark.parametrize("theta_deg,mu", [(20.0, 0.5), (30.0, 0.2)])
def test_compliant_tripod_sticks_or_slides_as_coulomb_says(theta_deg, mu):
    th = math.radians(theta_deg)
    # k = 1e6 (every step in 1-2 sweeps). k = 1e5, whose landing steps (tangential impulses
    # statically indeterminate: 6 unknowns, 3 in-plane DOF) made plain prox sweeps creep, is
    # covered by tests/fixed/test_tripod_prox_k1e5.py (the Newton polish)
    k, m, h = 1e6, 1.0, 1e-3
    d = 2.0 * math.sqrt(k * m / 3.0)  # ≈ critical per foot
    r, n = _tripod(th, mu, k, d, m, h)
    assert r.status == "ok" and r.unconverged_steps == 0 and r.residual.max() <= 1e-9
    down = np.array([-math.cos(th), 0.0, -math.sin(th)])
    v_t = r.u[:, :3] @ down
    late = int(0.3 / h)
    if math.tan(th) <= mu:  # sticks: zero velocity once the normal transient has decayed
        assert np.abs(r.u[late:]).max() < 1e-9
        assert np.abs(r.gamma_t[late:]).max() < 1e-9
    else:
        acc = np.diff(v_t[late:]) / h
        expected = G * (math.sin(th) - mu * math.cos(th))
        np.testing.assert_allclose(acc, expected, rtol=0, atol=1e-6)
        assert np.abs(r.u[late:, 1]).max() < 1e-9  # no sideways drift, no yaw
    # Coulomb bound at every step and foot, and no adhesion
    lt = np.linalg.norm(r.lambda_t, axis=2)
    assert np.all(lt <= mu * r.lambda_n + 1e-12) and np.all(r.lambda_n >= 0.0)
    # the feet carry the weight's normal component: Σ Λ_N = m g cos θ h at the end
    assert r.lambda_n[-1].sum() == pytest.approx(m * G * math.cos(th) * h, rel=1e-6)


def test_stiff_limit_approaches_the_rigid_contact():
    th, mu = math.radians(30.0), 0.2
    rigid, _ = _tripod(th, mu, math.inf, 0.0, t_final=0.3)
    devs = []
    for k in (1e5, 1e6, 1e7):
        r, _ = _tripod(th, mu, k, 2.0 * math.sqrt(k / 3.0), t_final=0.3)
        assert r.unconverged_steps == 0
        devs.append(np.abs(r.q[:, :3] - rigid.q[:, :3]).max())
    assert devs[0] > devs[1] > devs[2]
    assert devs[2] < 5e-6


def test_converges_at_first_order_to_the_explicit_kelvin_voigt_solution():
    # a 1 m/s drop onto k = 1e4 N/m, d = 20 N s/m (clamped: no pulling, as max(0, ·)):
    # a ≈ 1 cm deep, ≈ 31 ms contact, then flight. The explicit smooth force (midpoint,
    # second order) and the compliant row (end-of-step force, first order) converge to the
    # same motion.
    k, d, T = 1e4, 20.0, 0.06

    def row(h):
        return simulate(*_drop({"k": k, "d": d}, v0=-1.0, z0=R0 + 1e-3), h=h, t_final=T)

    def force(h):
        return simulate(*_drop(kv=(k, d), v0=-1.0, z0=R0 + 1e-3), h=h, t_final=T)

    ref_row, ref_force = row(1e-5), force(1e-5)
    assert ref_force.u[-1, 2] > 0.3  # it has rebounded and is in flight
    assert abs(ref_row.q[-1, 2] - ref_force.q[-1, 2]) < 2e-5
    errs = [abs(row(h).u[-1, 2] - ref_force.u[-1, 2]) for h in (2e-4, 1e-4)]
    assert errs[0] < 0.012  # of a ≈ 0.45 m/s rebound
    assert errs[0] / errs[1] == pytest.approx(2.0, rel=0.15)


def test_undamped_bounce_never_gains_energy():
    # d = 0: the continuous contact is elastic; the end-of-step force can only dissipate
    k = 1e5
    losses = []
    for h in (1e-4, 5e-5):
        r = simulate(*_drop({"k": k, "mu": 0.5}, z0=R0 + 1e-3, v0=-1.0), h=h, t_final=0.05)
        z, vz = r.q[:, 2], r.u[:, 2]
        energy = 0.5 * vz**2 + G * z + 0.5 * k * np.maximum(R0 - z, 0.0) ** 2
        assert r.unconverged_steps == 0
        # the one step that enters contact (gap > 0 at q_M, < 0 at q_E) applies no force but
        # ends with a penetration δ_E ≤ (h/2)|v|: its spring energy ½kδ_E² is bookkeeping the
        # step did not pay for. Every other step loses energy.
        d_e = np.diff(energy)
        entry = np.nonzero((r.gap[:, 0] > 0.0) & (z[1:] < R0))[0]
        assert len(entry) == 1
        assert d_e[entry[0]] <= 0.5 * k * (0.5 * h * abs(vz[entry[0]])) ** 2 * (1 + 1e-9)
        assert np.all(np.delete(d_e, entry) <= 1e-12)
        assert np.all(r.lambda_n >= 0.0)
        losses.append((energy[0] - energy[-1]) / 0.5)  # of the impact kinetic energy
    assert losses[0] < 0.06
    assert losses[0] / losses[1] == pytest.approx(2.0, rel=0.1)


@pytest.mark.parametrize("kw,msg", [({"k": 0.0}, "k must be > 0"),
                                    ({"k": -1.0}, "k must be > 0"),
                                    ({"k": float("nan")}, "k must be > 0"),
                                    ({"k": "stiff"}, "k must be a number"),
                                    ({"k": 1e4, "d": -1.0}, "d must be"),
                                    ({"k": 1e4, "d": float("inf")}, "d must be"),
                                    ({"d": 1.0}, "d must be 0 for a rigid"),
                                    ({"k": 1e4, "e_N": 0.5}, "e_N must be 0 for a compliant")])
def test_bad_compliance_is_a_clear_error(kw, msg):
    with pytest.raises(ValueError, match=msg):
        PointContact(Frame.body(0), R0, (0, 0, 0), (0, 0, 1), **kw)


def test_clarabel_solves_the_same_compliant_rows():
    # the compliant diagonal and gap terms are part of the assembled problem, so an
    # independent solver on the same problem gives the same motion
    model, s0 = _drop({"k": 1e4, "d": 100.0, "mu": 0.3}, v0=-0.5)
    s0.u[0] = 0.2  # slides while it presses in, then rolls
    a = simulate(model, s0, h=1e-3, t_final=0.03)
    # (Anitescu's relaxation, "clarabel", is not the Coulomb law while sliding: De Saxcé's
    # fixed point on top of it is)
    b = simulate(model, s0, h=1e-3, t_final=0.03, solver="clarabel-desaxce", tol=1e-8)
    assert a.unconverged_steps == 0 and b.unconverged_steps == 0 and np.all(b.method == 3)
    slip = np.linalg.norm(a.gamma_t[:, 0], axis=1)
    assert a.lambda_n.min() > 0.0 and slip[0] > 0.1 and slip[-10:].max() < 1e-9  # slip → roll
    np.testing.assert_allclose(b.q, a.q, atol=1e-9)
    np.testing.assert_allclose(b.lambda_n, a.lambda_n, atol=1e-8 * a.lambda_n.max())
