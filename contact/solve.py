"""``solve(problem, method=...)``: the one public entry to the contact solvers.

Every method's answer is judged by the same natural-map residual of the full law
(:mod:`contact.residual`), computed here. By default (``tol_kind="relative"``) the method
runs on the problem normalised to O(1) data by powers of two (:mod:`contact.scaling`) and
``success`` is ``True`` only if the method finished normally **and** the scale-invariant
residual ``ρ_rel <= tol``, whatever the backend reported: the same problem scaled by any
factor gets the same verdict and the same impulse (bit for bit under powers of two).
``tol_kind="absolute"`` runs the method on the data as given and judges the absolute
natural-map residual (the engine's per-step criterion). A method that fails returns a
:class:`ContactSolution` with ``success=False``, its status and residuals; it does not
raise. Falling back to another method (e.g. Lemke after a prox ``max_iter``) is the
caller's decision (the engine's), not this function's.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contact.kernels import natural_map_residual_planar_box, natural_map_residual_spatial_box
from contact.lemke import STATUS as LEMKE_STATUS
from contact.lemke import default_max_pivots, lemke
from contact.problem import ContactProblem
from contact.prox import DEFAULT_MAX_SWEEPS, prox_gauss_seidel
from contact.prox import STATUS as PROX_STATUS
from contact.scaling import normalize, problem_scale, relative_from_normalized

__all__ = ["METHODS", "TOL_KINDS", "ContactSolution", "solve"]

METHODS = ("prox", "lemke", "osqp", "osqp-desaxce", "clarabel", "clarabel-desaxce")
"""Available methods. ``"clarabel"`` is Anitescu's relaxation (not Coulomb in sliding)."""

TOL_KINDS = ("relative", "absolute")
"""What ``tol`` bounds: the scale-invariant residual ``ρ_rel`` or the absolute ``ρ``."""


@dataclass(frozen=True)
class ContactSolution:
    """Result of :func:`solve`.

    Attributes
    ----------
    impulse : (m,) ndarray
        ``Λ = [Λ_B, Λ_N, Λ_T, Λ_F]`` (N·s; ``Λ_F`` the box rows, if any).
    velocity : (m,) ndarray
        ``ξ = G Λ + c``.
    success : bool
        Method finished normally and the residual named by ``tol_kind`` is ``<= tol``.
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
        Absolute natural-map residual ``ρ`` of the full law at ``impulse``, unit r-factors,
        in the problem's own units (``inf`` if not finite).
    wall_time : float
        Seconds spent in the method (residuals included).
    method : str
        The method used.
    relative_residual : float
        Scale-invariant residual ``ρ_rel`` (:func:`contact.scaling.relative_residual`):
        dimensionless, unchanged when ``G`` and ``c`` are scaled (``inf`` if not finite).
    tol_kind : str
        ``"relative"`` or ``"absolute"``: which residual ``success`` was decided on.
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
    relative_residual: float
    tol_kind: str


def _residual(problem: ContactProblem, lam: NDArray, xi: NDArray) -> float:
    kernel = (
        natural_map_residual_planar_box if problem.dim == 2 else natural_map_residual_spatial_box
    )
    return float(
        kernel(problem.G, problem.c, problem.mu, problem.n_bilateral, problem.box_bound, lam, xi)
    )


def _ccp_sliding(problem: ContactProblem, lam: NDArray, xi: NDArray, tol: float) -> bool:
    """Does a CCP answer show the relaxation's signature: a sliding contact (|ξ_T| > tol,
    μ > 0) with a separating normal velocity ξ_N > tol while Λ_N > 0?"""
    _, ln, _ = problem.split(lam)
    _, xn, xt = problem.split(xi)
    slide = np.linalg.norm(xt, axis=1) > tol
    return bool(np.any(slide & (problem.mu > 0) & (xn > tol) & (ln > tol)))


def _check_args(problem, method, tol, max_iter, warm_start, tol_kind, verbose):
    if not isinstance(problem, ContactProblem):
        raise ValueError(f"problem must be a ContactProblem; got {type(problem).__name__}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")
    if not (isinstance(tol, int | float) and np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive finite number; got {tol!r}")
    if tol_kind not in TOL_KINDS:
        raise ValueError(f"tol_kind must be one of {TOL_KINDS}; got {tol_kind!r}")
    if not isinstance(verbose, bool):
        raise ValueError(f"verbose must be a bool; got {verbose!r}")
    if max_iter is not None and (
        isinstance(max_iter, bool) or not isinstance(max_iter, int | np.integer) or max_iter < 1
    ):
        raise ValueError(f"max_iter must be a positive integer or None; got {max_iter!r}")
    if method in ("lemke", "osqp", "osqp-desaxce") and problem.dim != 2:
        raise ValueError(
            f"method {method!r} needs a planar problem (dim = 2); got dim = {problem.dim}"
        )
    if warm_start is None:
        return None
    w = np.array(warm_start, dtype=np.float64)
    if w.shape != (problem.size,):
        raise ValueError(f"warm_start must have shape ({problem.size},); got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError(f"warm_start must be finite; got {w}")
    return w


def _run(problem, method, tol, max_iter, w, verbose):
    """Run ``method`` on ``problem`` as given: ``(Λ, iterations, finished, status, msg)``."""
    if method == "prox":
        n = DEFAULT_MAX_SWEEPS if max_iter is None else int(max_iter)
        lam, _, it, code = prox_gauss_seidel(problem, tol, n, w)
        status = PROX_STATUS[code]
        return lam, it, code == 0, status, f"prox Gauss–Seidel: {status} after {it} sweeps"
    if method == "lemke":
        n = default_max_pivots(problem) if max_iter is None else int(max_iter)
        lam, _, it, code = lemke(problem, n)
        status = LEMKE_STATUS[code]
        return lam, it, code == 0, status, f"Lemke: {status} after {it} pivots"
    # the QP/SOCP routes load OSQP, Clarabel and scipy.sparse only when asked for (~0.25 s
    # of import that `nsmb --help` and every prox/Lemke run would otherwise pay)
    from contact import convex

    n = convex.DEFAULT_MAX_OUTER if max_iter is None else int(max_iter)
    if method == "osqp":
        r = convex.osqp_tresca(problem, tol, n, w, verbose=verbose)
    elif method == "osqp-desaxce":
        r = convex.osqp_desaxce(problem, tol, n, w, verbose=verbose)
    elif method == "clarabel":
        r = convex.clarabel_ccp(problem, verbose=verbose)
    else:
        r = convex.clarabel_desaxce(problem, tol, n, w, verbose=verbose)
    return np.array(r.impulse, dtype=float), r.iterations, r.backend_ok, r.status, r.message


def solve(
    problem: ContactProblem,
    method: str = "prox",
    tol: float = 1e-9,
    max_iter: int | None = None,
    warm_start: ArrayLike | None = None,
    *,
    tol_kind: str = "relative",
    verbose: bool = False,
) -> ContactSolution:
    """Solve one contact problem and judge the answer by its natural-map residual.

    Parameters
    ----------
    problem : ContactProblem
        The problem ``ξ = G Λ + c`` with Signorini–Coulomb, bilateral and box (joint
        friction) rows; every method handles the box rows (prox: projection on the
        interval; lemke: the LCP split of a box; osqp, clarabel: bounds).
    method : str
        ``"prox"`` (default; prox Gauss–Seidel; planar and spatial),
        ``"lemke"`` (complementary pivoting on the two-sided-tangent LCP; planar),
        ``"osqp"`` (QP, or the Tresca fixed point with friction, §7.1–7.2; planar),
        ``"osqp-desaxce"`` (De Saxcé fixed point with OSQP; planar),
        ``"clarabel"`` (Anitescu's CCP, one conic program — a relaxation: in sliding it
        gives ``ξ_N = μ|ξ_T|`` and is then reported ``success=False``; planar and spatial),
        ``"clarabel-desaxce"`` (De Saxcé fixed point with Clarabel; planar and spatial).
    tol : float
        Tolerance on the residual named by ``tol_kind``, and the method's own stopping
        tolerance (on the normalised problem when relative).
    max_iter : int, optional
        Sweeps (prox, default 10⁴), pivots (lemke, default ``max(100, 200 n_c)``) or
        outer fixed-point iterations (convex routes, default 200).
    warm_start : array_like, optional
        Initial impulse (prox, osqp, the De Saxcé routes); ignored by lemke and by the
        one-shot Clarabel CCP.
    tol_kind : {"relative", "absolute"}
        ``"relative"`` (default): solve the problem normalised by powers of two
        (:mod:`contact.scaling`) and require ``relative_residual <= tol``; the verdict and
        the impulse do not depend on the units of ``G`` and ``c``. ``"absolute"``: solve
        the data as given and require ``residual <= tol`` (thesis: 1e-9, §3.4.2), the
        criterion of the engine, whose tolerance is on its own problem's scale.
    verbose : bool
        Let OSQP and Clarabel print their progress (default: silent).

    Returns
    -------
    ContactSolution

    Raises
    ------
    ValueError
        Bad ``method``, ``tol``, ``tol_kind``, ``verbose``, ``max_iter`` or ``warm_start``
        (the problem validated itself on construction), or a planar-only method on a
        spatial problem.
    """
    w = _check_args(problem, method, tol, max_iter, warm_start, tol_kind, verbose)
    t0 = time.perf_counter()
    if problem.size == 0:  # no active contact this step: nothing to solve
        e = np.zeros(0)
        return ContactSolution(
            e, e.copy(), True, "solved", "empty problem", 0, 0.0, time.perf_counter() - t0,
            method, 0.0, tol_kind,
        )  # fmt: skip
    scale = problem_scale(problem)
    unit = normalize(problem, scale)  # exact: powers of two
    sigma = scale.impulse
    if tol_kind == "relative":
        lam_hat, it, finished, status, msg = _run(
            unit, method, tol, max_iter, None if w is None else w / sigma, verbose
        )
        lam = lam_hat * sigma
    else:
        lam, it, finished, status, msg = _run(problem, method, tol, max_iter, w, verbose)
        lam_hat = lam / sigma
    xi = np.empty(problem.size)
    res = _residual(problem, lam, xi)
    xi_hat = np.empty(problem.size)
    res_rel = relative_from_normalized(_residual(unit, lam_hat, xi_hat), unit.c, lam_hat)
    wall = time.perf_counter() - t0
    judged = res_rel if tol_kind == "relative" else res
    success = bool(finished and judged <= tol)
    if finished:
        if success:
            status = "solved"
        elif method == "clarabel" and (
            _ccp_sliding(unit, lam_hat, xi_hat, tol)
            if tol_kind == "relative"
            else _ccp_sliding(problem, lam, xi, tol)
        ):
            status = "relaxed"
            msg += "; Anitescu relaxation is not Coulomb in sliding (ξ_N = μ|ξ_T|)"
        else:
            status = "inaccurate"
    msg += f"; natural-map residual {res:.3e}, relative {res_rel:.3e} ({tol_kind} tol {tol:.1e})"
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
        relative_residual=res_rel,
        tol_kind=tol_kind,
    )
