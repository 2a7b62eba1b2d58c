"""Projected (prox) Gauss–Seidel with r-factors.

The thesis's per-step solver terminates at an absolute tolerance of 1e-9 (§3.4.2). The
iteration is the proximal-point form of Signorini (D.15)–(D.17) and Coulomb (D.18)
applied row by row: bilateral rows as free Gauss–Seidel rows, then per contact

``Λ_N <- max(0, Λ_N - r_N ξ_N)``, ``Λ_T <- proj_{D(Λ_N)}(Λ_T - r_T ξ_T)``, and on the box
rows (joint friction) ``Λ_F <- clip(Λ_F - r_F ξ_F, -b, b)``,

``r_X = α / G_XX``.  It stops when ``||ΔΛ||_inf < tol`` and the natural-map residual is
``<= tol``.  The work is done by the numba kernels :func:`contact.kernels.prox_planar`
and :func:`contact.kernels.prox_spatial`; this module is the readable entry point.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contact.kernels import prox_planar_box, prox_spatial_box
from contact.problem import ContactProblem

__all__ = ["DEFAULT_MAX_SWEEPS", "STATUS", "prox_gauss_seidel"]

DEFAULT_MAX_SWEEPS = 10_000  # sweeps before the step is flagged unconverged
STATUS = {0: "converged", 1: "max_iter", 2: "diverged"}


def prox_gauss_seidel(
    problem: ContactProblem,
    tol: float = 1e-9,
    max_iter: int = DEFAULT_MAX_SWEEPS,
    warm_start: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], int, int]:
    """Solve ``problem`` by prox Gauss–Seidel.

    Parameters
    ----------
    problem : ContactProblem
        Planar or spatial problem.
    tol : float
        Absolute tolerance on ``||ΔΛ||_inf`` and on the natural-map residual.
    max_iter : int
        Sweep budget (restarts included).
    warm_start : array_like, optional
        Initial impulse (default zero: a cold start).

    Returns
    -------
    impulse, velocity : ndarray
        ``Λ`` and ``ξ = G Λ + c``.
    sweeps : int
        Sweeps performed.
    status : int
        Kernel status: 0 converged, 1 max_iter, 2 non-finite / diverged (see :data:`STATUS`).
    """
    lam = np.zeros(problem.size) if warm_start is None else np.array(warm_start, dtype=float)
    xi = np.empty(problem.size)
    kernel = prox_planar_box if problem.dim == 2 else prox_spatial_box
    it, st = kernel(
        problem.G, problem.c, problem.mu, problem.n_bilateral, problem.box_bound, lam, xi,
        float(tol), int(max_iter),
    )  # fmt: skip
    return lam, xi, int(it), int(st)
