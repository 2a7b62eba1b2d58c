"""Checks shared by the disk-pile step-solver tests (NSGS, ADMM, TNNMG) on saved step data
(``DiskPile.step_data()`` dumps, ``tests/sweep/fixtures``): the step's dense problem assembled
with scipy, independently of the engine's sparse kernels, the contact law on it, and the body
velocities against ``contact``'s Lemke."""

import numpy as np
import scipy.sparse as sp

import contact
from contact.kernels import natural_map_residual_planar


def problem_from_step_data(d):
    """Dense ``contact.ContactProblem`` of a :meth:`DiskPile.step_data` dict.

    Assembled with scipy from the contact normals: ``W^T`` rows ``W_N = (n, 0)``,
    ``W_T = (t, -r)`` with ``t = (-n_y, n_x)`` (sign -1 on the second disk's translation),
    ``G = W^T M^{-1} W``, ``c = W^T u_free + e [gamma_N^A; 0]``, in ``contact``'s ordering
    ``[normals..., tangents...]``.
    """
    nc = int(d["nc"])
    n = d["fx"].shape[0]
    rr = float(d["r"])
    rows, cols, vals = [], [], []
    for c in range(nc):
        a, b = int(d["ca"][c]), int(d["cb"][c])
        nx_, ny_ = float(d["nx"][c]), float(d["ny"][c])
        tx, ty = -ny_, nx_
        for body, sgn in ((a, 1.0), (b, -1.0)):
            if body < 0:
                continue
            rows += [c, c, nc + c, nc + c, nc + c]
            cols += [3 * body, 3 * body + 1, 3 * body, 3 * body + 1, 3 * body + 2]
            vals += [sgn * nx_, sgn * ny_, sgn * tx, sgn * ty, -rr]
    Wt = sp.csr_matrix((vals, (rows, cols)), shape=(2 * nc, 3 * n))
    minv = np.tile([1.0 / float(d["m"]), 1.0 / float(d["m"]), 1.0 / float(d["inertia"])], n)
    G = (Wt @ sp.diags(minv) @ Wt.T).toarray()
    ufree = np.empty(3 * n)
    ufree[0::3], ufree[1::3], ufree[2::3] = d["fx"], d["fy"], d["fw"]
    cvec = Wt @ ufree
    cvec[:nc] += float(d["e"]) * np.asarray(d["gpre"])
    return contact.ContactProblem.planar(G, cvec, np.full(nc, float(d["mu"])))


def contact_problem(pile):
    """The next step's problem of ``pile`` (a ``DiskPile``): ``(problem, nc)`` from its
    :meth:`step_data`."""
    d = pile.step_data()
    return problem_from_step_data(d), d["nc"]


def body_velocities(d, lam):
    """Body velocities ``u = u_free + M^-1 W lam``, contact by contact (``[x, y, ω]`` per disk),
    assembled independently of the scene's kernels."""
    nc, n = int(d["nc"]), d["fx"].shape[0]
    u = np.zeros(3 * n)
    u[0::3], u[1::3], u[2::3] = d["fx"], d["fy"], d["fw"]
    m, inertia, r = float(d["m"]), float(d["inertia"]), float(d["r"])
    for c in range(nc):
        nx_, ny_, pn, pt = float(d["nx"][c]), float(d["ny"][c]), lam[c], lam[nc + c]
        for body, sg in ((int(d["ca"][c]), 1.0), (int(d["cb"][c]), -1.0)):
            if body >= 0:
                u[3 * body] += sg * (nx_ * pn - ny_ * pt) / m
                u[3 * body + 1] += sg * (ny_ * pn + nx_ * pt) / m
                u[3 * body + 2] -= r * pt / inertia
    return u


def assert_solves_step_like_lemke(d, lam, residual, ux, tol, uy=None):
    """``lam = [Λ_N, Λ_T]`` solves the step: the natural-map residual recomputed by ``contact``
    on the dense problem is ``<= tol`` and equals the solver's ``residual``; the solver's
    ``ux`` (and ``uy``) are the velocities of ``lam``; and the rim speeds and translations agree
    with ``contact``'s Lemke solution to ``10 tol`` (the impulses need not: the pile is
    hyperstatic, G is rank deficient, the impulse set is not a point)."""
    nc, n = int(d["nc"]), d["fx"].shape[0]
    prob = problem_from_step_data(d)
    xi = np.zeros(2 * nc)
    dense_res = natural_map_residual_planar(prob.G, prob.c, prob.mu, 0, lam, xi)
    assert dense_res <= tol
    np.testing.assert_allclose(dense_res, residual, rtol=1e-9, atol=1e-15)
    u = body_velocities(d, lam)
    np.testing.assert_allclose(u[0::3], ux, atol=1e-12)
    if uy is not None:
        np.testing.assert_allclose(u[1::3], uy, atol=1e-12)
    lem = contact.solve(prob, method="lemke", tol=1e-9)
    assert lem.success, lem.message
    scale = np.tile([1.0, 1.0, float(d["r"])], n)
    np.testing.assert_allclose(scale * u, scale * body_velocities(d, lem.impulse), atol=10 * tol)
