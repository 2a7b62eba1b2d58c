"""prox on hyperstatic problems: the stall window must not relax a coherent drift, but must
still relax a stall at the stopping test's floor.

The step (``tests/sweep/fixtures/disk_pile_hard_n30.npz``: 50 contacts on 30 disks, ``G``
100 × 100 with ≥ 10 zero eigenvalues) converges only slowly: for thousands of sweeps the
sweeps drift along the null space of ``G`` with a constant largest change and net displacement
≈ 50 × that change per 50-sweep window, until a contact switches. The previous stall rule
("largest change over a window not below the previous window's") read that as cycling,
halved α from sweep 300 on down to 1/1024 and reached ``max_iter`` (residual 7.6e-6 after
200 000 sweeps at tol 1e-6), while plain α = 1 sweeps converge in 4350.

The spatial tripod landing step (``contact/fixtures/spatial_tripod_landing.npz``, logged from
``tests/fixed/test_spatial_compliant.py``'s tripod, θ = 20°, μ = 0.5: three feet, 9 × 9 ``G``
of rank 6) is the other kind: α = 1 sweeps drift with a constant change of 4.8e-10, below
tol = 1e-9, while the residual stays at 1.18e-9; a halved α ends it.
"""

from pathlib import Path

import numpy as np
from reference import (
    disk_pile_problem,
    gs_sweeps,
    gs_sweeps_spatial,
    residual,
    residual_spatial,
)

from contact import ContactProblem
from contact.fixtures import FIXTURE_DIR
from contact.kernels import (
    natural_map_residual_planar,
    natural_map_residual_spatial,
    prox_planar,
    prox_spatial,
)

FIXTURE = Path(__file__).resolve().parents[1] / "sweep" / "fixtures" / "disk_pile_hard_n30.npz"


def test_prox_converges_on_a_hyperstatic_disk_pile_step():
    G, c, mu = disk_pile_problem(FIXTURE)
    m = G.shape[0]
    assert np.sum(np.linalg.eigvalsh(G) < 1e-12) >= 10  # hyperstatic: the hard case
    tol = 1e-6  # the disk-pile scene's tolerance
    lam, xi = np.zeros(m), np.empty(m)
    it, st = prox_planar(G, c, mu, 0, lam, xi, tol, 20_000)
    assert st == 0, (it, st)
    fresh = np.empty(m)
    rho = natural_map_residual_planar(G, c, mu, 0, lam, fresh)
    assert rho <= tol
    assert abs(rho - residual(G, c, mu, 0, lam)) <= 1e-15
    np.testing.assert_allclose(xi, G @ lam + c, atol=1e-14)
    assert np.all(lam[: m // 2] >= 0.0)
    assert np.all(np.abs(lam[m // 2 :]) <= mu * lam[: m // 2] + 1e-15)


def test_prox_keeps_alpha_one_through_a_coherent_drift():
    """During the drift (sweeps 150-750 here) the kernel performs exactly the plain α = 1
    sweeps; the old rule had halved α at sweep 300 (and again at 450)."""
    G, c, mu = disk_pile_problem(FIXTURE)
    m = G.shape[0]
    lam = np.zeros(m)
    it, st = prox_planar(G, c, mu, 0, lam, np.empty(m), 1e-300, 500)
    assert (it, st) == (500, 1)
    np.testing.assert_allclose(lam, gs_sweeps(G, c, mu, 0, np.zeros(m), 500), rtol=0, atol=1e-13)


def test_prox_spatial_relaxes_a_stall_below_the_tolerance():
    p = ContactProblem.load(FIXTURE_DIR / "spatial_tripod_landing.npz")
    G, c, mu, m = np.array(p.G), np.array(p.c), np.array(p.mu), p.size
    tol = 1e-9
    assert np.linalg.matrix_rank(G, tol=1e-9) == 6
    plain = gs_sweeps_spatial(G, c, mu, 0, np.zeros(m), 2000)
    assert residual_spatial(G, c, mu, 0, plain) > tol  # α = 1 alone does not get there
    lam, xi = np.zeros(m), np.empty(m)
    it, st = prox_spatial(G, c, mu, 0, lam, xi, tol, 10_000)
    assert st == 0 and it < 1000, (it, st)
    rho = natural_map_residual_spatial(G, c, mu, 0, lam, np.empty(m))
    assert rho <= tol and abs(rho - residual_spatial(G, c, mu, 0, lam)) <= 1e-15
    ln, lt = lam[:3], lam[3:].reshape(3, 2)
    assert np.all(ln >= 0.0) and np.all(np.linalg.norm(lt, axis=1) <= mu * ln + 1e-15)
