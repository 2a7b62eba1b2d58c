"""The ADMM step solver for ``disk-pile`` steps (:mod:`benchmarks.solvers.admm`): its body-space
Woodbury solve is ``(G + a I)^-1``, and on the saved hard steps it reaches the scene's
tolerance with the contact law checked by ``contact`` on the independently assembled dense
problem and the same body velocities as ``contact``'s Lemke solution."""

from pathlib import Path

import numpy as np
import pytest

from benchmarks.solvers import admm as D
from nsmb.studies.disk_pile.scene import DEFAULTS
from tests.sweep.step_checks import assert_solves_step_like_lemke, problem_from_step_data

FIXTURES = Path(__file__).resolve().parent / "fixtures"


def test_body_space_solve_is_the_inverse_of_g_plus_a():
    d = dict(np.load(FIXTURES / "disk_pile_hard_n30.npz"))
    prob = problem_from_step_data(d)  # dense G, c assembled separately
    Wt, mdiag, cv = D.step_matrices(d)
    np.testing.assert_allclose((Wt @ np.diag(1 / mdiag) @ Wt.T.toarray()), prob.G,
                               atol=1e-13)
    np.testing.assert_allclose(cv, prob.c, atol=1e-13)
    a = 0.3
    arrs = D.BodySpaceFactor(Wt, mdiag).factor(a)
    rhs = np.random.default_rng(0).standard_normal(cv.size)
    b, w, o = (np.zeros(mdiag.size) for _ in range(3))
    D._w_mul(Wt.indptr.astype(np.int64), Wt.indices.astype(np.int64), Wt.data, rhs, b)
    D._lu_solve(*arrs, b, w, o)
    x = (rhs - Wt @ o) / a
    np.testing.assert_allclose((prob.G + a * np.eye(cv.size)) @ x, rhs, atol=1e-11)


@pytest.mark.parametrize("name,max_its", [("disk_pile_hard_n30.npz", 200),
                                          ("disk_pile_hard_n100.npz", 1500)])
def test_admm_solves_hard_steps_like_lemke(name, max_its):
    """Plain NSGS needs ~2e4 / 6e4 sweeps on these steps; ADMM 59 / 499 iterations
    (benchmarks/disk_pile_admm.py). The bound on iterations is that measurement with room."""
    d = dict(np.load(FIXTURES / name))
    nc = int(d["nc"])
    tol = DEFAULTS["tol"]
    r = D.solve_step(d, tol=tol, max_iter=5000)
    assert r["status"] == D.CONVERGED, r
    assert r["iterations"] <= max_its
    lam = r["lam"]
    assert np.all(lam[:nc] >= 0.0)
    assert np.all(np.abs(lam[nc:]) <= float(d["mu"]) * lam[:nc] + 1e-14)
    assert_solves_step_like_lemke(d, lam, r["residual"], r["u"][0], tol)


@pytest.mark.parametrize("key,val", [("tol", 0.0), ("max_iter", 0), ("mu_prox", 0.0),
                                     ("tau", 1.5)])
def test_bad_parameters_raise(key, val):
    d = dict(np.load(FIXTURES / "disk_pile_hard_n30.npz"))
    with pytest.raises(ValueError, match=key):
        D.solve_step(d, **{key: val})
