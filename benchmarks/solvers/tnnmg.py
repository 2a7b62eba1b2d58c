"""Truncated nonsmooth Newton (TNNMG-type) solver for one ``disk-pile`` step (a measurement).

The step's Coulomb problem (``xi = G lam + c``, ``G = W^T M^-1 W``, thesis (D.16)–(D.17)) is
solved as a fixed point of Tresca problems (friction bound ``s = mu lam_N`` frozen, Anderson
mixing of ``s`` over the last ``anderson`` outer iterations). Each Tresca problem is the convex
minimisation of ``J(lam) = 1/2 lam^T G lam + c^T lam`` over ``lam_N >= 0``, ``|lam_T| <= s``,
solved by the Truncated Nonsmooth Newton Multigrid iteration of Gräser & Kornhuber (2009) and
Gräser & Sander (2019, "Truncated nonsmooth Newton multigrid methods for block-separable
minimization problems") with an exact linear correction in place of the multigrid cycle:

1. one nonlinear Gauss–Seidel sweep, the Tresca twin of the scene's NSGS sweep
   (:func:`tresca_sweep`: exact local minimisation, bound ``s`` instead of ``mu lam_N``);
2. truncation: components at a bound (``lam_N = 0``, ``|lam_T| = s``) are frozen;
3. correction on the free set ``F``: ``(G_FF + a I) d = -xi_F`` (``a`` = ``reg``, tiny),
   solved in body space through the quasi-definite KKT matrix
   ``[[M, -W_F], [-W_F^T, -a I]]`` (SuperLU), so ``G`` is never formed;
4. exact line search on ``J`` along ``d``, cut at the first bound; a blocked step truncates the
   blocking components and the correction is recomputed (at most ``max_resolves`` linear
   solves per correction: a primal active-set step — plain clipping of ``d`` destroys the
   near-null directions of ``G`` along which the hard steps move).

J decreases monotonically inside a Tresca solve; the stop is the scene's own natural-map
residual (``rho = 1``) of the Coulomb law on velocities rebuilt from scratch
(:func:`~nsmb.engine.sparse.residual`), ``<= tol``. The result lies in the Tresca box
of the last mixed bound ``s``, so ``|lam_T|`` may exceed ``mu lam_N`` by at most that
residual (it is one of its terms), unlike NSGS's iterates, which are in the cone.

Why this is not the scene's solver: the iteration counts are nearly flat in N (tens of
corrections where NSGS needs 10^3–10^5 sweeps), but each correction costs sparse
factorisations (``benchmarks/disk_pile_tnnmg.py`` measures it, ``docs/sweeps.md`` records
the figures).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from numba import njit

from benchmarks.solvers import admm as D
from nsmb.engine import sparse as K
from nsmb.studies.disk_pile.scene import body_data

CONVERGED, MAX_ITER, NONFINITE = 0, 1, 2


@njit(cache=True)
def tresca_sweep(nc, ca, cb, nx, ny, gpre, ln, lt, s, ux, uy, uw, bd, e):
    """One bottom-up Gauss–Seidel sweep on the Tresca problem (bound ``s[c]`` per contact):
    :func:`nsmb.engine.sparse.sweep` with ``omega = 1`` and ``s`` in place of
    ``mu lam_N`` (``bd``: the per-disk ``1/m, 1/I, r/I, r``)."""
    for c in range(nc):
        gn, gt = K._rel_vel(c, ca, cb, nx, ny, ux, uy, uw, bd)
        a, b = ca[c], cb[c]
        gnn = bd[a, 0]
        gtt = bd[a, 0] + bd[a, 3] * bd[a, 2]
        if b >= 0:
            gnn += bd[b, 0]
            gtt += bd[b, 0] + bd[b, 3] * bd[b, 2]
        inn, itt = 1.0 / gnn, 1.0 / gtt
        newn = ln[c] - inn * (gn + e * gpre[c])
        if newn < 0.0:
            newn = 0.0
        newt = lt[c] - itt * gt
        if newt > s[c]:
            newt = s[c]
        elif newt < -s[c]:
            newt = -s[c]
        dn = newn - ln[c]
        dt = newt - lt[c]
        if dn != 0.0 or dt != 0.0:
            K._apply(c, dn, dt, ca, cb, nx, ny, ux, uy, uw, bd)
            ln[c] = newn
            lt[c] = newt


@njit(cache=True)
def contact_velocity(nc, ca, cb, nx, ny, gpre, ux, uy, uw, bd, e, xi):
    """``xi = [gamma_N + e gamma_N^A ..., gamma_T ...]`` (``= G lam + c``) from the velocities."""
    for c in range(nc):
        gn, gt = K._rel_vel(c, ca, cb, nx, ny, ux, uy, uw, bd)
        xi[c] = gn + e * gpre[c]
        xi[nc + c] = gt


@njit(cache=True)
def tresca_residual(nc, ln, lt, xi, s):
    """Natural-map residual (``rho = 1``) of the Tresca problem with bounds ``s``."""
    res = 0.0
    for c in range(nc):
        v = ln[c] - xi[c]
        if v < 0.0:
            v = 0.0
        res = max(res, abs(ln[c] - v))
        v = min(max(lt[c] - xi[nc + c], -s[c]), s[c])
        res = max(res, abs(lt[c] - v))
    return res


class _Step:
    """A step's arrays, its sparse ``W`` (3N x 2nc) and work arrays."""

    def __init__(self, d: dict[str, Any]) -> None:
        self.d = d
        self.nc = int(d["nc"])
        Wt, self.mdiag, self.c = D.step_matrices(d)
        self.W = Wt.T.tocsc()
        self.minv = 1.0 / self.mdiag
        self.r, self.e, self.mu = float(d["r"]), float(d["e"]), float(d["mu"])
        self.bd = body_data(d)
        self.geo = (self.nc, d["ca"], d["cb"], d["nx"], d["ny"], d["gpre"])
        self.u = (d["fx"].copy(), d["fy"].copy(), d["fw"].copy())
        self.xi = np.zeros(2 * self.nc)
        self.solves = 0
        self.solve_s = 0.0

    def refresh(self, ln: np.ndarray, lt: np.ndarray) -> None:
        """Velocities from scratch and ``xi`` at ``(ln, lt)``."""
        d = self.d
        K.rebuild_velocity(self.nc, d["ca"], d["cb"], d["nx"], d["ny"], ln, lt, d["fx"],
                           d["fy"], d["fw"], *self.u, self.bd)
        contact_velocity(*self.geo, *self.u, self.bd, self.e, self.xi)

    def energy(self, ln: np.ndarray, lt: np.ndarray) -> float:
        """``J = 1/2 lam^T G lam + c^T lam`` (``G lam = xi - c`` at the refreshed ``xi``)."""
        lam = np.concatenate([ln, lt])
        return float(0.5 * lam @ (self.xi - self.c) + self.c @ lam)

    def coulomb_residual(self, ln: np.ndarray, lt: np.ndarray) -> float:
        return K.residual(*self.geo, ln, lt, *self.u, self.bd, self.mu, self.e)

    def newton(self, F: np.ndarray, reg: float) -> np.ndarray:
        """``d_F = -(G_FF + reg I)^-1 xi_F`` through the body-space KKT matrix."""
        t0 = time.perf_counter()
        WF = self.W[:, F]
        A = sp.bmat([[sp.diags(self.mdiag), -WF], [-WF.T, -reg * sp.eye(F.size)]],
                    format="csc")
        b = np.concatenate([np.zeros(self.mdiag.size), self.xi[F]])
        x = spl.splu(A).solve(b)
        self.solves += 1
        self.solve_s += time.perf_counter() - t0
        return x[self.mdiag.size:]


def _correction(st: _Step, ln: np.ndarray, lt: np.ndarray, s: np.ndarray, reg: float,
                max_resolves: int) -> None:
    """Truncated Newton correction with exact line search and active-set re-solves."""
    nc = st.nc
    free = np.concatenate([ln > 0.0, (s > 0.0) & (np.abs(lt) < s)])
    lo = np.concatenate([np.zeros(nc), -s])
    hi = np.concatenate([np.full(nc, np.inf), s])
    for _ in range(max_resolves):
        F = np.flatnonzero(free)
        if F.size == 0:
            return
        v = np.zeros(2 * nc)
        v[F] = st.newton(F, reg)
        g = st.xi @ v                       # dJ/dalpha at 0
        if not g < 0.0:
            return
        Wv = st.W @ v
        q = Wv @ (st.minv * Wv)             # v^T G v
        lam = np.concatenate([ln, lt])
        with np.errstate(divide="ignore", invalid="ignore"):
            am = np.where(v < 0.0, (lo - lam) / v, np.where(v > 0.0, (hi - lam) / v, np.inf))
        amax = am.min()
        astar = -g / q if q > 0.0 else np.inf
        alpha = min(astar, amax)
        if not np.isfinite(alpha):
            return
        lam = np.clip(lam + alpha * v, lo, hi)
        ln[:] = lam[:nc]
        lt[:] = lam[nc:]
        st.refresh(ln, lt)
        if astar <= amax:
            return
        free &= ~(am <= amax * (1.0 + 1e-12))   # the blocking components, now at bounds


def _tresca_tnnmg(st: _Step, ln: np.ndarray, lt: np.ndarray, s: np.ndarray, tol: float,
                  inner_tol: float, max_inner: int, reg: float, max_resolves: int,
                  energy: list[float] | None = None) -> tuple[int, int, float]:
    """TNNMG iterations on the Tresca problem with bounds ``s`` (in place). Stops when its
    residual is ``<= inner_tol`` or the Coulomb residual ``<= tol``; returns
    ``(iterations, corrections, Tresca residual)``; appends ``J`` to ``energy`` if given."""
    its = corr = 0
    tr = np.inf
    for _ in range(max_inner):
        tresca_sweep(*st.geo, ln, lt, s, *st.u, st.bd, st.e)
        its += 1
        st.refresh(ln, lt)
        if energy is not None:
            energy.append(st.energy(ln, lt))
        tr = tresca_residual(st.nc, ln, lt, st.xi, s)
        if tr <= inner_tol or st.coulomb_residual(ln, lt) <= tol:
            break
        _correction(st, ln, lt, s, reg, max_resolves)
        corr += 1
        if energy is not None:
            energy.append(st.energy(ln, lt))
    return its, corr, tr


def solve_tresca(d: dict[str, Any], s: np.ndarray, *, lam0: np.ndarray | None = None,
                 inner_tol: float = 1e-12, max_inner: int = 50, reg: float = 1e-10,
                 max_resolves: int = 20) -> dict[str, Any]:
    """TNNMG on one Tresca problem (bounds ``s`` per contact) of a step: ``lam``,
    ``residual`` (Tresca natural map), ``iterations``, ``corrections``, ``solves`` and
    ``energy`` (``J`` after every sweep and every correction: non-increasing)."""
    st = _Step(d)
    nc = st.nc
    lam = np.concatenate([d["ln"][:nc], d["lt"][:nc]]) if lam0 is None else np.array(lam0)
    ln, lt = lam[:nc].copy(), lam[nc:].copy()
    st.refresh(ln, lt)
    energy = [st.energy(ln, lt)]
    its, corr, tr = _tresca_tnnmg(st, ln, lt, np.asarray(s, float), 0.0, inner_tol, max_inner,
                                  reg, max_resolves, energy)
    return {"lam": np.concatenate([ln, lt]), "residual": float(tr), "iterations": its,
            "corrections": corr, "solves": st.solves, "energy": np.array(energy)}


def solve_step(d: dict[str, Any], *, lam0: np.ndarray | None = None, tol: float = 1e-6,
               max_outer: int = 150, max_inner: int = 30, inner_tol: float = 1e-10,
               max_resolves: int = 20, anderson: int = 5, reg: float = 1e-10) -> dict[str, Any]:
    """Solve one step's problem (a :meth:`DiskPile.step_data` dict) by the module's method.

    Starts from ``lam0`` (``[lam_N..., lam_T...]``; default the dict's warm start). Returns
    ``lam``, ``status`` (0 converged, 1 ``max_outer`` reached, 2 non-finite), ``residual``
    (the scene's Coulomb natural-map residual on rebuilt velocities), ``u`` (``(ux, uy, uw)``),
    ``outer`` (Tresca problems), ``iterations`` (TNNMG iterations = sweeps), ``corrections``,
    ``solves`` (sparse factorisations), ``solve_s`` and ``wall_s``.
    """
    for key, val, ok in (("tol", tol, tol > 0.0), ("max_outer", max_outer, max_outer >= 1),
                         ("max_inner", max_inner, max_inner >= 1),
                         ("inner_tol", inner_tol, inner_tol > 0.0),
                         ("max_resolves", max_resolves, max_resolves >= 1),
                         ("anderson", anderson, anderson >= 0), ("reg", reg, reg > 0.0)):
        if not ok:
            raise ValueError(f"{key} must be positive (anderson >= 0), got {val!r}")
    t0 = time.perf_counter()
    st = _Step(d)
    nc, mu = st.nc, st.mu
    if lam0 is None:
        lam0 = np.concatenate([d["ln"][:nc], d["lt"][:nc]])
    lam0 = np.asarray(lam0, dtype=float)
    if lam0.shape != (2 * nc,):
        raise ValueError(f"lam0 must have shape ({2 * nc},), got {lam0.shape!r}")
    ln, lt = lam0[:nc].copy(), lam0[nc:].copy()
    st.refresh(ln, lt)
    res = st.coulomb_residual(ln, lt) if nc else 0.0
    outer = its = corr = 0
    s = mu * ln
    hist_s: list[np.ndarray] = []
    hist_f: list[np.ndarray] = []
    while res > tol and outer < max_outer and np.isfinite(res):
        if outer > 0:                       # s <- mu lam_N, Anderson-mixed
            f = mu * ln - s
            hist_s.append(s.copy())
            hist_f.append(f)
            hist_s, hist_f = hist_s[-(anderson + 1):], hist_f[-(anderson + 1):]
            if anderson and len(hist_s) > 1:
                dF = np.diff(np.array(hist_f), axis=0).T
                dS = np.diff(np.array(hist_s), axis=0).T
                gam = np.linalg.lstsq(dF, f, rcond=None)[0]
                s = np.maximum(s + f - (dS + dF) @ gam, 0.0)
            else:
                s = s + f
        outer += 1
        k, c, _ = _tresca_tnnmg(st, ln, lt, s, tol, inner_tol, max_inner, reg, max_resolves)
        its += k
        corr += c
        res = st.coulomb_residual(ln, lt)
    st.refresh(ln, lt)
    res = st.coulomb_residual(ln, lt) if nc else 0.0
    status = CONVERGED if res <= tol else (NONFINITE if not np.isfinite(res) else MAX_ITER)
    return {"lam": np.concatenate([ln, lt]), "status": status, "residual": float(res),
            "u": st.u, "outer": outer, "iterations": its, "corrections": corr,
            "solves": st.solves, "solve_s": st.solve_s, "wall_s": time.perf_counter() - t0}
