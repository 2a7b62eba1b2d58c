"""A10: the grasp's logged step problems, solved by every `contact` method.

Fixtures ``contact/fixtures/grasp_*.npz`` hold the engine's per-step problem of selected
S1/S2 steps (sticking, sliding, impact, opening; written by
``problems/nonfixed_grasp_fixtures.py``) with the run's impulses and the step's start state.
"""

from pathlib import Path

import numpy as np
import pytest

from contact import METHODS, ContactProblem, solve
from contact.kernels import lemke_planar, prox_planar
from nsmb.studies.nonfixed_grasp.fixtures import select_steps, step_problem
from nsmb.studies.nonfixed_grasp.params import s1_params, s2_params

FIXTURES = sorted((Path(__file__).resolve().parents[2] / "contact" / "fixtures")
                  .glob("grasp_*.npz"))
EXACT = ("prox", "lemke", "osqp", "osqp-desaxce")


def _load(path):
    with np.load(path, allow_pickle=False) as z:
        extra = {k: z[k] for k in ("reference_Lambda", "active_contacts", "t_A", "q_A", "u_A",
                                   "category")}
    return ContactProblem.load(path), extra


def test_at_least_20_fixtures_covering_all_regimes():
    assert len(FIXTURES) >= 20
    cats = {str(_load(f)[1]["category"]) for f in FIXTURES}
    assert cats == {"stick", "slide", "impact", "opening"}
    assert {f.name.split("_")[1] for f in FIXTURES} == {"s1", "s2"}


@pytest.mark.parametrize("path", FIXTURES, ids=lambda f: f.stem)
def test_every_method_solves_and_exact_methods_agree(path):
    prob, extra = _load(path)
    sols = {m: solve(prob, method=m, tol=1e-9) for m in METHODS}
    for m, s in sols.items():
        assert np.all(np.isfinite(s.impulse)), m
    ref = sols["prox"].impulse
    for m in EXACT:
        assert sols[m].success and sols[m].residual <= 1e-8, (m, sols[m].residual)
        # residuals of all exact methods are tiny, so the law has this one solution here:
        assert np.max(np.abs(sols[m].impulse - ref)) <= 1e-7, m
    # the run's own impulses (engine, warm-started prox) are the same solution
    assert np.max(np.abs(extra["reference_Lambda"] - ref)) <= 1e-7
    # De Saxcé fixed point with Clarabel: exact law, interior-point accuracy (closing note)
    assert sols["clarabel-desaxce"].residual <= 1e-6
    assert np.max(np.abs(sols["clarabel-desaxce"].impulse - ref)) <= 1e-6


@pytest.mark.parametrize("path", FIXTURES, ids=lambda f: f.stem)
def test_fixture_equals_the_closed_form_rebuild(path):
    """The engine's stored (G, c) equal the planar model rebuilt from the stored state."""
    prob, extra = _load(path)
    p = s1_params() if "_s1_" in path.name else s2_params()
    h = p.h
    traj = {"t": np.array([extra["t_A"], extra["t_A"] + h]),
            "q": np.array([extra["q_A"], extra["q_A"]]),
            "u": np.array([extra["u_A"], extra["u_A"]]),
            "lambda_n": np.zeros((1, 2)), "lambda_t": np.zeros((1, 2))}
    sp = step_problem(p, traj, 0)
    assert sp.active == tuple(extra["active_contacts"].tolist())
    np.testing.assert_allclose(prob.G, sp.G, atol=1e-10, rtol=1e-12)
    np.testing.assert_allclose(prob.c, sp.c, atol=1e-12)


def test_clarabel_convex_relaxation_differs_from_coulomb_in_sliding():
    """Anitescu's CCP (one conic program) returns ξ_N = μ|ξ_T| > 0 while sliding — an
    artificial separation velocity — and impulses that differ from Coulomb's by up to
    ~2× Λ_N here; on sticking steps it reproduces the Coulomb solution."""
    worst_dL, worst_sep = 0.0, 0.0
    for path in FIXTURES:
        prob, extra = _load(path)
        cat = str(extra["category"])
        exact = solve(prob, method="lemke").impulse
        ccp = solve(prob, method="clarabel", tol=1e-9)
        n = prob.mu.size
        xi = prob.G @ ccp.impulse + prob.c
        dL = np.max(np.abs(ccp.impulse - exact))
        if cat == "slide":
            slide = np.abs(xi[n:]) > 1e-6
            assert slide.any()
            np.testing.assert_allclose(xi[:n][slide], prob.mu[slide] * np.abs(xi[n:][slide]),
                                       rtol=1e-4, atol=1e-9)    # interior-point accuracy
            xi_exact = prob.G @ exact + prob.c
            assert np.max(np.abs(xi_exact[:n])) < 1e-8        # Coulomb: no separation
            assert ccp.status == "relaxed" and not ccp.success
            worst_dL = max(worst_dL, dL)
            worst_sep = max(worst_sep, float(np.max(xi[:n])))
        elif cat == "stick":
            assert dL <= 1e-8
    assert worst_dL > 1e-4          # measured: 7.0e-4 N·s (S1 step 5493, Λ_N ≈ 3.3e-4 N·s)
    assert worst_sep > 1e-3         # measured: 2.6e-3 m/s separating velocity


def test_prox_and_lemke_agree_on_1000_logged_steps(s1_run, s2_run):
    """≥ 1000 step problems rebuilt from the S1/S2 runs (every 50th step), both kernels."""
    from nsmb.studies.nonfixed_grasp.control import grasp_controller

    count = 0
    for run in (s1_run, s2_run):
        n = run.traj.lambda_n.shape[0]
        steps = [("", k) for k in range(0, n, 50)] + select_steps(run.s)
        ctrl = grasp_controller(run.p)
        for _, k in steps:
            sp = step_problem(run.p, run.traj, k, controller=ctrl)
            m = sp.c.size
            if m == 0:
                continue
            lam_p, xi = np.zeros(m), np.zeros(m)
            it, st = prox_planar(sp.G, sp.c, sp.mu, 0, lam_p, xi, 1e-12, 10_000)
            lam_l = np.zeros(m)
            pv, st2 = lemke_planar(sp.G, sp.c, sp.mu, 0, lam_l, xi, 200)
            assert st == 0 and st2 == 0
            assert np.max(np.abs(lam_p - lam_l)) <= 1e-7
            assert np.max(np.abs(lam_p - sp.Lambda)) <= 1e-7      # the run's impulses
            count += 1
    assert count >= 1000
