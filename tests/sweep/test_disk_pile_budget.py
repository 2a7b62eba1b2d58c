"""``disk-pile`` in fixed-budget mode (``budget = K``): every step's recorded residual is the
natural-map residual of that step's problem, recomputed by ``contact`` on the independently
assembled dense ``G, c``; no step uses more than ``K`` sweeps; the flagged steps are exactly
those above ``tol``; a budget that never binds reproduces the converged mode bit for bit."""

import numpy as np
import pytest

from contact.kernels import natural_map_residual_planar
from nsmb.studies import run_scene
from nsmb.studies.disk_pile.scene import DEFAULTS, DiskPile
from nsmb.summary import run_summary
from tests.sweep.step_checks import contact_problem

TOL = DEFAULTS["tol"]


def test_recorded_residual_is_the_steps_natural_map_residual():
    """N = 30, K = 5, through the first impacts: per step, the residual the step records equals
    ``contact``'s residual of ``(G, c)`` (scipy-assembled from the contact normals) at the
    step's impulses, sweeps <= K, and status 1 exactly where that residual is above tol."""
    k = 5
    pile = DiskPile(dict(DEFAULTS, n=30, budget=k), 1e-3)
    for _ in range(600):  # free fall until the first layer is about to land
        pile.step(1)
        if pile._one["nc"][0] >= 4:
            break
    one = pile._one
    seen = {"reached": 0, "converged": 0}
    checked = 0
    for _ in range(150):
        prob, nc = contact_problem(pile)
        pile.step(1)
        assert one["nc"][0] == nc
        assert one["its"][0] <= k
        assert one["lemke"][0] == 0
        if nc == 0:
            continue
        lam = np.concatenate([pile.sw.ln[:nc], pile.sw.lt[:nc]])
        res = natural_map_residual_planar(prob.G, prob.c, prob.mu, 0, lam, np.zeros(2 * nc))
        np.testing.assert_allclose(one["res"][0], res, rtol=1e-9, atol=1e-13)
        assert one["st"][0] == (1 if res > TOL else 0)
        if res > TOL:
            assert one["its"][0] == k
            seen["reached"] += 1
        else:
            seen["converged"] += 1
        checked += 1
    assert checked >= 100
    assert seen["reached"] >= 10 and seen["converged"] >= 1, seen


def test_run_flags_exactly_the_steps_above_tol():
    traj = run_scene("disk-pile", {"n": 30, "budget": 10}, t_final=1.0)
    md = traj.metadata
    assert traj.n_steps == 1000
    assert md["mode"] == "fixed-budget" and md["budget"] == 10
    assert np.all(traj.iterations <= 10)
    assert md["lemke_steps"] == 0
    assert np.all(np.isfinite(traj.residual))
    above = int(np.count_nonzero(traj.residual > TOL))
    assert above > 0  # the budget binds while the pile lands
    assert traj.n_unconverged == above == md["unconverged_steps"] == md["budget_reached_steps"]
    assert np.all((traj.status == 1) == (traj.residual > TOL))
    assert np.all(traj.iterations[traj.status == 1] == 10)
    assert f"{1000 - above} of 1000 steps converged" in md["solver_note"]
    assert f"{above} budget reached" in md["solver_note"]
    text = run_summary("disk-pile", "OUT", traj, traj.stats(), [], None)
    assert md["solver_note"] in text and f"{above} FLAGGED" in text
    # the budget's inexact steps keep the pile in the box and the disks from sinking through
    assert md["inside"]
    assert md["max_penetration"] < 0.2 * DEFAULTS["r"]


def test_unbinding_budget_is_the_converged_mode_bit_for_bit():
    """N = 10 over 2 s needs at most 8686 sweeps and no Lemke fallback in the converged mode,
    so a budget of max_iter sweeps never binds and must give the same bits."""
    conv = run_scene("disk-pile", {"n": 10})
    bud = run_scene("disk-pile", {"n": 10, "budget": DEFAULTS["max_iter"]})
    assert conv.metadata["mode"] == "converged" and bud.metadata["mode"] == "fixed-budget"
    assert conv.metadata["lemke_steps"] == 0 and conv.n_unconverged == 0
    assert bud.metadata["budget_reached_steps"] == 0
    for key in ("q", "u", "residual", "iterations", "status", "n_active"):
        np.testing.assert_array_equal(getattr(conv, key), getattr(bud, key), err_msg=key)


def test_parameters_without_budget_run_the_converged_mode():
    p = {k: v for k, v in DEFAULTS.items() if k != "budget"}
    a, b = DiskPile(dict(p, n=30), 1e-3), DiskPile(dict(DEFAULTS, n=30), 1e-3)
    a.step(400, *_out(400))
    b.step(400, *_out(400))
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.u, b.u)


def _out(n):
    return ({"res": np.zeros(n), "its": np.zeros(n, np.int64), "st": np.zeros(n, np.int64),
             "nc": np.zeros(n, np.int64), "pen": np.zeros(n), "lemke": np.zeros(n, np.int64)},
            0)


@pytest.mark.parametrize("extra", [{"budget": -1}, {"budget": 2.5}, {"budget": "10"},
                                   {"budget": True}, {"budget": 3, "aa_mem": 10}])
def test_bad_budget_raises(extra):
    with pytest.raises(ValueError, match="budget"):
        DiskPile(dict(DEFAULTS, **extra), 1e-3)
