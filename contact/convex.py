"""Convex (QP / SOCP) routes to the contact problem: OSQP and Clarabel.

Coulomb's law is non-associated, so the exact problem is not one convex program
(its cone complementarity is not the optimality system of one). Three routes are implemented, all
on the dual (impulse) variables
``min ½ ΛᵀGΛ + cᵀΛ``:

``osqp_tresca`` (method ``"osqp"``)
    Frictionless / bilateral problems are one QP (``Λ_N >= 0``, ``Λ_T = 0``,
    ``Λ_B`` free). With friction: the Tresca fixed point (route 1), a sequence of
    box QPs ``Λ_N >= 0, |Λ_T| <= s_k`` with ``s_{k+1} = μ Λ_N^{k+1}``, re-solved warm with
    ``OSQP.update``. Fixed points are exact Coulomb solutions; convergence is not
    guaranteed for large ``μ``. Planar only.
``osqp_desaxce`` (method ``"osqp-desaxce"``)
    The De Saxcé fixed point (route 3): the Anitescu QP with ``c_N`` shifted by
    ``μ |ξ_T^k|``, iterated. Planar only (linear cone rows ``μΛ_N ± Λ_T >= 0``).
``clarabel_ccp`` (method ``"clarabel"``)
    Anitescu's cone complementarity relaxation (route 2), one conic program:
    ``Λ ∈ K`` with ``K = {|Λ_T| <= μ Λ_N}`` per contact: two linear rows in the planar
    case, ``SecondOrderConeT(3)`` on ``(μΛ_N, Λ_T1, Λ_T2)`` in the spatial case. Its KKT
    conditions are ``K ∋ Λ ⊥ ξ ∈ K*``, which in **sliding** give ``ξ_N = μ|ξ_T| > 0``
    instead of Signorini's ``ξ_N = 0``: an artificial separating normal velocity
    proportional to the slip speed. It coincides with Coulomb when the Coulomb solution
    has ``ξ_N >= μ|ξ_T|`` at every contact: frictionless and sticking contacts, and open
    ones that separate faster than ``μ`` times their slip speed. Because ``contact``
    measures the residual of the exact law, a CCP answer with sliding is reported
    ``success=False`` (status ``"relaxed"``).
``clarabel_desaxce`` (method ``"clarabel-desaxce"``)
    The De Saxcé fixed point on the CCP with Clarabel, planar and spatial.

Box rows (joint friction ``|Λ_F| <= b``, constant bounds) are bounds in every route: the
friction law of a box is associated, so they enter each QP / conic program exactly (OSQP:
``l = -b, u = b``; Clarabel: two nonnegative rows ``b ∓ Λ_F >= 0``, a zero row if ``b = 0``).

Backend gotchas handled here: OSQP and Clarabel
need sparse CSC ``P``/``A``; OSQP 1.x is called with ``raise_error=False`` and its
``status_val`` is checked before ``x`` is used (``x`` is garbage on failure); Clarabel
returns Python lists. Neither backend's status is taken as proof: the caller computes
the natural-map residual. Both are silent unless ``verbose=True``: OSQP 1.x prints
"Polishing not needed…" through Python's ``sys.stdout`` even with ``verbose=False``, so its
calls run with ``sys.stdout`` redirected to a discarded buffer.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from dataclasses import dataclass

import clarabel
import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from contact.problem import ContactProblem
from contact.residual import natural_map_residual

__all__ = [
    "ConvexResult",
    "DEFAULT_MAX_OUTER",
    "clarabel_ccp",
    "clarabel_desaxce",
    "osqp_desaxce",
    "osqp_tresca",
]

DEFAULT_MAX_OUTER = 200
_OSQP_EPS = 1e-10
_OSQP_MAX_ITER = 20_000
_CLARABEL_TOLS = (1e-12, 1e-10)
_OSQP_OK = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


@dataclass(frozen=True)
class ConvexResult:
    """Outcome of a convex route, before ``contact`` measures the residual.

    Attributes
    ----------
    impulse : ndarray
        ``Λ`` (NaN-filled when the backend failed before producing one).
    iterations : int
        Outer (fixed-point) iterations; 1 for a single convex program.
    inner_iterations : int
        Backend iterations summed over all solves.
    backend_ok : bool
        The backend reported success on every solve and the outer loop converged.
    status : str
        ``"converged"``, ``"max_iter"`` (outer loop) or ``"backend_failed"``.
    message : str
        Backend status strings and counts.
    """

    impulse: NDArray[np.float64]
    iterations: int
    inner_iterations: int
    backend_ok: bool
    status: str
    message: str


def _fixed_point_done(problem: ContactProblem, x, change: float, tol: float, k: int) -> bool:
    """Outer-loop stop: the exact law is met (residual <= tol), or the iterates stalled.

    A change below ``tol`` alone is not enough: the fixed points converge linearly, so
    the residual can sit well above the change; and with redundant contacts the iterates
    may keep moving inside a set of solutions. A stall (change < tol/100) ends the loop
    and the caller's residual reports the accuracy reached.
    """
    if k < 2:
        return False
    return change < 1e-2 * tol or natural_map_residual(problem, x) <= tol


def _require_planar(problem: ContactProblem, method: str) -> None:
    if problem.dim != 2:
        raise ValueError(
            f"method {method!r} needs a planar problem (dim = 2); got dim = {problem.dim}"
        )


def _P(problem: ContactProblem) -> sp.csc_matrix:
    return sp.triu(sp.csc_matrix(np.asarray(problem.G)), format="csc")


def _nan_result(problem, it, inner, message) -> ConvexResult:
    return ConvexResult(np.full(problem.size, np.nan), it, inner, False, "backend_failed", message)


# ---------------------------------------------------------------------------- OSQP
def _quiet(verbose: bool):
    """Context that discards what OSQP prints unless ``verbose``."""
    return contextlib.nullcontext() if verbose else contextlib.redirect_stdout(io.StringIO())


def _osqp(P, q, A, l, u, verbose: bool):
    prob = osqp.OSQP()
    prob.setup(
        P,
        q,
        A,
        l,
        u,
        verbose=verbose,
        eps_abs=_OSQP_EPS,
        eps_rel=_OSQP_EPS,
        polishing=True,
        max_iter=_OSQP_MAX_ITER,
    )
    return prob


def _fixed_point(
    problem: ContactProblem,
    tol: float,
    max_outer: int,
    warm_start: ArrayLike | None,
    solve_next: Callable[[NDArray, int], tuple[NDArray | None, int, str | None, str]],
    what: tuple[str, str, str],
) -> ConvexResult:
    """The outer loop of the fixed-point routes (routes 1 and 3), one for all.

    Parameters
    ----------
    problem, tol, max_outer, warm_start
        As in the public routes; ``Λ^0`` is ``warm_start`` (zero if absent).
    solve_next : callable
        ``solve_next(Λ^k, k) -> (Λ^{k+1} or None, backend iterations, failure, detail)``:
        builds convex program ``k`` from the current iterate and solves it. ``failure`` is
        ``None`` on success, else the message of a ``"backend_failed"`` result (whose
        impulse is ``Λ^{k+1}``, or NaN when it is ``None``); ``detail`` is appended to the
        converged message.
    what : (name, unit, backend)
        For the messages, e.g. ``("De Saxcé", "QP", "OSQP")``.

    The loop stops when the exact law is met or the iterates stall
    (:func:`_fixed_point_done`); a problem without friction needs one program.
    """
    name, unit, backend = what
    m = problem.size
    x = np.zeros(m) if warm_start is None else np.array(warm_start, dtype=float)
    frictionless = not np.any(problem.mu > 0)
    inner = 0
    change = np.inf
    for k in range(1, max_outer + 1):
        x_new, it, failure, detail = solve_next(x, k)
        inner += it
        if failure is not None:
            if x_new is None:
                return _nan_result(problem, k, inner, failure)
            return ConvexResult(x_new, k, inner, False, "backend_failed", failure)
        change = np.max(np.abs(x_new - x)) if m else 0.0
        x = x_new
        if frictionless:
            return ConvexResult(
                x,
                k,
                inner,
                True,
                "converged",
                f"one {unit} (no friction), {inner} {backend} iterations{detail}",
            )
        if _fixed_point_done(problem, x, change, tol, k):
            return ConvexResult(
                x,
                k,
                inner,
                True,
                "converged",
                f"{name} fixed point: {k} {unit}s, {inner} {backend} iterations{detail}",
            )
    return ConvexResult(
        x,
        max_outer,
        inner,
        False,
        "max_iter",
        f"{name} fixed point not converged in {max_outer} {unit}s (last change {change:.3e})",
    )


def _desaxce_q(problem: ContactProblem, x: NDArray) -> NDArray:
    """``c`` with ``c_N`` shifted by ``μ ||ξ_T||``, ``ξ = G Λ + c`` (route 3)."""
    c = np.asarray(problem.c)
    xi_t = (problem.G @ x + c)[problem.tangent_slice]
    q = c.copy()
    if problem.dim == 2:
        q[problem.normal_slice] += problem.mu * np.abs(xi_t)
    else:
        xi_t = xi_t.reshape(problem.n_contacts, problem.dim - 1)
        q[problem.normal_slice] += problem.mu * np.linalg.norm(xi_t, axis=1)
    return q


class _WarmOSQP:
    """One OSQP problem re-solved warm (``OSQP.update``) along a fixed-point sequence.

    ``solve(k, x, **data)``: program 1 is set up with ``data`` (and warm-started from
    ``x`` if the caller had a warm start); later ones update ``data`` and warm-start from
    ``x`` and the previous duals. Returns ``(x_new or None, iterations, failure, detail)``
    as :func:`_fixed_point` wants.
    """

    def __init__(self, P, A, l, u, q, warm: bool, verbose: bool = False):
        self._setup = dict(P=P, A=A, l=l, u=u, q=q)
        self._warm = warm
        self._verbose = verbose
        self._prob = None
        self._y = None

    def solve(self, k: int, x: NDArray, **data):
        with _quiet(self._verbose):
            return self._solve(k, x, **data)

    def _solve(self, k: int, x: NDArray, **data):
        if self._prob is None:
            s = {**self._setup, **data}
            self._prob = _osqp(s["P"], s["q"], s["A"], s["l"], s["u"], self._verbose)
            if self._warm:
                self._prob.warm_start(x=x)
        else:
            self._prob.update(**data)
            self._prob.warm_start(x=x, y=self._y)
        res = self._prob.solve(raise_error=False)
        it = int(res.info.iter)
        if res.info.status_val not in [int(v) for v in _OSQP_OK]:
            return None, it, f"OSQP status {res.info.status!r} on QP {k}", ""
        self._y = res.y
        return np.array(res.x, dtype=float), it, None, f", last status {res.info.status!r}"


def _osqp_tresca(
    problem: ContactProblem,
    tol: float = 1e-9,
    max_outer: int = DEFAULT_MAX_OUTER,
    warm_start: ArrayLike | None = None,
    verbose: bool = False,
) -> ConvexResult:
    """Frictionless QP or Tresca fixed point of box QPs (route 1) with OSQP.

    The friction bounds ``|Λ_T| <= μ Λ_N^k`` start from ``warm_start`` (zero if absent).
    """
    _require_planar(problem, "osqp")
    m = problem.size
    sn, st = problem.normal_slice, problem.tangent_slice
    l = np.full(m, -np.inf)
    u = np.full(m, np.inf)
    l[sn] = 0.0
    l[problem.box_slice], u[problem.box_slice] = -problem.box_bound, problem.box_bound
    qp = _WarmOSQP(
        _P(problem),
        sp.identity(m, format="csc"),
        l,
        u,
        np.asarray(problem.c),
        warm_start is not None,
        verbose,
    )

    def solve_next(x, k):
        s = problem.mu * np.maximum(x[sn], 0.0)
        l[st], u[st] = -s, s
        return qp.solve(k, x, l=l, u=u)

    return _fixed_point(problem, tol, max_outer, warm_start, solve_next, ("Tresca", "QP", "OSQP"))


def _cone_rows(problem: ContactProblem) -> sp.csc_matrix:
    """Rows ``[I; μ e_N - e_T; μ e_N + e_T]`` (planar) for ``>= 0`` constraints."""
    nb, nc, m = problem.n_bilateral, problem.n_contacts, problem.size
    rows, cols, vals = [], [], []
    for k in range(nc):
        n_i, t_i = nb + k, nb + nc + k
        for r, sgn in ((2 * k, -1.0), (2 * k + 1, 1.0)):
            rows += [r, r]
            cols += [n_i, t_i]
            vals += [problem.mu[k], sgn]
    C = sp.csc_matrix((vals, (rows, cols)), shape=(2 * nc, m))
    return sp.vstack([sp.identity(m, format="csc"), C], format="csc")


def _osqp_desaxce(
    problem: ContactProblem,
    tol: float = 1e-9,
    max_outer: int = DEFAULT_MAX_OUTER,
    warm_start: ArrayLike | None = None,
    verbose: bool = False,
) -> ConvexResult:
    """De Saxcé fixed point (route 3) of Anitescu QPs with OSQP (planar)."""
    _require_planar(problem, "osqp-desaxce")
    m, nc = problem.size, problem.n_contacts
    l = np.concatenate([np.full(m, -np.inf), np.zeros(2 * nc)])
    l[problem.normal_slice] = 0.0
    u = np.full(m + 2 * nc, np.inf)
    l[problem.box_slice], u[problem.box_slice] = -problem.box_bound, problem.box_bound
    qp = _WarmOSQP(
        _P(problem), _cone_rows(problem), l, u, None, warm_start is not None, verbose
    )

    def solve_next(x, k):
        x_new, it, failure, _ = qp.solve(k, x, q=_desaxce_q(problem, x))
        return x_new, it, failure, ""

    return _fixed_point(problem, tol, max_outer, warm_start, solve_next, ("De Saxcé", "QP", "OSQP"))


# ------------------------------------------------------------------------ Clarabel
def _clarabel_cones(problem: ContactProblem):
    """``A``, ``b`` and cones with ``A x + s = b``, ``s ∈ K`` encoding ``Λ ∈ K_μ``."""
    nb, nc, m, dim = problem.n_bilateral, problem.n_contacts, problem.size, problem.dim
    zero_rows, nonneg_rows, soc_blocks = [], [], []
    for k in range(nc):
        n_i = nb + k
        t_i = [nb + nc + (dim - 1) * k + j for j in range(dim - 1)]
        mu = float(problem.mu[k])
        if mu == 0.0:
            nonneg_rows.append({n_i: 1.0})
            zero_rows += [{t: 1.0} for t in t_i]
        elif dim == 2:
            nonneg_rows += [{n_i: mu, t_i[0]: -1.0}, {n_i: mu, t_i[0]: 1.0}]
        else:
            soc_blocks.append([{n_i: mu}, {t_i[0]: 1.0}, {t_i[1]: 1.0}])
    # box rows |Λ_F| <= b: b ∓ Λ_F >= 0 (their constants d), Λ_F = 0 when b = 0
    d_nonneg = [0.0] * len(nonneg_rows)
    m0 = m - problem.n_box
    for j, bj in enumerate(problem.box_bound.tolist()):
        if bj == 0.0:
            zero_rows.append({m0 + j: 1.0})
        else:
            nonneg_rows += [{m0 + j: -1.0}, {m0 + j: 1.0}]
            d_nonneg += [bj, bj]
    all_rows = zero_rows + nonneg_rows + [r for blk in soc_blocks for r in blk]
    b = np.zeros(len(all_rows))
    b[len(zero_rows) : len(zero_rows) + len(nonneg_rows)] = d_nonneg
    rows, cols, vals = [], [], []
    for r, d in enumerate(all_rows):
        for col, v in d.items():
            rows.append(r)
            cols.append(col)
            vals.append(-v)  # A = -C, b = d for C x + d >= 0 (s = C x + d)
    A = sp.csc_matrix((vals, (rows, cols)), shape=(len(all_rows), m))
    cones = []
    if zero_rows:
        cones.append(clarabel.ZeroConeT(len(zero_rows)))
    if nonneg_rows:
        cones.append(clarabel.NonnegativeConeT(len(nonneg_rows)))
    cones += [clarabel.SecondOrderConeT(3) for _ in soc_blocks]
    return A, b, cones


def _clarabel_solve(P, q, A, b, cones, verbose: bool = False):
    """One Clarabel solve at tolerance 1e-12; if that stalls (``InsufficientProgress``,
    ``NumericalError``: it happens on ~1 % of random problems), once more at 1e-10."""
    iters = 0
    for tol in _CLARABEL_TOLS:
        st = clarabel.DefaultSettings()
        st.verbose = verbose
        st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = tol
        st.presolve_enable = False  # keep every row, so the cone layout stays ours
        sol = clarabel.DefaultSolver(P, q, A, b, cones, st).solve()
        iters += int(sol.iterations)
        ok = sol.status in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)
        if ok:
            break
    status = str(sol.status) + ("" if tol == _CLARABEL_TOLS[0] else f" at tol {tol:.0e}")
    return np.asarray(sol.x, dtype=float), ok, iters, status


def _clarabel_ccp(
    problem: ContactProblem, tol=None, max_outer=None, warm_start=None, verbose: bool = False
) -> ConvexResult:
    """Anitescu's convex relaxation (route 2) as one Clarabel conic program.

    Differs from Coulomb in sliding: the solution has ``ξ_N = μ|ξ_T|`` (see module
    docstring); the caller's residual flags it.
    """
    A, b, cones = _clarabel_cones(problem)
    if problem.size == 0:
        return ConvexResult(np.zeros(0), 1, 0, True, "converged", "empty problem")
    x, ok, it, status = _clarabel_solve(
        _P(problem), np.asarray(problem.c), A, b, cones, verbose
    )
    if not ok:
        return ConvexResult(x, 1, it, False, "backend_failed", f"Clarabel status {status}")
    return ConvexResult(
        x, 1, it, True, "converged", f"Anitescu CCP, Clarabel status {status}, {it} iterations"
    )


def _clarabel_desaxce(
    problem: ContactProblem,
    tol: float = 1e-9,
    max_outer: int = DEFAULT_MAX_OUTER,
    warm_start: ArrayLike | None = None,
    verbose: bool = False,
) -> ConvexResult:
    """De Saxcé fixed point (route 3) of Anitescu CCPs with Clarabel.

    ``c_N`` is shifted by ``μ ||ξ_T^k||`` with ``ξ^k = G Λ^k + c``, starting from
    ``warm_start`` (zero if absent); fixed points satisfy the exact Coulomb law.
    """
    A, b, cones = _clarabel_cones(problem)
    P = _P(problem)

    def solve_next(x, k):
        x_new, ok, it, status = _clarabel_solve(P, _desaxce_q(problem, x), A, b, cones, verbose)
        return x_new, it, None if ok else f"Clarabel status {status} on CCP {k}", ""

    return _fixed_point(
        problem, tol, max_outer, warm_start, solve_next, ("De Saxcé", "CCP", "Clarabel")
    )


# ------------------------------------------------------------------ scaled entries
def _impulse_scale(problem: ContactProblem) -> float:
    """``σ = max|c| / max G_ii``: the size of an impulse that changes ξ by ``max|c|``.

    The routes solve ``(G, c/σ)`` for ``Λ/σ`` (the cone constraints are homogeneous, so the
    set of solutions scales exactly, and so does the natural-map residual). Per-step
    impulses are small (N·s over a 4e-5 s step); without the scaling the backends'
    absolute tolerances, meant for O(1) data, leave ξ_N of closed contacts at ~1e-9.
    """
    c_max = float(np.max(np.abs(problem.c))) if problem.size else 0.0
    g_max = float(np.max(np.diag(problem.G))) if problem.size else 0.0
    if c_max > 0.0 and g_max > 0.0 and np.isfinite(c_max / g_max):
        return c_max / g_max
    return 1.0


def _scaled(route, problem, tol, max_outer, warm_start, verbose=False) -> ConvexResult:
    sigma = _impulse_scale(problem)
    box = problem.box_bound
    ps = ContactProblem._trusted(
        problem.G, problem.c / sigma, problem.mu, problem.n_bilateral, problem.dim,
        box_bound=box / sigma if box.size else box,
    )  # fmt: skip
    w = None if warm_start is None else np.asarray(warm_start, dtype=float) / sigma
    r = route(ps, tol / sigma, max_outer, w, verbose)
    return ConvexResult(
        r.impulse * sigma,
        r.iterations,
        r.inner_iterations,
        r.backend_ok,
        r.status,
        r.message + f" (impulse scale {sigma:.3g})",
    )


def osqp_tresca(
    problem, tol=1e-9, max_outer=DEFAULT_MAX_OUTER, warm_start=None, *, verbose=False
) -> ConvexResult:
    """Frictionless QP or Tresca fixed point of box QPs (route 1), OSQP.

    The friction bounds start from ``μ Λ_N`` of ``warm_start`` (zero if absent); the loop
    stops when the natural-map residual is ``<= tol`` or the iterates stall. Planar only.
    OSQP prints its progress only with ``verbose=True``.
    """
    _require_planar(problem, "osqp")
    return _scaled(_osqp_tresca, problem, tol, max_outer, warm_start, verbose)


def osqp_desaxce(
    problem, tol=1e-9, max_outer=DEFAULT_MAX_OUTER, warm_start=None, *, verbose=False
) -> ConvexResult:
    """De Saxcé fixed point (route 3) of Anitescu QPs with OSQP (planar); OSQP
    prints its progress only with ``verbose=True``."""
    _require_planar(problem, "osqp-desaxce")
    return _scaled(_osqp_desaxce, problem, tol, max_outer, warm_start, verbose)


def clarabel_ccp(problem: ContactProblem, *, verbose: bool = False) -> ConvexResult:
    """Anitescu's convex relaxation (route 2) as one Clarabel conic program.

    Differs from Coulomb in sliding: the solution has ``ξ_N = μ|ξ_T|`` (see module
    docstring); the caller's residual flags it. Clarabel prints only with ``verbose=True``.
    """
    return _scaled(_clarabel_ccp, problem, 1.0, 1, None, verbose)


def clarabel_desaxce(
    problem, tol=1e-9, max_outer=DEFAULT_MAX_OUTER, warm_start=None, *, verbose=False
) -> ConvexResult:
    """De Saxcé fixed point (route 3) of Anitescu CCPs with Clarabel.

    ``c_N`` is shifted by ``μ ||ξ_T^k||`` with ``ξ^k = G Λ^k + c``, starting from
    ``warm_start`` (zero if absent); fixed points satisfy the exact Coulomb law. Clarabel
    prints only with ``verbose=True``.
    """
    return _scaled(_clarabel_desaxce, problem, tol, max_outer, warm_start, verbose)
