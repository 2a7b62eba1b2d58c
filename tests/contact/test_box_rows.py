"""Box rows (joint Coulomb friction, thesis §2.8) in the contact problem and every solver.

A box row ``j`` (the last ``n_box`` unknowns) obeys the relay law ``-Λ_F ∈ b Sign(ξ_F)``:
``|Λ_F| <= b``, ``ξ_F = 0`` while ``|Λ_F| < b``, ``Λ_F = -b sign(ξ_F)`` when ``ξ_F != 0``.
The solutions are checked against a brute-force enumeration of the modes of every row (an
implementation independent of the solvers), the methods against one another, the bounds and
the complementarity row by row, and two limits that need no solver at all: ``b = 0`` is the
problem without the row, ``b`` larger than any impulse the row can take is a bilateral row.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from contact import ContactProblem, natural_map_residual, residual_parts, solve
from contact.kernels import (
    natural_map_residual_planar,
    natural_map_residual_planar_box,
    prox_planar,
    prox_planar_box,
)

PLANAR_EXACT = ("prox", "lemke", "osqp", "osqp-desaxce", "clarabel-desaxce")


def _random(rng, n_c, n_b, n_x, dim=2, mu_max=0.5, extra=(1, 4)):
    """``G = Wᵀ M⁻¹ W`` (full rank), ``c = Wᵀ v`` with ``n_x`` box rows placed last."""
    m = n_b + dim * n_c + n_x
    n_dof = m + int(rng.integers(*extra))
    W = rng.normal(size=(n_dof, m))
    G = W.T @ np.diag(rng.uniform(0.2, 5.0, n_dof)) @ W
    G = 0.5 * (G + G.T)
    c = W.T @ rng.normal(size=n_dof)
    mu = rng.uniform(0.0, mu_max, n_c)
    # bounds of the order of the impulses a row would take unbounded (|c| / G_ii), so that
    # random problems mix sticking and slipping box rows
    d = np.diag(G)[m - n_x :]
    box = rng.uniform(0.0, 1.5, n_x) * np.abs(c[m - n_x :]) / d
    return G, c, mu, box


def _enumerate(G, c, mu, n_b, box, feas_tol=1e-10):
    """All isolated solutions of a small planar problem with box rows, by its modes.

    Contacts: open, stick, slide ±; box rows: stick (``ξ_F = 0``), slip with ``ξ_F > 0``
    (``Λ_F = -b``) or ``ξ_F < 0`` (``Λ_F = +b``). Each mode is a square linear system whose
    solution is kept if it meets the mode's inequalities.
    """
    m = G.shape[0]
    n_x = box.shape[0]
    nc = (m - n_b - n_x) // 2
    eye = np.eye(m)
    sols = []
    for modes in itertools.product(range(4), repeat=nc):
        for bmodes in itertools.product(range(3), repeat=n_x):
            rows, rhs = [G[i] for i in range(n_b)], [-c[i] for i in range(n_b)]
            for k, mode in enumerate(modes):
                n, t = n_b + k, n_b + nc + k
                if mode == 0:
                    rows += [eye[n], eye[t]]
                    rhs += [0.0, 0.0]
                elif mode == 1:
                    rows += [G[n], G[t]]
                    rhs += [-c[n], -c[t]]
                else:
                    s = 1.0 if mode == 2 else -1.0
                    rows += [G[n], eye[t] + s * mu[k] * eye[n]]
                    rhs += [-c[n], 0.0]
            for j, mode in enumerate(bmodes):
                f = m - n_x + j
                if mode == 0:
                    rows.append(G[f])
                    rhs.append(-c[f])
                else:
                    rows.append(eye[f])
                    rhs.append(-box[j] if mode == 1 else box[j])
            A = np.array(rows)
            if np.linalg.matrix_rank(A) < m:
                continue
            lam = np.linalg.solve(A, np.array(rhs))
            xi = G @ lam + c
            ok = True
            for k, mode in enumerate(modes):
                n, t = n_b + k, n_b + nc + k
                if mode == 0:
                    ok &= xi[n] >= -feas_tol
                elif mode == 1:
                    ok &= lam[n] >= -feas_tol and abs(lam[t]) <= mu[k] * lam[n] + feas_tol
                else:
                    s = 1.0 if mode == 2 else -1.0
                    ok &= lam[n] >= -feas_tol and s * xi[t] >= -feas_tol
            for j, mode in enumerate(bmodes):
                f = m - n_x + j
                if mode == 0:
                    ok &= abs(lam[f]) <= box[j] + feas_tol
                else:
                    ok &= (1.0 if mode == 1 else -1.0) * xi[f] >= -feas_tol
            if ok and not any(np.max(np.abs(lam - q)) < 1e-7 for q in sols):
                sols.append(lam)
    return sols


def _check_relay(p: ContactProblem, lam, xi, tol):
    """The relay law row by row: the bound, stick ⇒ ξ_F = 0, slip ⇒ Λ_F = -b sign(ξ_F)."""
    lf, xf, b = lam[p.box_slice], xi[p.box_slice], p.box_bound
    assert np.all(np.abs(lf) <= b + tol), (lf, b)
    inside = np.abs(lf) < b - tol
    assert np.all(np.abs(xf[inside]) <= tol), (xf, lf, b)
    moving = np.abs(xf) > tol
    np.testing.assert_allclose(lf[moving], -b[moving] * np.sign(xf[moving]), atol=tol)
    # power of the friction impulse never positive: Λ_F ξ_F = -b |ξ_F| <= 0
    assert np.all(lf * xf <= tol * (1.0 + np.abs(xf)))


# -- the hand-solvable one-row problem --------------------------------------------------
@pytest.mark.parametrize("method", [*PLANAR_EXACT, "clarabel"])
@pytest.mark.parametrize("c0", [0.5, -0.5, 3.0, -3.0, 2.0])
def test_one_row_relay_law_by_hand(method, c0):
    """ξ = g Λ + c0, |Λ| <= b with g = 2, b = 1: sticking needs Λ = -c0/g, admissible when
    |c0| <= g b = 2 (ξ = 0); otherwise the row slips, Λ = -b sign(c0), ξ = c0 - g b sign(c0).
    ``c0 = 2`` is the border case (Λ = -b, ξ = 0)."""
    g, b = 2.0, 1.0
    p = ContactProblem.planar([[g]], [c0], np.zeros(0), box_bound=[b])
    s = solve(p, method)
    if c0 == 2.0 and method.startswith("clarabel"):
        # the border case is degenerate (Λ = -b and ξ = 0 at once): an interior-point
        # method gets there only to ~sqrt(eps) (measured 8e-7), and contact's residual
        # check must then refuse it rather than report a success
        if not s.success:
            assert s.status == "inaccurate" and s.relative_residual > 1e-9
            return
    assert s.success, s.message
    if abs(c0) <= g * b:
        lam, xi = -c0 / g, 0.0
    else:
        lam, xi = -b * np.sign(c0), c0 - g * b * np.sign(c0)
    # tolerance: the solvers' relative tolerance 1e-9 on data of size |c0| <= 3
    np.testing.assert_allclose(s.impulse, [lam], atol=1e-8)
    np.testing.assert_allclose(s.velocity, [xi], atol=1e-8)
    _check_relay(p, s.impulse, s.velocity, 1e-8)


@pytest.mark.parametrize("method", [*PLANAR_EXACT, "clarabel"])
def test_zero_bound_row_takes_no_impulse(method):
    p = ContactProblem.planar([[2.0]], [0.7], np.zeros(0), box_bound=[0.0])
    s = solve(p, method)
    assert s.success, s.message
    assert abs(s.impulse[0]) <= 1e-12
    np.testing.assert_allclose(s.velocity, [0.7], atol=1e-12)


# -- random problems: enumeration, agreement, complementarity -------------------------
def test_random_planar_problems_all_methods_agree_with_the_enumeration():
    rng = np.random.default_rng(208)
    n_unique = 0
    for trial in range(60):
        n_c, n_b, n_x = int(rng.integers(0, 3)), trial % 2, int(rng.integers(1, 4))
        G, c, mu, box = _random(rng, n_c, n_b, n_x)
        sols = _enumerate(G, c, mu, n_b, box)
        if len(sols) != 1:
            continue
        n_unique += 1
        p = ContactProblem.planar(G, c, mu, n_bilateral=n_b, box_bound=box)
        scale = float(np.max(np.abs(c)) / np.max(np.diag(G)))  # the impulse scale (N·s)
        for method in PLANAR_EXACT:
            s = solve(p, method)
            assert s.success, (trial, method, s.message)
            # unique solution, residual <= 1e-9 relative: the impulse to 1e-7 of its scale
            np.testing.assert_allclose(
                s.impulse, sols[0], atol=1e-7 * scale, err_msg=f"{trial} {method}"
            )
            assert natural_map_residual(p, s.impulse) <= 1e-8 * np.max(np.abs(c))
            _check_relay(p, s.impulse, s.velocity, 1e-7 * max(scale, np.max(np.abs(c))))
    assert n_unique >= 40, n_unique


def test_random_problems_mix_stick_and_slip():
    """The random family is not degenerate: both regimes of the relay law occur."""
    rng = np.random.default_rng(209)
    stick = slip = 0
    for _ in range(30):
        G, c, mu, box = _random(rng, 1, 0, 3)
        p = ContactProblem.planar(G, c, mu, box_bound=box)
        s = solve(p, "lemke")
        assert s.success, s.message
        lf, b = s.impulse[p.box_slice], p.box_bound
        stick += int(np.sum(np.abs(lf) < b * (1 - 1e-6)))
        slip += int(np.sum(np.abs(lf) >= b * (1 - 1e-6)))
    assert stick >= 10 and slip >= 10, (stick, slip)


def test_random_spatial_problems_prox_and_clarabel_desaxce_agree():
    """Prox converges on every problem. The De Saxcé fixed point of Clarabel's conic
    programs stops at relative residuals up to ~1e-7 on a third of these (as often as on
    the same problems without the box rows: the interior-point accuracy near a mode
    border); its answer then agrees with prox's to 1e-6 of the impulse scale, and to 1e-8
    when it meets 1e-9."""
    rng = np.random.default_rng(210)
    solved = 0
    for trial in range(20):
        n_c, n_b, n_x = int(rng.integers(1, 4)), trial % 2, int(rng.integers(1, 4))
        G, c, mu, box = _random(rng, n_c, n_b, n_x, dim=3, mu_max=0.3)
        p = ContactProblem.spatial(G, c, mu, n_bilateral=n_b, box_bound=box)
        a, b = solve(p, "prox"), solve(p, "clarabel-desaxce")
        assert a.success, (trial, a.message)
        scale = float(np.max(np.abs(c)) / np.max(np.diag(G)))
        _check_relay(p, a.impulse, a.velocity, 1e-7 * max(scale, np.max(np.abs(c))))
        # G positive definite and μ <= 0.3: one solution; the error of an answer is of the
        # order of its relative residual (times the impulse scale)
        assert b.relative_residual <= 1e-7, (trial, b.message)
        atol = (1e-8 if b.success else 1e-6) * scale  # residual x a condition of ~10
        np.testing.assert_allclose(a.impulse, b.impulse, atol=atol, err_msg=str(trial))
        solved += b.success
    assert solved >= 10, solved


# -- limits that need no solver ---------------------------------------------------------
def test_zero_bound_is_the_problem_without_the_row():
    rng = np.random.default_rng(211)
    for _ in range(10):
        G, c, mu, _ = _random(rng, 2, 1, 1)
        p = ContactProblem.planar(G, c, mu, n_bilateral=1, box_bound=[0.0])
        q = ContactProblem.planar(G[:-1, :-1], c[:-1], mu, n_bilateral=1)
        for method in ("prox", "lemke"):
            s, r = solve(p, method), solve(q, method)
            assert s.success and r.success
            assert s.impulse[-1] == 0.0
            np.testing.assert_allclose(
                s.impulse[:-1], r.impulse, atol=1e-9 * np.abs(r.impulse).max()
            )


def test_unreachable_bound_is_a_bilateral_row():
    """A bound above any impulse the row takes: the row sticks, ξ_F = 0, as a bilateral row
    (the same problem with the row moved to the front as an equality)."""
    rng = np.random.default_rng(212)
    for _ in range(10):
        G, c, mu, _ = _random(rng, 2, 0, 1)
        perm = np.r_[G.shape[0] - 1, np.arange(G.shape[0] - 1)]
        q = ContactProblem.planar(G[np.ix_(perm, perm)], c[perm], mu, n_bilateral=1)
        r = solve(q, "lemke")
        assert r.success
        big = 10.0 * abs(r.impulse[0]) + 1.0
        p = ContactProblem.planar(G, c, mu, box_bound=[big])
        for method in PLANAR_EXACT:
            s = solve(p, method)
            assert s.success, (method, s.message)
            np.testing.assert_allclose(
                s.impulse[perm], r.impulse, atol=1e-7 * np.abs(r.impulse).max(), err_msg=method
            )


# -- data: validation, persistence, residual, unchanged plain problems -----------------
def test_validation_names_the_field():
    G, c = np.eye(3), np.zeros(3)
    with pytest.raises(ValueError, match=r"box_bound must be >= 0; box_bound\[0\] = -1"):
        ContactProblem.planar(G, c, np.zeros(1), box_bound=[-1.0])
    with pytest.raises(ValueError, match="box_bound must be finite"):
        ContactProblem.planar(G, c, np.zeros(1), box_bound=[np.inf])
    with pytest.raises(ValueError, match="box_bound has 4 entries"):
        ContactProblem.planar(G, c, np.zeros(0), box_bound=np.ones(4))
    with pytest.raises(ValueError, match="not a multiple of dim"):
        ContactProblem.planar(G, c, np.zeros(1), box_bound=np.ones(2))
    p = ContactProblem.planar(G, c, 0.3, box_bound=[0.5])  # scalar mu: one contact + 1 row
    assert (p.n_contacts, p.n_box, p.box_slice) == (1, 1, slice(2, 3))


def test_save_load_round_trip_and_plain_files_unchanged(tmp_path):
    rng = np.random.default_rng(213)
    G, c, mu, box = _random(rng, 2, 1, 2)
    p = ContactProblem.planar(G, c, mu, n_bilateral=1, box_bound=box, label="jf")
    q = ContactProblem.load(p.save(tmp_path / "p"))
    assert q == p and np.array_equal(q.box_bound, box)
    assert q != ContactProblem.planar(G, c, mu, n_bilateral=1, box_bound=box * 2, label="jf")
    plain = ContactProblem.planar(G[:-2, :-2], c[:-2], mu, n_bilateral=1)
    path = plain.save(tmp_path / "plain")
    with np.load(path) as data:
        assert sorted(data.files) == ["G", "c", "header", "mu"]
    assert ContactProblem.load(path).n_box == 0


def test_numpy_and_compiled_residuals_agree():
    rng = np.random.default_rng(214)
    G, c, mu, box = _random(rng, 2, 1, 3)
    p = ContactProblem.planar(G, c, mu, n_bilateral=1, box_bound=box)
    lam = rng.normal(size=p.size)
    xi = np.empty(p.size)
    r_c = natural_map_residual_planar_box(G, c, mu, 1, p.box_bound, lam, xi)
    parts = residual_parts(p, lam)
    assert parts.box.shape == (3,)
    assert r_c == pytest.approx(parts.total, rel=1e-12)
    np.testing.assert_allclose(xi, G @ lam + c, rtol=1e-12, atol=1e-12)


def test_plain_kernels_are_the_box_kernels_without_rows():
    """A problem without box rows gives the same bits through both entry points."""
    rng = np.random.default_rng(215)
    G, c, mu, _ = _random(rng, 3, 1, 0)
    box = np.zeros(0)
    la, lb = np.zeros(G.shape[0]), np.zeros(G.shape[0])
    xa, xb = np.empty_like(la), np.empty_like(lb)
    ra = prox_planar(G, c, mu, 1, la, xa, 1e-12, 10_000)
    rb = prox_planar_box(G, c, mu, 1, box, lb, xb, 1e-12, 10_000)
    assert ra == rb and np.array_equal(la, lb) and np.array_equal(xa, xb)
    assert natural_map_residual_planar(G, c, mu, 1, la, xa) == natural_map_residual_planar_box(
        G, c, mu, 1, box, lb, xb
    )


def test_scaling_leaves_the_answer_invariant():
    """Units: (G, c, b) -> (G, s c, s b) scales the impulse by s (the relay law is
    positively homogeneous); the relative residual and the verdict do not change."""
    rng = np.random.default_rng(216)
    G, c, mu, box = _random(rng, 2, 0, 2)
    p = ContactProblem.planar(G, c, mu, box_bound=box)
    q = ContactProblem.planar(G, 8.0 * c, mu, box_bound=8.0 * box)
    a, b = solve(p, "prox"), solve(q, "prox")
    assert a.success and b.success
    assert np.array_equal(8.0 * a.impulse, b.impulse)  # powers of two: bit for bit
