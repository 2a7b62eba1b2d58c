"""The truncated nonsmooth Newton solver for ``disk-pile`` steps (:mod:`benchmarks.solvers.tnnmg`):
on a frozen friction bound it is a monotone energy method that solves the convex Tresca problem
exactly in a few iterations, and on the saved hard steps it reaches the scene's tolerance with
the contact law checked by ``contact`` on the independently assembled dense problem and the
body velocities of ``contact``'s Lemke solution."""

from pathlib import Path

import numpy as np
import pytest

from benchmarks.solvers import tnnmg as T
from nsmb.studies.disk_pile.scene import DEFAULTS
from tests.sweep.step_checks import assert_solves_step_like_lemke, problem_from_step_data

FIXTURES = Path(__file__).resolve().parent / "fixtures"


def test_tresca_problem_solved_exactly_with_monotone_energy():
    """Bound frozen at mu * the warm start's lam_N: the box QP's natural-map residual on
    velocities rebuilt from scratch reaches round-off (2 corrections measured) and J never
    increases (sweeps and corrections are both descent steps)."""
    d = dict(np.load(FIXTURES / "disk_pile_hard_n100.npz"))
    nc = int(d["nc"])
    s = float(d["mu"]) * d["ln"]
    r = T.solve_tresca(d, s, inner_tol=1e-12)
    assert r["residual"] <= 1e-12
    assert r["iterations"] <= 10
    J = r["energy"]
    assert np.all(np.diff(J) <= 1e-12 * np.abs(J).max())
    lam = r["lam"]
    assert np.all(lam[:nc] >= 0.0) and np.all(np.abs(lam[nc:]) <= s + 1e-15)
    # independent certificate: dense G, c; stationarity on the box (natural map, rho = 1)
    prob = problem_from_step_data(d)
    xi = prob.G @ lam + prob.c
    res_n = np.abs(lam[:nc] - np.maximum(lam[:nc] - xi[:nc], 0.0))
    res_t = np.abs(lam[nc:] - np.clip(lam[nc:] - xi[nc:], -s, s))
    assert max(res_n.max(), res_t.max()) <= 1e-11


@pytest.mark.parametrize("name,max_corr", [("disk_pile_hard_n30.npz", 80),
                                           ("disk_pile_hard_n100.npz", 50)])
def test_tnnmg_solves_hard_steps_like_lemke(name, max_corr):
    """NSGS needs 20 398 / 61 027 sweeps on these steps; TNNMG 38 / 21 corrections
    (benchmarks/disk_pile_tnnmg.py). The bound is that measurement with room."""
    d = dict(np.load(FIXTURES / name))
    nc = int(d["nc"])
    tol = DEFAULTS["tol"]
    r = T.solve_step(d, tol=tol)
    assert r["status"] == T.CONVERGED, r
    assert r["corrections"] <= max_corr
    lam = r["lam"]
    assert np.all(lam[:nc] >= 0.0)
    # the iterate lies in the Tresca box of the last (Anderson-mixed) bound s, not exactly in
    # the cone: its excess over mu lam_N is part of the natural-map residual, so <= tol
    excess = np.abs(lam[nc:]) - float(d["mu"]) * lam[:nc]
    assert excess.max() <= r["residual"] * (1 + 1e-9)
    assert_solves_step_like_lemke(d, lam, r["residual"], r["u"][0], tol)


def test_max_outer_reached_is_reported():
    d = dict(np.load(FIXTURES / "disk_pile_hard_n100.npz"))
    r = T.solve_step(d, max_outer=2)
    assert r["status"] == T.MAX_ITER and r["residual"] > DEFAULTS["tol"]


@pytest.mark.parametrize("key,val", [("tol", 0.0), ("max_outer", 0), ("max_inner", 0),
                                     ("inner_tol", -1.0), ("max_resolves", 0),
                                     ("anderson", -1), ("reg", 0.0)])
def test_bad_parameters_raise(key, val):
    d = dict(np.load(FIXTURES / "disk_pile_hard_n30.npz"))
    with pytest.raises(ValueError, match=key):
        T.solve_step(d, **{key: val})
