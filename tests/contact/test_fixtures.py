"""Every method on every saved problem in contact/fixtures (hand-made and, later, logged)."""

import numpy as np
import pytest
from reference import enumerate_solutions

from contact import METHODS, ContactProblem, solve
from contact.fixtures import paths
from contact.fixtures.handmade import problems

PLANAR_ONLY = ("lemke", "osqp", "osqp-desaxce")
FIXTURES = paths()


# Stored fixtures are compared to a fresh build to a few ulps of each array's scale: the
# generator forms G = W^T M^-1 W and c = W^T v by BLAS products, whose summation order (and
# so the last bit) depends on the BLAS build. A change of the generator moves entries by O(1).
_ULPS = 64 * np.finfo(float).eps


def _close_to_ulps(stored: ContactProblem, made: ContactProblem) -> None:
    assert (stored.n_bilateral, stored.dim, stored.label) == (
        made.n_bilateral,
        made.dim,
        made.label,
    )
    assert np.array_equal(stored.mu, made.mu)  # typed in, never computed
    for name in ("G", "c"):
        a, b = getattr(stored, name), getattr(made, name)
        scale = float(np.max(np.abs(b), initial=0.0))
        np.testing.assert_allclose(a, b, rtol=0, atol=_ULPS * scale, err_msg=name)


def test_fixtures_present_and_handmade_reproducible():
    names = {p.stem for p in FIXTURES}
    made = problems()
    assert set(made) <= names
    for name, p in made.items():
        _close_to_ulps(ContactProblem.load(FIXTURES[[q.stem for q in FIXTURES].index(name)]), p)


def test_handmade_deterministic_run_against_run():
    """Bit for bit on one machine: two builds in one process give equal problems."""
    a, b = problems(), problems()
    assert a.keys() == b.keys()
    assert all(a[k] == b[k] for k in a)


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
    """The fixtures are engine-scale steps: judged by the engine's absolute criterion."""
    p = ContactProblem.load(path)
    results = {}
    for method in METHODS:
        if p.dim != 2 and method in PLANAR_ONLY:
            with pytest.raises(ValueError, match="needs a planar problem"):
                solve(p, method)
            continue
        s = solve(p, method, tol_kind="absolute")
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
