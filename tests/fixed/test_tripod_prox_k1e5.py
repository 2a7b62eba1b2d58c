"""The compliant tripod at k = 1e5 through the spatial engine's own prox (contact room).

Same body and feet as ``test_spatial_compliant._tripod`` (θ = 20°, μ = 0.5 > tan θ: it
sticks), with k = 1e5, d = 2√(k/3), h = 1e-3. Its landing steps 1–10 have a near-singular
9 × 9 ``G`` (six statically indeterminate tangential impulses) on which plain Gauss–Seidel
creeps; ``contact.kernels.prox_spatial`` left them at max_iter (residual 1.5e-9 … 5.3e-8,
flagged unconverged) until its semismooth Newton polish. The step problems are saved in
``contact/fixtures/spatial_tripod_k1e5_step*.npz`` (tests/contact/test_prox_tripod.py).
"""

import math

import numpy as np
import pytest

from nsmb.spatial import Frame, FreeBody, PointContact, SpatialModel, simulate

G = 9.81


THETA = math.radians(20.0)


def _tripod(solver, k=1e5, theta=THETA, mu=0.5, m=1.0, h=1e-3, t_final=0.4):
    n = np.array([-math.sin(theta), 0.0, math.cos(theta)])
    a, b, c = 0.1, 0.08, 0.03
    feet = ((-a, 0.0, -c), (0.5 * a, b, -c), (0.5 * a, -b, -c))
    d = 2.0 * math.sqrt(k * m / 3.0)
    cts = tuple(PointContact(Frame.body(0, p), 0.0, (0, 0, 0), n, mu=mu, k=k, d=d) for p in feet)
    body = FreeBody(m, np.diag([4e-3, 5e-3, 8e-3]))
    model = SpatialModel(bodies=(body,), contacts=cts)
    quat = (math.cos(-theta / 2), 0.0, math.sin(-theta / 2), 0.0)
    s0 = model.state(body_x=[c * n], body_quat=[quat])
    return simulate(model, s0, h=h, t_final=t_final, solver=solver)


def test_every_landing_step_of_the_k1e5_tripod_converges_and_matches_de_saxce():
    r = _tripod("prox")
    assert r.status == "ok" and r.unconverged_steps == 0 and r.residual.max() <= 1e-9
    assert r.iterations[1:11].max() <= 1000  # the steps that stalled at 10 000
    # the landing (steps 0-19) by an independent solver: the same motion
    ref = _tripod("clarabel-desaxce", t_final=0.02)
    # (Clarabel's De Saxcé iteration itself stops at 1.3e-9 > tol on one step, flagged)
    assert ref.unconverged_steps <= 1 and ref.residual.max() <= 2e-9
    n = len(ref.t)
    np.testing.assert_allclose(r.lambda_n[: n - 1], ref.lambda_n, rtol=0, atol=2e-7)
    np.testing.assert_allclose(r.q[:n], ref.q, rtol=0, atol=1e-8)
    # velocities to 2e-6 m/s only: the six tangential impulses are fixed by the law only up
    # to a near-null direction of G (eigenvalue ε ≈ 5e-9), and from step 14 the two solvers
    # pick impulses 1.3e-3 apart on it; that moves u by ≈ sqrt(ε) ΔΛ_T ≈ 1e-7 per step while
    # changing the contact velocities ξ (what the residual sees) by only ε ΔΛ_T ≈ 6e-12
    # (measured: max |Δu| = 1.4e-6 m/s, max |Δq| = 3.2e-9 m, max |ΔΛ_N| = 9.4e-8 N s)
    np.testing.assert_allclose(r.u[:n], ref.u, rtol=0, atol=2e-6)
    # physics: it sticks (μ > tan θ) and the feet carry m g cos θ h at the end
    assert np.abs(r.u[-1]).max() < 1e-9
    assert r.lambda_n[-1].sum() == pytest.approx(G * math.cos(THETA) * 1e-3, rel=1e-6)
    lt = np.linalg.norm(r.lambda_t, axis=2)
    assert np.all(lt <= 0.5 * r.lambda_n * (1 + 1e-12)) and np.all(r.lambda_n >= 0.0)
