"""``solve(problem, method=...)``: the one public entry to the contact solvers.

Every method's answer is judged by the same natural-map residual of the full law
(:mod:`contact.residual`), computed here: ``success`` is ``True`` only if the method
finished normally **and** ``residual <= tol``, whatever the backend reported. A method
that fails returns a :class:`ContactSolution` with ``success=False``, its status and
residual; it does not raise. Falling back to another method (e.g. Lemke after a prox
``max_iter``) is the caller's decision (the engine's), not this function's.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contact import convex
from contact.kernels import natural_map_residual_planar, natural_map_residual_spatial
from contact.lemke import STATUS as LEMKE_STATUS
from contact.lemke import default_max_pivots, lemke
from contact.problem import ContactProblem
from contact.prox import DEFAULT_MAX_SWEEPS, prox_gauss_seidel
from contact.prox import STATUS as PROX_STATUS

__all__ = ["METHODS", "ContactSolution", "solve"]

METHODS = ("prox", "lemke", "osqp", "osqp-desaxce", "clarabel", "clarabel-desaxce")
"""Available methods. ``"clarabel"`` is Anitescu's relaxation (not Coulomb in sliding)."""


@dataclass(frozen=True)
class ContactSolution:
    """Result of :func:`solve`.

    Attributes
    ----------
    impulse : (m,) ndarray
        ``Λ = [Λ_B, Λ_N, Λ_T]`` (N·s).
    velocity : (m,) ndarray
        ``ξ = G Λ + c``.
    success : bool
        Method finished normally and ``residual <= tol``.
    status : str
        ``"solved"``; or why not: ``"max_iter"``, ``"diverged"``, ``"ray"``,
        ``"max_pivots"``, ``"numerical"``, ``"backend_failed"``, ``"relaxed"`` (Anitescu
        CCP solved but not a Coulomb solution), ``"inaccurate"`` (method claimed
        convergence, residual above ``tol``).
    message : str
        Human-readable detail, including the backend's own status.
    iterations : int
        Sweeps (prox), pivots (lemke), or outer fixed-point iterations (convex routes).
    residual : float
        Natural-map residual of the full law at ``impulse`` (``inf`` if not finite).
    wall_time : float
        Seconds spent in the method (residual included).
    method : str
        The method used.
    """

    impulse: NDArray[np.float64]
    velocity: NDArray[np.float64]
    success: bool
    status: str
    message: str
    iterations: int
    residual: float
    wall_time: float
    method: str


def _residual(problem: ContactProblem, lam: NDArray, xi: NDArray) -> float:
    kernel = natural_map_residual_planar if problem.dim == 2 else natural_map_residual_spatial
    return float(kernel(problem.G, problem.c, problem.mu, problem.n_bilateral, lam, xi))


def _ccp_sliding(problem: ContactProblem, lam: NDArray, xi: NDArray, tol: float) -> bool:
    """Does a CCP answer show the relaxation's signature: a sliding contact (|ξ_T| > tol,
    μ > 0) with a separating normal velocity ξ_N > tol while Λ_N > 0?"""
    _, ln, _ = problem.split(lam)
    _, xn, xt = problem.split(xi)
    slide = np.linalg.norm(xt, axis=1) > tol
    return bool(np.any(slide & (problem.mu > 0) & (xn > tol) & (ln > tol)))


def _check_args(problem, method, tol, max_iter, warm_start):
    if not isinstance(problem, ContactProblem):
        raise ValueError(f"problem must be a ContactProblem; got {type(problem).__name__}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")
    if not (isinstance(tol, int | float) and np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive finite number; got {tol!r}")
    if max_iter is not None and (
        isinstance(max_iter, bool) or not isinstance(max_iter, int | np.integer) or max_iter < 1
    ):
        raise ValueError(f"max_iter must be a positive integer or None; got {max_iter!r}")
    if warm_start is None:
        return None
    w = np.array(warm_start, dtype=np.float64)
    if w.shape != (problem.size,):
        raise ValueError(f"warm_start must have shape ({problem.size},); got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError(f"warm_start must be finite; got {w}")
    return w


def solve(
    problem: ContactProblem,
    method: str = "prox",
    tol: float = 1e-9,
    max_iter: int | None = None,
    warm_start: ArrayLike | None = None,
) -> ContactSolution:
    """Solve one contact problem and judge the answer by its natural-map residual.

    Parameters
    ----------
    problem : ContactProblem
        The problem ``ξ = G Λ + c`` with Signorini–Coulomb and bilateral rows.
    method : str
        ``"prox"`` (default; prox Gauss–Seidel, spec §5.3; planar and spatial),
        ``"lemke"`` (complementary pivoting on the LCP of spec §6; planar),
        ``"osqp"`` (QP, or the Tresca fixed point with friction, §7.1–7.2; planar),
        ``"osqp-desaxce"`` (De Saxcé fixed point with OSQP; planar),
        ``"clarabel"`` (Anitescu's CCP, one conic program — a relaxation: in sliding it
        gives ``ξ_N = μ|ξ_T|`` and is then reported ``success=False``; planar and spatial),
        ``"clarabel-desaxce"`` (De Saxcé fixed point with Clarabel; planar and spatial).
    tol : float
        Absolute tolerance (thesis: 1e-9, §3.4.2) on the residual, and the method's own
        stopping tolerance.
    max_iter : int, optional
        Sweeps (prox, default 10⁴), pivots (lemke, default ``max(100, 200 n_c)``) or
        outer fixed-point iterations (convex routes, default 200).
    warm_start : array_like, optional
        Initial impulse (prox, osqp, the De Saxcé routes); ignored by lemke and by the
        one-shot Clarabel CCP.

    Returns
    -------
    ContactSolution

    Raises
    ------
    ValueError
        Bad ``method``, ``tol``, ``max_iter`` or ``warm_start`` (the problem validated
        itself on construction), or a planar-only method on a spatial problem.
    """
    w = _check_args(problem, method, tol, max_iter, warm_start)
    if method in ("lemke", "osqp", "osqp-desaxce") and problem.dim != 2:
        raise ValueError(
            f"method {method!r} needs a planar problem (dim = 2); got dim = {problem.dim}"
        )
    t0 = time.perf_counter()
    if problem.size == 0:  # no active contact this step: nothing to solve
        e = np.zeros(0)
        return ContactSolution(
            e, e.copy(), True, "solved", "empty problem", 0, 0.0, time.perf_counter() - t0, method
        )
    if method == "prox":
        n = DEFAULT_MAX_SWEEPS if max_iter is None else int(max_iter)
        lam, xi, it, code = prox_gauss_seidel(problem, tol, n, w)
        finished = code == 0
        status = PROX_STATUS[code]
        msg = f"prox Gauss–Seidel: {status} after {it} sweeps"
    elif method == "lemke":
        n = default_max_pivots(problem) if max_iter is None else int(max_iter)
        lam, xi, it, code = lemke(problem, n)
        finished = code == 0
        status = LEMKE_STATUS[code]
        msg = f"Lemke: {status} after {it} pivots"
    else:
        n = convex.DEFAULT_MAX_OUTER if max_iter is None else int(max_iter)
        if method == "osqp":
            r = convex.osqp_tresca(problem, tol, n, w)
        elif method == "osqp-desaxce":
            r = convex.osqp_desaxce(problem, tol, n, w)
        elif method == "clarabel":
            r = convex.clarabel_ccp(problem)
        else:
            r = convex.clarabel_desaxce(problem, tol, n, w)
        lam = np.array(r.impulse, dtype=float)
        xi = np.empty(problem.size)
        it, finished, status, msg = r.iterations, r.backend_ok, r.status, r.message
    res = _residual(problem, lam, xi)
    wall = time.perf_counter() - t0
    success = bool(finished and res <= tol)
    if finished:
        if success:
            status = "solved"
        elif method == "clarabel" and _ccp_sliding(problem, lam, xi, tol):
            status = "relaxed"
            msg += "; Anitescu relaxation is not Coulomb in sliding (ξ_N = μ|ξ_T|)"
        else:
            status = "inaccurate"
    msg += f"; natural-map residual {res:.3e} (tol {tol:.1e})"
    return ContactSolution(
        impulse=lam,
        velocity=xi,
        success=success,
        status=status,
        message=msg,
        iterations=int(it),
        residual=res,
        wall_time=wall,
        method=method,
    )
