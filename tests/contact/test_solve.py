"""solve(): every method on problems with known answers, agreement, failure reporting."""

import numpy as np
import pytest
from reference import random_problem

from contact import METHODS, ContactProblem, solve

# Delassus matrix of the non-fixed grasp S1 at q(0) (order N1, N2, T1, T2)
G_GRASP = np.array(
    [
        [4.8338, -1, 0.955, -1.7321],
        [-1, 4.8338, 1.7321, -0.955],
        [0.955, 1.7321, 7.0632, 3],
        [-1.7321, -0.955, 3, 7.0632],
    ]
)
EXACT = ("prox", "lemke", "osqp", "osqp-desaxce", "clarabel-desaxce")


def murty():
    """Murty's LCP M=[[2,1],[1,2]], q=[-5,-6], z=(4/3, 7/3), as two frictionless contacts."""
    G = np.eye(4)
    G[:2, :2] = [[2.0, 1.0], [1.0, 2.0]]
    return ContactProblem.planar(G, [-5.0, -6.0, 0.0, 0.0], [0.0, 0.0])


@pytest.mark.parametrize("method", METHODS)
def test_murty_every_method(method):
    s = solve(murty(), method)
    assert s.success, s.message
    assert s.status == "solved" and s.method == method
    np.testing.assert_allclose(s.impulse, [4 / 3, 7 / 3, 0, 0], atol=1e-8)
    np.testing.assert_allclose(s.velocity, murty().velocity(s.impulse), atol=1e-14)
    assert s.residual <= 1e-9 and s.wall_time > 0


def block(v_n, v_t, mu, m=2.0):
    """A point mass on a plane: G = I/m, c = (v_N, v_T): the impact impulse in closed form."""
    return ContactProblem.planar(np.eye(2) / m, [v_n, v_t], [mu])


@pytest.mark.parametrize("method", EXACT)
def test_point_mass_stick_and_slide(method):
    # stick: |v_T| m <= mu m |v_N|  ->  Λ = -m (v_N, v_T)
    s = solve(block(-1.0, 0.2, 0.5), method)
    assert s.success, s.message
    np.testing.assert_allclose(s.impulse, [2.0, -0.4], atol=1e-8)
    # slide: Λ_N = m|v_N| = 2, Λ_T = -μ Λ_N = -1, ξ_T = 3 - 1/2 = 2.5 > 0
    s = solve(block(-1.0, 3.0, 0.5), method)
    assert s.success, s.message
    np.testing.assert_allclose(s.impulse, [2.0, -1.0], atol=1e-8)
    np.testing.assert_allclose(s.velocity, [0.0, 2.5], atol=1e-8)
    # separating: no impulse
    s = solve(block(0.5, 3.0, 0.5), method)
    assert s.success and np.allclose(s.impulse, 0.0, atol=1e-9)


def test_clarabel_ccp_is_anitescu_in_slip():
    """Spec A10: the CCP reproduces stick, and shows ξ_N = μ|ξ_T| > 0 in slip (not Coulomb)."""
    s = solve(block(-1.0, 0.2, 0.5), "clarabel")
    assert s.success
    np.testing.assert_allclose(s.impulse, [2.0, -0.4], atol=1e-8)
    s = solve(block(-1.0, 3.0, 0.5), "clarabel")
    assert not s.success and s.status == "relaxed" and "Anitescu" in s.message
    lam_n, lam_t = s.impulse
    xi_n, xi_t = s.velocity
    assert abs(lam_t) == pytest.approx(0.5 * lam_n, rel=1e-7)
    assert xi_n == pytest.approx(0.5 * abs(xi_t), rel=1e-6) and xi_n > 0.1
    assert s.residual > 1e-3


def test_bilateral_and_unilateral_mix():
    """A bilateral row ties two contacts: ξ_B = ξ_N1 - ξ_N2 = 0 (a rigid link)."""
    rng = np.random.default_rng(5)
    for _ in range(10):
        G, c, mu = random_problem(rng, 3, n_bil=2)
        p = ContactProblem.planar(G, c, mu, n_bilateral=2)
        ref = solve(p, "lemke")
        assert ref.success, ref.message
        assert np.max(np.abs(ref.velocity[:2])) < 1e-9
        for method in ("prox", "clarabel-desaxce", "osqp-desaxce"):
            s = solve(p, method)
            assert s.success, (method, s.message)


def test_frictionless_all_methods_agree():
    """μ = 0 with positive definite G: a strictly convex QP, one solution; all methods find it."""
    rng = np.random.default_rng(6)
    for trial in range(8):
        nb = trial % 3
        G, c, _ = random_problem(rng, int(rng.integers(1, 9)), n_bil=nb, extra_dof=(1, 4))
        p = ContactProblem.planar(G, c, np.zeros((G.shape[0] - nb) // 2), n_bilateral=nb)
        sols = {m: solve(p, m) for m in METHODS}
        for m, s in sols.items():
            assert s.success, (m, s.message)
            np.testing.assert_allclose(s.impulse, sols["lemke"].impulse, atol=1e-7, err_msg=m)


def test_rank_deficient_redundant_contacts_reported_never_nan():
    """Two identical contacts (W columns repeated): G singular; answers finite, status honest."""
    rng = np.random.default_rng(7)
    for trial in range(6):
        n_dof = 3
        W1 = rng.normal(size=(n_dof, 2))  # one contact: normal, tangent directions
        W = np.column_stack([W1[:, 0], W1[:, 0], W1[:, 1], W1[:, 1]])  # N1 = N2, T1 = T2
        G = W.T @ W
        G = 0.5 * (G + G.T)
        c = W.T @ rng.normal(size=n_dof)
        p = ContactProblem.planar(G, c, [0.4, 0.4] if trial % 2 else [0.0, 0.0])
        for method in METHODS:
            s = solve(p, method)
            assert np.all(np.isfinite(s.impulse)) or not s.success, method
            assert np.isfinite(s.residual) or not s.success
            assert s.success == (s.residual <= 1e-9 and s.status == "solved")
        for method in ("lemke", "prox"):
            s = solve(p, method)
            assert s.success, (method, s.message)
        # the total impulse of the pair is what is determined
        a, b = solve(p, "lemke"), solve(p, "prox")
        np.testing.assert_allclose(
            a.impulse[0] + a.impulse[1], b.impulse[0] + b.impulse[1], atol=1e-7
        )


def test_infeasible_problem_is_reported_not_raised():
    p = ContactProblem.planar(
        np.array([[1.0, -1, 0, 0], [-1, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
        [-1.0, -1.0, 0.0, 0.0],
        [0.0, 0.0],
    )
    for method in METHODS:
        s = solve(p, method, max_iter=300)
        assert not s.success, method
        assert s.status != "solved"


def test_warm_start_prox_fewer_sweeps():
    p = ContactProblem.planar(G_GRASP, [-0.5, -0.4, 0.3, -0.2], [0.3, 0.3])
    cold = solve(p, "prox")
    assert cold.iterations > 5
    warm = solve(p, "prox", warm_start=cold.impulse)
    assert cold.success and warm.success
    assert warm.iterations < cold.iterations
    np.testing.assert_allclose(warm.impulse, cold.impulse, atol=1e-8)


def test_success_requires_residual_below_tol():
    rng = np.random.default_rng(9)
    G, c, mu = random_problem(rng, 6)
    p = ContactProblem.planar(G, c, mu)
    s = solve(p, "prox", max_iter=2)
    assert not s.success and s.status == "max_iter" and s.iterations == 2
    assert s.residual > 1e-9


def test_spatial_prox_and_clarabel():
    """Spatial point mass sliding diagonally: Λ_T = -μ Λ_N ξ_T/|ξ_T| (isotropic Coulomb, (D.13))."""
    p = ContactProblem.spatial(np.eye(3), [-1.0, 3.0, 4.0], [0.5])
    expected = [1.0, -0.5 * 0.6, -0.5 * 0.8]
    for method in ("prox", "clarabel-desaxce"):
        s = solve(p, method)
        assert s.success, (method, s.message)
        np.testing.assert_allclose(s.impulse, expected, atol=1e-8)
    s = solve(p, "clarabel")
    assert s.status == "relaxed" and s.velocity[0] == pytest.approx(
        0.5 * np.hypot(*s.velocity[1:]), rel=1e-6
    )
    for method in ("lemke", "osqp", "osqp-desaxce"):
        with pytest.raises(ValueError, match="needs a planar problem"):
            solve(p, method)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(method="simplex"), "method must be one of"),
        (dict(tol=0.0), "tol must be a positive finite number; got 0.0"),
        (dict(tol=float("nan")), "tol must be a positive finite number"),
        (dict(max_iter=0), "max_iter must be a positive integer or None; got 0"),
        (dict(warm_start=[1.0]), r"warm_start must have shape \(4,\)"),
        (dict(warm_start=[np.nan, 0, 0, 0]), "warm_start must be finite"),
    ],
)
def test_bad_solve_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        solve(murty(), **kwargs)
    with pytest.raises(ValueError, match="problem must be a ContactProblem"):
        solve(np.eye(2))


@pytest.mark.parametrize("method", METHODS)
def test_pure_bilateral_and_empty_problems(method):
    G = np.array([[2.0, 0.5], [0.5, 1.0]])
    c = np.array([1.0, -2.0])
    s = solve(ContactProblem.planar(G, c, np.zeros(0), n_bilateral=2), method)
    assert s.success, s.message
    np.testing.assert_allclose(s.impulse, np.linalg.solve(G, -c), atol=1e-8)
    e = solve(ContactProblem.planar(np.zeros((0, 0)), np.zeros(0), np.zeros(0)), method)
    assert e.success and e.impulse.shape == (0,) and e.residual == 0.0


def test_backend_solved_but_residual_above_tol_is_not_success():
    """Clarabel reports Solved on Murty's problem, but an interior point does not reach a
    residual of 1e-15: contact says so."""
    s = solve(murty(), "clarabel", tol=1e-15)
    assert "Clarabel status Solved" in s.message or "AlmostSolved" in s.message
    assert s.residual > 1e-15
    assert not s.success and s.status == "inaccurate"
