"""Hypothesis-generated random PSD planar problems: lemke and prox reach the tolerance on
every problem, and agree with each other (and with a brute-force enumeration) where the
solution is unique."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reference import enumerate_solutions

from contact import ContactProblem, solve

SETTINGS = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def problems(draw, max_contacts=16, max_bilateral=2, full_rank=True):
    n_c = draw(st.integers(1, max_contacts))
    n_b = draw(st.integers(0, max_bilateral))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    m = n_b + 2 * n_c
    n_dof = m + int(rng.integers(0, 4)) if full_rank else max(1, m - int(rng.integers(1, m + 1)))
    W = rng.normal(size=(n_dof, m))
    Minv = np.diag(rng.uniform(0.2, 5.0, n_dof))
    G = W.T @ Minv @ W
    G = 0.5 * (G + G.T)
    c = W.T @ rng.normal(size=n_dof)
    mu = np.array(draw(st.lists(st.floats(0.0, 1.5), min_size=n_c, max_size=n_c)))
    return ContactProblem.planar(G, c, mu, n_bilateral=n_b)


@settings(max_examples=60, **SETTINGS)
@given(problems())
def test_lemke_and_prox_reach_tolerance(p):
    lk = solve(p, "lemke", tol_kind="absolute")
    px = solve(p, "prox", tol_kind="absolute")
    assert lk.success and lk.residual <= 1e-8, lk.message
    assert px.success and px.residual <= 1e-8, px.message
    for s in (solve(p, "lemke"), solve(p, "prox")):  # the default, scale-invariant criterion
        assert s.success and s.relative_residual <= 1e-9, s.message
    if not p.mu.any():  # frictionless, G positive definite: unique solution
        np.testing.assert_allclose(lk.impulse, px.impulse, atol=1e-7)


@settings(max_examples=40, **SETTINGS)
@given(problems(max_contacts=3))
def test_lemke_prox_agree_where_unique(p):
    """Small problems: enumerate every contact mode; where exactly one solution exists,
    lemke and prox must both return it."""
    sols = enumerate_solutions(np.asarray(p.G), np.asarray(p.c), np.asarray(p.mu), p.n_bilateral)
    assert sols
    lk, px = solve(p, "lemke"), solve(p, "prox")
    assert lk.success and px.success
    if len(sols) == 1:
        np.testing.assert_allclose(lk.impulse, sols[0], atol=1e-7)
        np.testing.assert_allclose(px.impulse, sols[0], atol=1e-7)
    else:  # non-unique (Painlevé-type): each answer is one of the solutions
        for s in (lk, px):
            assert min(np.max(np.abs(s.impulse - q)) for q in sols) < 1e-6


@settings(max_examples=25, **SETTINGS)
@given(problems(max_contacts=8, full_rank=False))
def test_rank_deficient_solved_or_reported(p):
    """Singular G (fewer generalized velocities than rows): never a crash or a NaN."""
    for method, kind in (("lemke", "absolute"), ("prox", "absolute"), ("prox", "relative")):
        s = solve(p, method, max_iter=3000 if method == "prox" else None, tol_kind=kind)
        judged = s.residual if kind == "absolute" else s.relative_residual
        assert np.isfinite(judged) or not s.success
        assert s.success == (judged <= 1e-9 and s.status == "solved")
        if s.success:
            assert np.all(np.isfinite(s.impulse))
    # consistent data (c = Wᵀv): Lemke finds a solution
    assert solve(p, "lemke").success
