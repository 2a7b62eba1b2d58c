"""Lemke's complementary pivoting for the planar Signorini–Coulomb problem.

The friction impulse is split ``Λ_T = β⁺ - β⁻`` (two-sided tangent augmentation) and a
slack ``σ`` (≈ sliding speed) is added, giving the LCP ``w = A z + b >= 0, z >= 0,
zᵀw = 0`` in ``z = [Λ_N; β⁺; β⁻; σ]`` with

``A = [[G_NN, G_NT, -G_NT, 0], [G_TN, G_TT, -G_TT, I], [-G_TN, -G_TT, G_TT, I],
[diag(μ), -I, -I, 0]]``, ``b = [c_N; c_T; -c_T; 0]``.

``A`` is copositive (``zᵀAz = Λᵀ G Λ + σᵀ μ Λ_N >= 0``) but not a P-matrix; for positive
(semi)definite ``G`` Lemke's method with a lexicographic ratio test finds a solution
when one is reachable, and otherwise ends on a ray, which is reported (never hidden).
Bilateral rows (the mixed problem) are eliminated first by a Schur complement with
the pseudo-inverse of ``G_BB``; frictionless contacts (``μ = 0``) keep only their normal
row (``Λ_T = 0``, their ``β``, ``σ`` rows dropped). A box row (joint friction,
``|Λ_F| <= b``) is the standard LCP split of a box: ``Λ_F = β⁺ - β⁻`` with the rows
``ξ_F + σ >= 0 ⊥ β⁺``, ``-ξ_F + σ >= 0 ⊥ β⁻``, ``b - β⁺ - β⁻ >= 0 ⊥ σ`` (the tangent rows
with ``μ Λ_N`` replaced by the constant ``b``; ``b = 0`` gives ``Λ_F = 0``). The pivoting
runs in
:func:`contact.kernels.lemke_planar`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contact.kernels import _lemke_core, lemke_planar_box
from contact.problem import ContactProblem

__all__ = ["STATUS", "default_max_pivots", "lcp_matrices", "lemke", "solve_lcp"]

STATUS = {0: "solved", 1: "ray", 2: "max_pivots", 3: "numerical"}


def default_max_pivots(problem: ContactProblem) -> int:
    """Pivot budget: ``max(100, 200 n_c + 150 n_box)`` (50 per row of the full LCP of size
    ``4 n_c + 3 n_box``)."""
    return max(100, 50 * (4 * problem.n_contacts + 3 * problem.n_box))


def lcp_matrices(problem: ContactProblem) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The full LCP ``(A, b)`` above (all ``4 n_c`` rows) for a planar problem
    without bilateral rows; :func:`lemke` solves the same LCP, minus the rows of
    frictionless contacts."""
    if problem.dim != 2 or problem.n_bilateral or problem.n_box:
        raise ValueError(
            "problem must be planar without bilateral or box rows for lcp_matrices"
        )
    n = problem.n_contacts
    G, c = problem.G, problem.c
    Gnn, Gnt = G[:n, :n], G[:n, n:]
    Gtn, Gtt = G[n:, :n], G[n:, n:]
    eye, zero = np.eye(n), np.zeros((n, n))
    A = np.block(
        [
            [Gnn, Gnt, -Gnt, zero],
            [Gtn, Gtt, -Gtt, eye],
            [-Gtn, -Gtt, Gtt, eye],
            [np.diag(problem.mu), -eye, -eye, zero],
        ]
    )
    b = np.concatenate([c[:n], c[n:], -c[n:], np.zeros(n)])
    return A, b


def solve_lcp(
    M: ArrayLike, q: ArrayLike, max_pivots: int | None = None
) -> tuple[NDArray[np.float64], int, int]:
    """Solve the LCP ``w = M z + q >= 0, z >= 0, zᵀw = 0`` by Lemke's method.

    Returns ``(z, pivots, status)`` with the status codes of :data:`STATUS`.
    """
    M = np.ascontiguousarray(M, dtype=np.float64)
    q = np.ascontiguousarray(q, dtype=np.float64)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or q.shape != (M.shape[0],):
        raise ValueError(f"M must be square and q match it; got M {M.shape}, q {q.shape}")
    z = np.empty(q.shape[0])
    budget = max(100, 50 * q.shape[0]) if max_pivots is None else int(max_pivots)
    piv, st = _lemke_core(M, q, z, budget)
    return z, int(piv), int(st)


def lemke(
    problem: ContactProblem, max_pivots: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], int, int]:
    """Solve a planar problem (with or without bilateral and box rows) by Lemke's method.

    Returns
    -------
    impulse, velocity : ndarray
        ``Λ`` and ``ξ = G Λ + c``.
    pivots : int
        Pivots performed.
    status : int
        0 solved, 1 ray termination, 2 max pivots, 3 numerical failure.

    Raises
    ------
    ValueError
        If the problem is spatial (``dim = 3``): the two-sided augmentation is planar.
    """
    if problem.dim != 2:
        raise ValueError(
            f"method 'lemke' needs a planar problem (dim = 2); got dim = {problem.dim}"
        )
    lam = np.zeros(problem.size)
    xi = np.empty(problem.size)
    budget = default_max_pivots(problem) if max_pivots is None else int(max_pivots)
    piv, st = lemke_planar_box(
        problem.G, problem.c, problem.mu, problem.n_bilateral, problem.box_bound, lam, xi, budget
    )
    return lam, xi, int(piv), int(st)
