"""prox_planar's Newton polish on rank-deficient random planar problems.

The problems (``tests/contact/fixtures/planar_random_rankdef_s0_*.npz``) are 8 of the 17 /
3000 rank-deficient problems of ``python benchmarks/bench_contact.py --robustness 3000``
(seed 0; ``G = Wᵀ D W``, ``c = Wᵀ v``, ``n_dof < m``) that ``prox_planar`` without a polish
leaves at ``max_iter`` (10 000 sweeps); named by their index in that stream. Lemke solves
all of them. The kernel now tries full projected Newton steps on the planar natural map at
slow 50-sweep windows (the spatial polish's trigger, ``_polish_due``); the map is piecewise
linear, so once the iterate's pieces are a solution's, one step lands on it.
"""

from pathlib import Path

import numpy as np
import pytest
from reference import residual

from contact import ContactProblem, solve
from contact.kernels import natural_map_residual_planar, prox_planar

FIXTURES = sorted((Path(__file__).parent / "fixtures").glob("planar_random_*.npz"))
TOL = 1e-9


def test_the_fixtures_are_saved():
    assert len(FIXTURES) == 8


@pytest.mark.parametrize("path", FIXTURES, ids=[p.stem[14:] for p in FIXTURES])
def test_prox_planar_finishes_a_rank_deficient_problem(path):
    p = ContactProblem.load(path)
    G, c, mu, nb, m = np.array(p.G), np.array(p.c), np.array(p.mu), p.n_bilateral, p.size
    lam, xi = np.zeros(m), np.empty(m)
    it, st = prox_planar(G, c, mu, nb, lam, xi, TOL, 10_000)
    assert st == 0 and it <= 1000, (it, st)  # was max_iter (10 000 sweeps)
    rho = natural_map_residual_planar(G, c, mu, nb, lam, np.empty(m))
    ref_rho = residual(G, c, mu, nb, lam)  # numpy, independent of the kernel
    assert rho <= TOL and ref_rho <= TOL and abs(rho - ref_rho) <= 1e-13
    np.testing.assert_allclose(xi, G @ lam + c, rtol=0, atol=1e-13)
    _, ln, lt = p.split(lam)
    assert np.all(ln >= 0.0) and np.all(np.abs(lt.ravel()) <= mu * ln * (1 + 1e-12))
    # the same velocities as Lemke's pivoting (an independent, exact method)
    ref = solve(p, method="lemke")
    assert ref.success
    np.testing.assert_allclose(xi, ref.velocity, rtol=0, atol=2 * TOL)
