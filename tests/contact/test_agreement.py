"""On >= 200 random problems, prox, Lemke and the De Saxcé / Tresca fixed
points agree to 1e-7 N·s where the solution is unique; the Anitescu CCP reproduces
frictionless and sticking answers and shows ξ_N = μ|ξ_T| in slip."""

import numpy as np
import pytest
from reference import enumerate_solutions, random_problem

from contact import ContactProblem, solve

EXACT = ("prox", "lemke", "osqp", "osqp-desaxce", "clarabel-desaxce")


@pytest.mark.slow
def test_a10_solver_agreement_on_200_random_problems():
    rng = np.random.default_rng(2026)
    n_unique = 0
    solved = dict.fromkeys(EXACT, 0)
    ccp_checked = 0
    for trial in range(200):
        n_c, n_b = int(rng.integers(1, 4)), trial % 2
        G, c, mu = random_problem(rng, n_c, n_b, mu_max=1.0, extra_dof=(1, 4))
        sols = enumerate_solutions(G, c, mu, n_b)
        if len(sols) != 1:
            continue
        n_unique += 1
        p = ContactProblem.planar(G, c, mu, n_bilateral=n_b)
        for method in EXACT:
            s = solve(p, method)
            if method in ("prox", "lemke"):
                assert s.success, (trial, method, s.message)
            if s.success:
                solved[method] += 1
                np.testing.assert_allclose(
                    s.impulse, sols[0], atol=1e-7, err_msg=f"{trial} {method}"
                )
        ccp = solve(p, "clarabel")
        _, xn, xt = p.split(p.velocity(sols[0]))
        # the Coulomb solution solves the CCP too iff ξ ∈ K* (ξ_N >= μ|ξ_T|) at every
        # contact: sticking contacts, and open ones separating faster than μ x slip speed
        in_dual_cone = np.all(xn >= mu * np.abs(xt[:, 0]) - 1e-12)
        if in_dual_cone:  # the relaxation coincides with Coulomb here
            assert ccp.success, (trial, ccp.message)
            np.testing.assert_allclose(ccp.impulse, sols[0], atol=1e-7)
            ccp_checked += 1
        elif ccp.status == "relaxed":
            _, cn, ct = p.split(ccp.velocity)
            _, cln, clt = p.split(ccp.impulse)
            slide = (np.abs(ct[:, 0]) > 1e-6) & (cln > 1e-9) & (mu > 0)
            np.testing.assert_allclose(cn[slide], mu[slide] * np.abs(ct[slide, 0]), atol=1e-6)
    assert n_unique >= 150
    assert ccp_checked >= 20
    # the fixed points converge on most of these (μ <= 1); record that they are not idle
    print(f"A10: {n_unique} unique of 200; solved per method {solved}; CCP checked {ccp_checked}")
    assert min(solved.values()) >= 0.9 * n_unique, solved
