"""prox_spatial's Newton polish on random spatial problems where the sweeps converge slowly.

The problems (``tests/contact/fixtures/spatial_random_*.npz``) come from the random
spatial generator (``G = Wᵀ D W``, ``c = Wᵀ v``, 1–10 contacts, 0–2 bilateral rows,
``μ ~ U[0, 1.5]``; ``full`` has ``n_dof ≥ m``, ``rankdef`` ``n_dof < m``), named by seed and
index in the stream (``benchmarks/bench_contact.py --spatial-robustness``). The seven
``rankdef_s0_*`` are the 7 / 2000 problems a kernel with the stall trigger alone leaves at
``max_iter`` (10 000 sweeps, residual 8e-9 … 4e-4). Their sweeps converge linearly (no cycling,
no contact switch): the largest change falls by a constant 1.3–6 % per 50-sweep window, so the
stall trigger (a fall of less than 1 %) never fires; plain sweeps reach the tolerance only
after 11 681 … 49 696 sweeps. The kernel also tries the polish when the window's linear rate
predicts more remaining sweeps than an attempt costs.
"""

from pathlib import Path

import numpy as np
import pytest
from reference import residual_spatial

from contact import ContactProblem, solve
from contact.kernels import _polish_due, natural_map_residual_spatial, prox_spatial

FIXTURES = sorted((Path(__file__).parent / "fixtures").glob("spatial_random_*.npz"))
# where clarabel-desaxce converges (a De Saxcé fixed point, an independent solver): the
# five of them; on the seven rankdef_s0 problems its fixed point iteration stalls (200
# outer iterations, residual 2e-8 … 3e-3), so there the residual is the only judge
AGREE = {"full_s1_0368", "full_s5_1352", "rankdef_s1_1147", "rankdef_s3_1442", "rankdef_s5_1569"}
TOL = 1e-9


def _name(path):
    return path.stem.removeprefix("spatial_random_")


def test_the_fixtures_are_saved():
    names = {_name(p) for p in FIXTURES}
    assert len(names) == 12 and AGREE <= names
    assert sum(n.startswith("rankdef_s0_") for n in names) == 7


@pytest.mark.parametrize("path", FIXTURES, ids=[_name(p) for p in FIXTURES])
def test_prox_spatial_finishes_a_slowly_converging_problem(path):
    p = ContactProblem.load(path)
    G, c, mu, nb, m = np.array(p.G), np.array(p.c), np.array(p.mu), p.n_bilateral, p.size
    lam, xi = np.zeros(m), np.empty(m)
    it, st = prox_spatial(G, c, mu, nb, lam, xi, TOL, 10_000)
    assert st == 0 and it <= 2000, (it, st)  # was max_iter (10 000 sweeps)
    rho = natural_map_residual_spatial(G, c, mu, nb, lam, np.empty(m))
    ref_rho = residual_spatial(G, c, mu, nb, lam)  # numpy, independent of the kernel
    assert rho <= TOL and ref_rho <= TOL
    assert abs(rho - ref_rho) <= 1e-13  # the same quantity up to summation round-off
    np.testing.assert_allclose(xi, G @ lam + c, rtol=0, atol=1e-13)
    _, ln, lt = p.split(lam)
    assert np.all(ln >= 0.0)
    assert np.all(np.linalg.norm(lt, axis=1) <= mu * ln * (1 + 1e-12) + 1e-300)
    if _name(path) in AGREE:
        ref = solve(p, method="clarabel-desaxce", tol=TOL, tol_kind="absolute")
        assert ref.success and ref.residual <= TOL
        np.testing.assert_allclose(xi, ref.velocity, rtol=0, atol=2 * TOL)


def test_solve_reports_the_same_answer():
    s = solve(ContactProblem.load(FIXTURES[0]), "prox", tol_kind="absolute")
    assert s.success and s.status == "solved" and s.residual <= TOL and s.iterations <= 2000


def test_polish_trigger():
    """The window test of the polish (pure arithmetic: when an attempt is worth its cost)."""
    cost = 480  # sweeps: 2 _POLISH_STEPS _POLISH_COST (m + 1) at m = 9
    assert _polish_due(1.0, 1.0, TOL, cost)  # no decrease: a stall or a creep
    assert _polish_due(0.995, 1.0, TOL, cost)  # less than 1 % per window (the stall trigger)
    # 3.5 % per window (rankdef_s0_0448): 50 ln(1e-9 / 1e-3) / ln(0.965) ≈ 19 400 sweeps left
    assert _polish_due(1e-3, 1e-3 / 0.965, TOL, cost)
    assert _polish_due(2e-9, 2e-9 / 0.965, TOL, cost)  # ≈ 970 left
    assert not _polish_due(1.2e-9, 1.2e-9 / 0.965, TOL, cost)  # ≈ 260 left
    assert not _polish_due(1e-3, 1.0, TOL, cost)  # q = 1e-3: 100 sweeps left
    assert not _polish_due(5e-10, 5e-10 / 0.965, TOL, cost)  # changes already below tol
    assert not _polish_due(0.5, np.inf, TOL, cost)  # the first window has no rate
