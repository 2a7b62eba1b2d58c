"""Lemke on redundant contacts (box corners with identical tangent rows, rank-deficient G).

Regression for the problem logged by the engine (issue 3): two corners of a box on an
incline whose tangent rows differ only by ~1e-10 round-off.  The kernel used to pivot on
those differences and return ``status 0`` with a natural-map residual of 9.6e-3 and
``|Λ_T| > μ Λ_N``.  Now: tiny tableau entries are not pivots (``LEMKE_PIVOT_TOL``), the final
basis is checked against the LCP in the original data (``_lcp_ok``) and ``lemke_planar``
never returns status 0 with a residual above ``LEMKE_RESIDUAL_TOL``.
"""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from contact import ContactProblem, solve
from contact.fixtures import FIXTURE_DIR
from contact.kernels import (
    LEMKE_RESIDUAL_TOL,
    _lcp_ok,
    lemke_planar,
    natural_map_residual_planar,
)

FIXTURE = FIXTURE_DIR / "lemke_redundant_corners.npz"


def _planar_lcp(G, c, mu):
    """The two-sided-tangent LCP (all contacts frictional, no bilateral rows), as the kernel builds
    it."""
    k = len(mu)
    gnn, gnt, gtn, gtt = G[:k, :k], G[:k, k:], G[k:, :k], G[k:, k:]
    eye, zero = np.eye(k), np.zeros((k, k))
    A = np.block(
        [
            [gnn, gnt, -gnt, zero],
            [gtn, gtt, -gtt, eye],
            [-gtn, -gtt, gtt, eye],
            [np.diag(mu), -eye, -eye, zero],
        ]
    )
    return A, np.r_[c[:k], c[k:], -c[k:], np.zeros(k)]


def test_redundant_corners_fixture_solved_inside_the_cone():
    p = ContactProblem.load(FIXTURE)
    G, c, mu = np.asarray(p.G), np.asarray(p.c), np.asarray(p.mu)
    lam, xi = np.zeros(p.size), np.empty(p.size)
    piv, st_ = lemke_planar(G, c, mu, 0, lam, xi, 1000)
    assert st_ == 0, piv
    assert natural_map_residual_planar(G, c, mu, 0, lam, xi) <= 1e-12
    _, ln, lt = p.split(lam)
    lt = lt.ravel()
    assert np.all(ln >= 0) and np.all(np.abs(lt) <= mu * ln + 1e-14)
    s = solve(p, "lemke")
    assert s.success and s.residual <= 1e-12, s.message
    # the two corners are redundant: the split between them is not unique, but the total
    # normal and tangential impulses are (checked against prox)
    px = solve(p, "prox")
    assert px.success
    np.testing.assert_allclose(ln.sum(), px.impulse[:2].sum(), rtol=1e-6)
    np.testing.assert_allclose(lt.sum(), px.impulse[2:].sum(), rtol=1e-6)


def test_lcp_check_rejects_the_old_wrong_answer():
    """The basis the old kernel reported as solved (printed from its tableau) fails the LCP
    check in the original data: σ-row slack μΛ_N − β⁺ − β⁻ = −9.6e-3."""
    p = ContactProblem.load(FIXTURE)
    A, b = _planar_lcp(np.asarray(p.G), np.asarray(p.c), np.asarray(p.mu))
    z_bad = np.array([7.07703368e-03, 1.41867553e-03, 0, 0, 1.10329812e-02, 2.83735105e-04, 0, 0])
    assert (A @ z_bad + b).min() < -9e-3
    assert not _lcp_ok(A, b, z_bad)
    z_good = np.zeros(8)
    lam = solve(p, "lemke").impulse
    z_good[:2] = lam[:2]
    z_good[2:4] = np.maximum(lam[2:], 0)
    z_good[4:6] = np.maximum(-lam[2:], 0)
    xi = np.asarray(p.G) @ lam + np.asarray(p.c)
    z_good[6:] = np.abs(xi[2:])  # sigma = |xi_T|
    assert _lcp_ok(A, b, z_good)


def _box_corners_problem(rng, n_boxes, noise):
    """Boxes (x, y, θ) resting on a line, each touching it with 2–4 corners; corners on the
    same face share one tangent row (up to ``noise`` relative round-off), so G is rank
    deficient like the engine's box-on-incline problems."""
    n_dof = 3 * n_boxes
    normals, tangents, mus = [], [], []
    for b in range(n_boxes):
        half = rng.uniform(0.05, 0.5, size=2)
        k = int(rng.integers(2, 5))
        xs = rng.choice([-1.0, 1.0], size=k) * half[0]  # repeats = duplicated corners
        for x in xs:
            wn = np.zeros(n_dof)
            wt = np.zeros(n_dof)
            # point (x, -hy) in the body frame; normal +y, tangent +x (θ = 0)
            wn[3 * b : 3 * b + 3] = [0.0, 1.0, x]
            wt[3 * b : 3 * b + 3] = [1.0, 0.0, half[1]]
            wn *= 1 + noise * rng.normal(size=n_dof)
            wt *= 1 + noise * rng.normal(size=n_dof)
            normals.append(wn)
            tangents.append(wt)
            mus.append(rng.uniform(0.0, 1.2))
    W = np.column_stack(normals + tangents)
    minv = np.diag(np.tile(rng.uniform(0.2, 5.0, size=3), n_boxes))
    G = W.T @ minv @ W
    G = 0.5 * (G + G.T)
    v = rng.normal(size=n_dof)
    v[1::3] -= rng.uniform(0.0, 2.0, size=n_boxes)  # mostly approaching
    return ContactProblem.planar(G, W.T @ v, np.array(mus))


@settings(
    max_examples=80, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_boxes=st.integers(1, 3),
    noise=st.sampled_from([0.0, 1e-16, 1e-12, 1e-10, 1e-8]),
)
def test_lemke_on_duplicated_corners_solves_or_reports(seed, n_boxes, noise):
    p = _box_corners_problem(np.random.default_rng(seed), n_boxes, noise)
    G, c, mu = np.asarray(p.G), np.asarray(p.c), np.asarray(p.mu)
    lam, xi = np.zeros(p.size), np.empty(p.size)
    _, st_ = lemke_planar(G, c, mu, 0, lam, xi, 10_000)
    res = natural_map_residual_planar(G, c, mu, 0, lam, xi)
    # the kernel's status agrees with its residual: never "solved" with a wrong answer
    if st_ == 0:
        assert res <= LEMKE_RESIDUAL_TOL * max(1.0, np.abs(c).max())
    s = solve(p, "lemke")
    assert s.success == (s.residual <= 1e-9 and s.status == "solved")
    assert (s.success and s.residual <= 1e-8) or (not s.success and s.status != "solved")
