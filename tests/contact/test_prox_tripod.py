"""prox_spatial on the landing steps of the compliant tripod at k = 1e5 (steps 1–10).

The steps (``contact/fixtures/spatial_tripod_k1e5_step01..10.npz``) are logged from
``tests/fixed/test_spatial_compliant.py``'s tripod (three point feet on an implicit
Kelvin–Voigt plane, θ = 20°, μ = 0.5, h = 1e-3, k = 1e5, d = 2√(k/3)) through the spatial
engine's solver hook (each step's ``ContactProblem`` saved with ``ContactProblem.save``).
``G`` is 9 × 9 with three eigenvalues of 1e-11 … 5e-9 next to six of 2.9 … 6.4: the six
tangential impulses of the three feet are statically indeterminate (three in-plane DOF), and
the slight tilt of the
landing body leaves the null space only near-singular. In the solution foot 0 sticks and
feet 1, 2 slide on the boundary of their disks at |ξ_T| ≈ 1e-8 … 5e-8.

Plain Gauss–Seidel creeps: from sweep ≈ 10 on, the sweeps move along the near-null space
with a constant change (2e-8 per sweep on step 4) and a constant residual (5.3e-8), the
system restricted to the sticking face being inconsistent, until the feet reach their disk
boundaries (≈ 3e4 sweeps away) and then turn along the boundary with a contraction of
≈ 1 − 3e-5 per sweep. The previous prox left all ten at ``max_iter`` (10 000 sweeps,
residual 1.5e-9 … 5.3e-8); the kernel now finishes them with a rationed semismooth Newton
polish at a stalled window.
"""

import numpy as np
import pytest
from reference import gs_sweeps_spatial, residual_spatial

from contact import ContactProblem, solve
from contact.fixtures import FIXTURE_DIR
from contact.kernels import natural_map_residual_spatial, prox_spatial

STEPS = sorted(FIXTURE_DIR.glob("spatial_tripod_k1e5_step*.npz"))
TOL = 1e-9  # the spatial engine's tolerance (nsmb.spatial.simulate, thesis §3.4.2)


def _load(path):
    p = ContactProblem.load(path)
    return p, np.array(p.G), np.array(p.c), np.array(p.mu)


def test_the_ten_landing_steps_are_saved():
    assert len(STEPS) == 10


@pytest.mark.parametrize("path", STEPS, ids=[p.stem[-6:] for p in STEPS])
def test_prox_spatial_finishes_a_tripod_landing_step(path):
    p, G, c, mu = _load(path)
    m = p.size
    w = np.linalg.eigvalsh(G)
    assert w[2] < 1e-8 < 1.0 < w[3]  # rank 6 up to O(1e-9): the hard case
    lam, xi = np.zeros(m), np.empty(m)
    it, st = prox_spatial(G, c, mu, 0, lam, xi, TOL, 10_000)
    assert st == 0 and it <= 1000, (it, st)
    # residual measured independently of the kernel's own test
    rho = natural_map_residual_spatial(G, c, mu, 0, lam, np.empty(m))
    assert rho <= TOL
    assert abs(rho - residual_spatial(G, c, mu, 0, lam)) <= 1e-15
    np.testing.assert_allclose(xi, G @ lam + c, rtol=0, atol=1e-15)
    # admissible impulses
    ln, lt = lam[:3], lam[3:].reshape(3, 2)
    assert np.all(ln > 0.0) and np.all(np.linalg.norm(lt, axis=1) <= mu * ln * (1 + 1e-12))
    # the same motion as an independent solver (De Saxcé fixed point with Clarabel)
    ref = solve(p, method="clarabel-desaxce", tol=1e-11)
    assert ref.residual <= 1e-9
    np.testing.assert_allclose(xi, ref.velocity, rtol=0, atol=2 * TOL)
    # and the same contact modes: foot 0 sticks, feet 1, 2 slide against ξ_T at the cone
    xt = xi[3:].reshape(3, 2)
    assert np.linalg.norm(xt[0]) <= TOL
    for k in (1, 2):
        assert np.linalg.norm(lt[k]) == pytest.approx(mu[k] * ln[k], rel=1e-9)
        s = np.linalg.norm(xt[k])
        assert s > 5 * TOL  # really sliding (7e-9 … 5e-8), not round-off
        # friction opposes the slip, to the angle a residual <= tol allows (≈ tol / |ξ_T|)
        assert np.linalg.norm(lt[k] / np.linalg.norm(lt[k]) + xt[k] / s) <= 2 * TOL / s


def test_plain_sweeps_creep_on_the_worst_step():
    """The diagnosis: α = 1 sweeps stay at a constant residual while drifting coherently
    along the near-null space (the 50-sweep net displacement is 50 × the per-sweep change)."""
    _, G, c, mu = _load(FIXTURE_DIR / "spatial_tripod_k1e5_step04.npz")
    a = gs_sweeps_spatial(G, c, mu, 0, np.zeros(9), 200)
    b = gs_sweeps_spatial(G, c, mu, 0, a, 1)
    d = gs_sweeps_spatial(G, c, mu, 0, a, 50)
    r_a, r_d = residual_spatial(G, c, mu, 0, a), residual_spatial(G, c, mu, 0, d)
    assert r_a > 40 * TOL and r_d == pytest.approx(r_a, rel=1e-3)  # a plateau, far above tol
    step = np.abs(b - a).max()
    assert np.abs(d - a).max() == pytest.approx(50 * step, rel=1e-3)  # linear creep
    drift = (d - a) / np.linalg.norm(d - a)
    assert np.linalg.norm(G @ drift) < 1e-6  # along the near-null space of G
