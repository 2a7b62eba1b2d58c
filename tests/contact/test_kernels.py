"""Compiled kernels against plain-numpy references: residual, prox sweeps, Lemke vs enumeration."""

import numpy as np
import pytest
from reference import enumerate_solutions, gs_sweeps, random_problem, residual

from contact import ContactProblem, residual_parts
from contact.kernels import (
    lemke_planar,
    natural_map_residual_planar,
    natural_map_residual_spatial,
    prox_planar,
    prox_spatial,
)
from contact.lemke import lcp_matrices, solve_lcp


def test_residual_kernel_matches_numpy_planar():
    rng = np.random.default_rng(10)
    for trial in range(50):
        nb = trial % 3
        G, c, mu = random_problem(rng, int(rng.integers(1, 7)), nb)
        lam = rng.normal(size=G.shape[0])
        xi = np.empty_like(lam)
        r = natural_map_residual_planar(G, c, mu, nb, lam, xi)
        np.testing.assert_allclose(xi, G @ lam + c, rtol=1e-13, atol=1e-13)
        assert r == pytest.approx(residual(G, c, mu, nb, lam), rel=1e-12, abs=1e-14)
        p = ContactProblem.planar(G, c, mu, nb)
        assert r == pytest.approx(residual_parts(p, lam).total, rel=1e-12, abs=1e-14)


def test_residual_kernel_matches_numpy_spatial():
    rng = np.random.default_rng(11)
    for _ in range(30):
        n_c, nb = int(rng.integers(1, 5)), int(rng.integers(0, 3))
        m = nb + 3 * n_c
        W = rng.normal(size=(m + 2, m))
        G = W.T @ W
        G = 0.5 * (G + G.T)
        c, mu = rng.normal(size=m), rng.uniform(0, 1.5, n_c)
        lam = rng.normal(size=m)
        lam[nb : nb + n_c] = np.abs(lam[nb : nb + n_c])
        xi = np.empty(m)
        r = natural_map_residual_spatial(G, c, mu, nb, lam, xi)
        p = ContactProblem.spatial(G, c, mu, nb)
        assert r == pytest.approx(residual_parts(p, lam).total, rel=1e-12, abs=1e-14)


def test_prox_sweeps_match_reference():
    """Before any relaxation change (< 10 sweeps) the kernel performs exactly the plain (α = 1)
    sweeps."""
    rng = np.random.default_rng(12)
    for trial in range(20):
        nb = trial % 3
        G, c, mu = random_problem(rng, int(rng.integers(1, 6)), nb)
        lam0 = rng.normal(size=G.shape[0])
        for sweeps in (1, 3, 9):
            lam = lam0.copy()
            xi = np.empty_like(lam)
            it, st = prox_planar(G, c, mu, nb, lam, xi, 1e-300, sweeps)
            # st == 0 only if a sweep changed nothing at all (an exact solution)
            assert (it, st) == (sweeps, 1) or (st == 0 and it <= sweeps)
            np.testing.assert_allclose(lam, gs_sweeps(G, c, mu, nb, lam0, it), atol=1e-12)
            np.testing.assert_allclose(xi, G @ lam + c, atol=1e-12)


def test_prox_status_codes():
    G = np.eye(2)
    xi = np.empty(2)
    lam = np.zeros(2)
    assert prox_planar(G, np.array([np.inf, 0.0]), np.array([0.5]), 0, lam, xi, 1e-9, 100)[1] == 2
    lam = np.zeros(2)
    # rank-deficient and infeasible: xi_N1 + xi_N2 = -2 whatever the impulse, so both
    # cannot be >= 0; the sweeps must stop without claiming convergence
    G = np.array([[1.0, -1, 0, 0], [-1, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    c = np.array([-1.0, -1.0, 0, 0])
    lam = np.zeros(4)
    it, st = prox_planar(G, c, np.zeros(2), 0, lam, np.empty(4), 1e-9, 500)
    assert st in (1, 2) and it <= 500


def test_lemke_matches_enumeration_where_unique():
    rng = np.random.default_rng(13)
    n_unique = 0
    for trial in range(60):
        nb = trial % 2
        G, c, mu = random_problem(rng, int(rng.integers(1, 4)), nb)
        sols = enumerate_solutions(G, c, mu, nb)
        lam = np.zeros(G.shape[0])
        xi = np.empty_like(lam)
        piv, st = lemke_planar(G, c, mu, nb, lam, xi, 1000)
        assert st == 0
        assert natural_map_residual_planar(G, c, mu, nb, lam, xi) < 1e-10
        assert sols, "enumeration found no solution although Lemke did"
        # Lemke's answer is one of the enumerated solutions
        assert min(np.max(np.abs(lam - s)) for s in sols) < 1e-7
        n_unique += len(sols) == 1
    assert n_unique > 30


def test_lemke_status_codes():
    xi = np.empty(2)
    lam = np.zeros(2)
    # no solution: G = 0, the normal velocity is negative whatever the impulse -> ray
    piv, st = lemke_planar(
        np.zeros((2, 2)), np.array([-1.0, 0.0]), np.array([0.3]), 0, lam, xi, 100
    )
    assert st == 1
    G = np.array([[2.0, 0.5], [0.5, 1.0]])
    piv, st = lemke_planar(G, np.array([-1.0, 3.0]), np.array([0.3]), 0, lam, xi, 1)
    assert (piv, st) == (1, 2)


def test_solve_lcp_murty_and_degenerate():
    z, piv, st = solve_lcp([[2.0, 1.0], [1.0, 2.0]], [-5.0, -6.0])
    assert st == 0
    np.testing.assert_allclose(z, [4 / 3, 7 / 3], atol=1e-14)
    # a degenerate LCP (ties in every ratio test): M = I, q with repeated entries
    z, piv, st = solve_lcp(np.eye(4), [-1.0, -1.0, -1.0, -1.0])
    assert st == 0
    np.testing.assert_allclose(z, 1.0, atol=1e-14)
    # the classical cycling-prone example shape: zero rows in b of the friction LCP
    p = ContactProblem.planar(np.eye(4), [-1.0, -1.0, 0.0, 0.0], [0.0, 0.5])
    A, b = lcp_matrices(p)
    z, piv, st = solve_lcp(A, b)
    assert st == 0
    w = A @ z + b
    assert z.min() >= 0 and w.min() > -1e-12 and abs(z @ w) < 1e-12


def test_prox_spatial_reduces_to_planar_when_second_tangent_is_decoupled():
    """A spatial problem whose second tangent is decoupled and unloaded has the planar solution."""
    rng = np.random.default_rng(14)
    G2, c2, mu = random_problem(rng, 2, 0)
    n = 2
    G3 = np.zeros((3 * n, 3 * n))
    c3 = np.zeros(3 * n)
    idx = [0, 1, 2, 4]  # N1, N2, T1(contact 1), T1(contact 2)
    G3[np.ix_(idx, idx)] = G2
    G3[3, 3] = G3[5, 5] = 1.0
    c3[idx] = c2
    lam3, xi3 = np.zeros(6), np.empty(6)
    it, st = prox_spatial(G3, c3, mu, 0, lam3, xi3, 1e-11, 10_000)
    assert st == 0
    lam2 = np.zeros(4)
    assert lemke_planar(G2, c2, mu, 0, lam2, np.empty(4), 1000)[1] == 0
    np.testing.assert_allclose(lam3[idx], lam2, atol=1e-9)
    assert abs(lam3[3]) < 1e-12 and abs(lam3[5]) < 1e-12


def test_lemke_highly_degenerate_duplicated_contacts():
    """Eight copies of one contact (identical W columns): every ratio test ties; the
    lexicographic rule must still terminate with a solution."""
    rng = np.random.default_rng(15)
    for trial in range(5):
        w = rng.normal(size=(3, 2))
        n_c = 8
        W = np.column_stack([w[:, 0]] * n_c + [w[:, 1]] * n_c)
        G = W.T @ W
        G = 0.5 * (G + G.T)
        v = rng.normal(size=3)
        v -= 2 * abs(w[:, 0] @ v) * w[:, 0] / (w[:, 0] @ w[:, 0])  # approaching
        c = W.T @ v
        mu = np.full(n_c, 0.5) if trial % 2 else np.zeros(n_c)
        lam, xi = np.zeros(2 * n_c), np.empty(2 * n_c)
        piv, st = lemke_planar(G, c, mu, 0, lam, xi, 10_000)
        assert st == 0, (trial, piv)
        assert natural_map_residual_planar(G, c, mu, 0, lam, xi) < 1e-10


def test_prox_relaxation_rescues_a_cycling_single_contact():
    """With α = 1 the plain sweeps cycle on this single contact (|Λ_T| hits μΛ_N and
    bounces); the kernel's α-halving (after 10 growing sweeps, plus the stall window) converges to
    the
    unique solution found by Lemke."""
    G = np.array([[0.477545, 0.554313], [0.554313, 0.660262]])
    c = np.array([-0.193803, -1.694992])
    mu = np.array([0.9694])
    plain = gs_sweeps(G, c, mu, 0, np.zeros(2), 2000)
    assert residual(G, c, mu, 0, plain) > 1e-2
    lam, xi = np.zeros(2), np.empty(2)
    it, st = prox_planar(G, c, mu, 0, lam, xi, 1e-9, 10_000)
    assert st == 0 and it > 50
    ref = np.zeros(2)
    assert lemke_planar(G, c, mu, 0, ref, np.empty(2), 100)[1] == 0
    assert len(enumerate_solutions(G, c, mu, 0)) == 1
    np.testing.assert_allclose(lam, ref, atol=1e-8)


def test_lemke_reduced_frictionless_rows_match_full_lcp():
    """Contacts with μ = 0 are pivoted on their normal row only; the answer must solve the
    full two-sided-tangent LCP as well (checked by Lemke on the full matrix)."""
    rng = np.random.default_rng(16)
    for _ in range(20):
        n_c = int(rng.integers(2, 7))
        G, c, mu = random_problem(rng, n_c, extra_dof=(1, 4))
        mu[rng.random(n_c) < 0.5] = 0.0
        p = ContactProblem.planar(G, c, mu)
        lam, xi = np.zeros(2 * n_c), np.empty(2 * n_c)
        assert lemke_planar(G, c, mu, 0, lam, xi, 1000)[1] == 0
        assert natural_map_residual_planar(G, c, mu, 0, lam, xi) < 1e-10
        assert np.all(lam[n_c:][mu == 0] == 0.0)
        A, b = lcp_matrices(p)
        z, _, st = solve_lcp(A, b)
        assert st == 0
        full = np.concatenate([z[:n_c], z[n_c : 2 * n_c] - z[2 * n_c : 3 * n_c]])
        xi_full = np.empty(2 * n_c)
        assert natural_map_residual_planar(G, c, mu, 0, full, xi_full) < 1e-9
        if len(enumerate_solutions(G, c, mu, 0)) == 1:
            np.testing.assert_allclose(lam, full, atol=1e-8)
