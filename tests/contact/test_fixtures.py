"""Every method on every saved problem in contact/fixtures (hand-made and, later, logged)."""

import numpy as np
import pytest
from reference import enumerate_solutions

from contact import METHODS, ContactProblem, solve
from contact.fixtures import paths
from contact.fixtures.handmade import problems

PLANAR_ONLY = ("lemke", "osqp", "osqp-desaxce")
FIXTURES = paths()


def test_fixtures_present_and_handmade_reproducible():
    names = {p.stem for p in FIXTURES}
    made = problems()
    assert set(made) <= names
    for name, p in made.items():
        assert ContactProblem.load(FIXTURES[[q.stem for q in FIXTURES].index(name)]) == p


def _ccp_kkt(p: ContactProblem, lam, xi, tol=1e-6):
    """Anitescu CCP optimality: Λ ∈ K, ξ̃ ∈ K*, Λ·ξ = 0 (bilateral ξ = 0)."""
    _, ln, lt = p.split(lam)
    xb, xn, xt = p.split(xi)
    nt = np.linalg.norm(lt, axis=1)
    assert np.all(np.linalg.norm(xt, axis=1) * p.mu <= xn + tol)
    assert np.all(nt <= p.mu * ln + tol)
    assert abs(lam @ xi) <= tol and np.all(np.abs(xb) <= tol)


@pytest.mark.parametrize("path", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_every_method_on_fixture(path):
    p = ContactProblem.load(path)
    results = {}
    for method in METHODS:
        if p.dim != 2 and method in PLANAR_ONLY:
            with pytest.raises(ValueError, match="needs a planar problem"):
                solve(p, method)
            continue
        s = solve(p, method)
        results[method] = s
        assert s.method == method
        # the one rule of contact: success <=> finished and residual below tol
        assert s.success == (s.status == "solved")
        if s.success:
            assert s.residual <= 1e-9 and np.all(np.isfinite(s.impulse))
            np.testing.assert_allclose(s.velocity, p.velocity(s.impulse), atol=1e-12)
    assert results["prox"].success, results["prox"].message
    if p.dim == 2:
        assert results["lemke"].success, results["lemke"].message
    ccp = results["clarabel"]
    if ccp.status in ("solved", "relaxed"):
        _ccp_kkt(p, ccp.impulse, ccp.velocity)
    # agreement where the solution is unique (checked by mode enumeration, planar, small)
    if p.dim == 2 and p.n_contacts <= 4:
        sols = enumerate_solutions(
            np.asarray(p.G), np.asarray(p.c), np.asarray(p.mu), p.n_bilateral
        )
        if len(sols) == 1 and np.linalg.matrix_rank(p.G) == p.size:
            for method, s in results.items():
                if s.success:
                    np.testing.assert_allclose(s.impulse, sols[0], atol=1e-7, err_msg=method)
