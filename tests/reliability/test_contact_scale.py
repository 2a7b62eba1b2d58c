"""contact.solve and ContactProblem judge a problem the same way in any units.

Scaling ``G`` and ``c`` by ``s`` leaves the solution ``Λ`` unchanged (``ξ`` scales by
``s``); scaling ``c`` alone scales ``Λ`` by ``s``. Validation, the residual and
``success`` must follow: the same verdict and the same impulse at every scale, bit for bit
under powers of two (the normalisation is exact), to round-off under powers of ten.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from contact import METHODS, ContactProblem, solve
from contact.fixtures import paths
from contact.fixtures.handmade import problems
from contact.residual import natural_map_residual
from contact.scaling import problem_scale, relative_residual

SETTINGS = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
PLANAR_ONLY = ("lemke", "osqp", "osqp-desaxce")
HANDMADE = problems()
EPS = np.finfo(float).eps


def _scaled(p: ContactProblem, s_g: float, s_c: float) -> ContactProblem:
    return ContactProblem(p.G * s_g, p.c * s_c, p.mu, p.n_bilateral, p.dim, p.label)


def _methods(p: ContactProblem):
    return [m for m in METHODS if p.dim == 2 or m not in PLANAR_ONLY]


def _impulse_tol(method: str, ref) -> float:
    """How far two answers of one method may sit apart when the data differ by an ulp.

    Lemke ends in the same basis and re-solves it in the data: round-off, 1e-12 of the
    impulse. The iterative methods stop anywhere inside the tolerance (ρ_rel <= 1e-9) and
    the handmade problems have condition numbers up to ~1e3: 1e-5 of the impulse.
    """
    size = float(np.max(np.abs(ref.impulse), initial=0.0))
    return (1e-12 if method == "lemke" else 1e-5) * max(size, 1e-300)


@pytest.mark.parametrize("name", sorted(HANDMADE))
@pytest.mark.parametrize("s", [1e-12, 1e12])
def test_same_verdict_and_impulse_at_scale(name, s):
    """Each method answers a problem scaled by 1e-12 or 1e12 as it answers it at s = 1: at
    1e-12 the zero impulse is not a success, at 1e12 round-off of ξ is not a failure."""
    p = HANDMADE[name]
    q = _scaled(p, s, s)
    for method in _methods(p):
        ref, got = solve(p, method), solve(q, method)
        assert got.success == ref.success, (method, got.message, ref.message)
        assert got.status == ref.status, method
        if ref.success:
            tol = _impulse_tol(method, ref)
            np.testing.assert_allclose(got.impulse, ref.impulse, rtol=0, atol=tol, err_msg=method)
            # the velocity scales with the data: ξ = G Λ + c moves by at most m max|G| δΛ
            # with the impulse, plus the stopping tolerance on the velocity scale max|c|
            vtol = p.size * np.max(np.abs(p.G)) * tol + 1e-9 * np.max(np.abs(p.c))
            np.testing.assert_allclose(got.velocity, s * ref.velocity, rtol=0, atol=s * vtol,
                                       err_msg=method)
            assert got.relative_residual <= 1e-9


@pytest.mark.parametrize("name", sorted(HANDMADE))
def test_powers_of_two_are_bit_identical(name):
    """The normalisation is by powers of two: 2^±40 scaled data give the same bits."""
    p = HANDMADE[name]
    for k in (-40, 40):
        q = _scaled(p, 2.0**k, 2.0**k)
        for method in _methods(p):
            a, b = solve(p, method), solve(q, method)
            assert (a.success, a.status, a.iterations) == (b.success, b.status, b.iterations)
            assert np.array_equal(a.impulse, b.impulse), method
            assert a.relative_residual == b.relative_residual


@st.composite
def planar_problems(draw):
    n_c = draw(st.integers(1, 6))
    n_b = draw(st.integers(0, 2))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    m = n_b + 2 * n_c
    W = rng.normal(size=(m + 2, m))
    G = W.T @ np.diag(rng.uniform(0.2, 5.0, m + 2)) @ W
    c = W.T @ rng.normal(size=m + 2)
    mu = rng.uniform(0.0, 1.2, n_c)
    return ContactProblem.planar(0.5 * (G + G.T), c, mu, n_bilateral=n_b)


@settings(max_examples=40, **SETTINGS)
@given(planar_problems(), st.floats(-12.0, 12.0), st.floats(-12.0, 12.0))
def test_random_problems_over_scales(p, e_g, e_c):
    """G scaled by 10^e_g and c by 10^e_c, exponents in [-12, 12]: Λ scales by 10^e_c,
    the verdict and the relative residual's order of magnitude do not change."""
    s_g, s_c = 10.0**e_g, 10.0**e_c
    q = _scaled(p, s_g, s_c)
    for method in ("prox", "lemke"):
        ref, got = solve(p, method), solve(q, method)
        assert ref.success, ref.message  # full-rank random problems: both methods solve them
        assert got.success, got.message
        atol = _impulse_tol(method, ref) if method == "lemke" else 1e-6 * np.max(
            np.abs(ref.impulse))
        np.testing.assert_allclose(got.impulse, ref.impulse * (s_c / s_g), rtol=0,
                                   atol=atol * s_c / s_g)


def test_infeasible_problem_fails_at_every_scale():
    """ξ_1 + ξ_2 = -2 whatever Λ: no solution; no method may call an answer a success."""
    G = np.array([[1.0, -1.0, 0, 0], [-1.0, 1.0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]])
    p = ContactProblem.planar(G, [-1.0, -1.0, 0.0, 0.0], 0.0)  # two frictionless contacts
    for s in (1e-12, 1.0, 1e12):
        q = _scaled(p, s, s)
        for method in METHODS:
            sol = solve(q, method)
            assert not sol.success and sol.status != "solved", (s, method, sol.message)


def test_relative_residual_formula():
    """ρ_rel = ρ_g / (‖c‖∞ + g‖Λ‖∞), ρ_g the natural map with r = 1/g in velocity units
    (g = max G_ii rounded down to a power of two), computed here from its definition."""
    rng = np.random.default_rng(7)
    for name, p in HANDMADE.items():
        g = problem_scale(p).delassus
        lam = rng.normal(size=p.size) * np.max(np.abs(p.c)) / g
        xi = p.G @ lam + p.c
        _, ln, lt = p.split(lam)
        xb, xn, xt = p.split(xi)
        v = lt - xt / g
        nv = np.linalg.norm(v, axis=1)
        bound = p.mu * np.maximum(ln, 0.0)
        proj = v * np.where(nv > bound, bound / np.where(nv > 0, nv, 1.0), 1.0)[:, None]
        rho_g = max(np.max(np.abs(xb), initial=0.0),
                    np.max(np.abs(np.minimum(g * ln, xn)), initial=0.0),
                    np.max(g * np.linalg.norm(lt - proj, axis=1), initial=0.0))
        want = rho_g / (np.max(np.abs(p.c)) + g * np.max(np.abs(lam)))
        assert relative_residual(p, lam) == pytest.approx(want, rel=1e-13), name
        s = solve(p, "lemke" if p.dim == 2 else "prox")
        # compiled kernel vs numpy: the same quantity up to summation round-off
        assert s.relative_residual == pytest.approx(relative_residual(p, s.impulse),
                                                    rel=1e-10, abs=8 * EPS), name


def test_absolute_criterion_judges_the_data_as_given():
    """tol_kind="absolute" judges the unit-r natural map on the data as given: at 1e-12 the
    zero impulse passes it (what the engine's tolerance means on its own scale), and the
    relative criterion refuses it."""
    p = _scaled(HANDMADE["handmade_grasp_slip"], 1e-12, 1e-12)
    zero = np.zeros(p.size)
    assert natural_map_residual(p, zero) <= 1e-9
    assert relative_residual(p, zero) == pytest.approx(1.0)
    a = solve(p, "prox", tol_kind="absolute")
    assert a.success and a.residual <= 1e-9 and a.tol_kind == "absolute"
    r = solve(p, "prox")
    assert r.success and r.tol_kind == "relative" and r.relative_residual <= 1e-9
    assert np.max(np.abs(r.impulse)) > 0.1  # the real impulse, not zero


@pytest.mark.parametrize("s", [1e-12, 1.0, 1e12])
def test_validation_relative_to_norm(s):
    """Symmetry and semidefiniteness are judged relative to max|G|."""
    G = np.array([[2.0, 0.5], [0.5, 1.0]]) * s
    ContactProblem.planar(G, [1.0 * s, 0.0], 0.3)  # valid at every scale
    asym = G.copy()
    asym[0, 1] *= 1.001
    with pytest.raises(ValueError, match="G must be symmetric"):
        ContactProblem.planar(asym, [1.0, 0.0], 0.3)
    indefinite = np.array([[1.0, 0.0], [0.0, -1e-3]]) * s
    with pytest.raises(ValueError, match="G must be positive semidefinite"):
        ContactProblem.planar(indefinite, [1.0, 0.0], 0.3)
    # round-off of W^T M^-1 W (1e-15 relative) still passes
    ContactProblem.planar(G + np.array([[0.0, 1e-15], [0.0, 0.0]]) * s, [1.0, 0.0], 0.3)


def _ulp_perturbed(p: ContactProblem, seed: int) -> ContactProblem:
    """``G`` with every entry moved by one ulp (symmetrically): what ``G * 10^k`` does."""
    rng = np.random.default_rng(seed)
    e = np.triu(1.0 + rng.choice([-1.0, 1.0], size=p.G.shape) * EPS)
    return ContactProblem(p.G * (e + np.triu(e, 1).T), p.c, p.mu, p.n_bilateral, p.dim)


def test_fixture_verdicts_scale_free():
    """prox and lemke on every saved problem (engine steps, hard cases) at 1e-12 and 1e12:
    the verdict of s = 1 and, where solved, the same velocities (1e-6 of max|c|) and, where
    the solution is unique (cond G < 1e8), the same impulse. Hyperstatic ones (redundant
    contacts, the tripod's statically indeterminate friction) have a set of solutions.

    Scaling by 10^k rounds ``G`` by an ulp. Where an ulp already changes the verdict at
    s = 1 (the tripod landing: prox succeeds on two of four one-ulp perturbations of its
    ``G``, eigenvalues down to 8e-17 of max|G|) round-off, not scale, decides, and the
    verdict is not compared."""
    for path in paths():
        p = ContactProblem.load(path)
        unique = np.linalg.cond(p.G) < 1e8
        for method in ("prox", "lemke") if p.dim == 2 else ("prox",):
            ref = solve(p, method)
            stable = all(solve(_ulp_perturbed(p, k), method).success == ref.success
                         for k in range(2))
            for s in (1e-12, 1e12):
                got = solve(_scaled(p, s, s), method)
                what = f"{path.stem} {method} {s}"
                if stable:
                    assert got.success == ref.success, what
                if not (ref.success and got.success):
                    continue
                np.testing.assert_allclose(got.velocity / s, ref.velocity, rtol=0,
                                           atol=1e-6 * np.max(np.abs(p.c)), err_msg=what)
                if unique:
                    atol = (1e-9 if method == "lemke" else 1e-5) * np.max(np.abs(ref.impulse))
                    np.testing.assert_allclose(got.impulse, ref.impulse, rtol=0, atol=atol,
                                               err_msg=what)


def test_osqp_and_clarabel_silent_unless_verbose(capsys):
    """No output from any convex route, including OSQP's "Polishing not needed…" on a
    problem without an active set; verbose=True lets OSQP print."""
    G = np.array([[2.0, 0.5], [0.5, 1.0]])
    p = ContactProblem.planar(G, [-1.0, 0.2], np.zeros(0), n_bilateral=2)  # no bounds at all
    for method in ("osqp", "osqp-desaxce", "clarabel", "clarabel-desaxce"):
        for kind in ("relative", "absolute"):
            assert solve(p, method, tol_kind=kind).success
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""
    solve(p, "osqp", verbose=True)
    assert "OSQP" in capsys.readouterr().out


def test_absolute_path_is_the_kernels_answer():
    """tol_kind="absolute" (the engine's hooks) runs the method on the data as given: the
    same bits as the kernel called directly."""
    from contact.lemke import lemke
    from contact.prox import prox_gauss_seidel

    for name, p in HANDMADE.items():
        lam, _, it, _ = prox_gauss_seidel(p, 1e-9, 10_000)
        s = solve(p, "prox", tol_kind="absolute")
        assert np.array_equal(s.impulse, lam) and s.iterations == it, name
        if p.dim == 2:
            assert np.array_equal(solve(p, "lemke", tol_kind="absolute").impulse, lemke(p)[0])
