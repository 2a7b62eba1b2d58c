"""Compiled hot-path kernels for the planar per-step contact problem.

All kernels work on the dense planar layout of :class:`contact.ContactProblem`,
unknowns ordered ``[bilateral (n_bil)..., normals (n_c)..., tangents (n_c)...]``,
with ``xi = G @ lam + c`` (the impulse-level velocities ξ of thesis (D.32)–(D.34)
in the Moreau midpoint step). The law is

* bilateral rows: ``xi_B = 0``, ``lam_B`` free;
* Signorini (D.15)–(D.17): ``0 <= lam_N  ⊥  xi_N >= 0``;
* Coulomb (D.18): ``-lam_T ∈ mu lam_N Sign(xi_T)`` (friction opposes ξ_T);
* box rows (the ``*_box`` kernels; joint Coulomb friction, thesis §2.8): the last
  ``n_box = box.shape[0]`` unknowns, ``-lam_F ∈ b Sign(xi_F)`` with constant bounds
  ``b = box >= 0``.

Every ``*_box`` kernel takes the bounds ``box`` after ``n_bil``; the kernel of the same name
without the suffix is it with no box rows (``box`` empty), which executes the same
floating-point operations as it always did.

The kernels are numba ``@njit(cache=True)`` functions that write into the arrays
they are given (``lam`` is the warm start in and the solution out, ``xi`` receives
``G @ lam + c``) and return plain integers/floats, so the engine can call them once per
time step without Python-level work.  Their readable twins are
:mod:`contact.prox`, :mod:`contact.lemke` and :mod:`contact.residual`; the test suite
compares them against plain-numpy reference implementations.

Status codes
------------
``prox_planar``: 0 converged, 1 ``max_iter`` reached, 2 non-finite / diverged.
``lemke_planar``: 0 solved, 1 ray termination, 2 ``max_pivots`` reached, 3 numerical failure.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from contact.newton import (
    natural_map_jacobian_planar_box,
    natural_map_jacobian_spatial_box,
    project_planar_box,
    project_spatial_box,
)

__all__ = [
    "lemke_planar",
    "lemke_planar_box",
    "lu_factor",
    "lu_solve",
    "natural_map_residual_planar",
    "natural_map_residual_planar_box",
    "natural_map_residual_spatial",
    "natural_map_residual_spatial_box",
    "prox_planar",
    "prox_planar_box",
    "prox_spatial",
    "prox_spatial_box",
]

PROX_CONVERGED = 0
PROX_MAX_ITER = 1
PROX_DIVERGED = 2

LEMKE_SOLVED = 0
LEMKE_RAY = 1
LEMKE_MAX_PIVOTS = 2
LEMKE_NUMERICAL = 3
# Lemke: a ratio-test candidate needs |T_ij| > LEMKE_PIVOT_TOL * max(1, max_i |T_ij|).  With
# 1e-11 the kernel pivoted on 4e-10 differences between two corners' (physically
# identical, numerically 1e-10-apart) tangent rows; the resulting 1e10 growth of the
# tableau left a "solved" basis with mu*lam_N - |lam_T| = -9.6e-3 (fixture
# lemke_redundant_corners).  Entries that small are noise of the data, not pivots.
LEMKE_PIVOT_TOL = 1e-9
# Lemke: relative tolerance of the final LCP check in the original data (_lcp_ok)
LEMKE_CHECK_TOL = 1e-10
# lemke_planar: a "solved" answer must have a natural-map residual of the full law at most
# LEMKE_RESIDUAL_TOL * max(1, max|c|); otherwise the status is LEMKE_NUMERICAL
LEMKE_RESIDUAL_TOL = 1e-9

# prox: number of consecutive growing sweeps before alpha is halved, counted
# only once the change exceeds every change seen since the (re)start: Gauss–Seidel has
# transient rises of the change (non-normal iteration matrix), which are not divergence
_GROW_SWEEPS = 10
# prox: smallest relaxation factor tried before the run is declared diverged
_ALPHA_MIN = 1.0 / 1024.0
# prox: stagnation window; alpha is halved and the sweeps continue if the largest change
# over a window of this many sweeps is not smaller than over the previous window AND either
# the iterate did not move coherently over the window (cycling, see _STALL_COHERENCE) or
# every change in it was below tol (a stall at the stopping test's floor)
_STALL_WINDOW = 50
# prox: a window is "coherent" (a drift, not a cycle) if the net displacement
# ||lam_end - lam_start||_inf is at least this fraction of _STALL_WINDOW * (largest change).
# Cycles of the non-associated friction law return near their start (ratio ~ 0); slow
# convergence and drift along a null space of a hyperstatic G (disk piles: ratio 0.97-1.00
# for thousands of sweeps until a contact switches) move the same way every sweep, and
# halving alpha there only slows them down
_STALL_COHERENCE = 0.25
# prox_spatial: Newton steps of one polish attempt (_polish_spatial) at a stalled window
_POLISH_STEPS = 8
# prox_spatial: plain sweeps after each Newton step in the polish's second try
_POLISH_GS = 5
# prox_spatial: estimated cost in sweeps of one Newton step of the polish, per (m + 1):
# one least-squares solve of an m x m system against one O(m^2) sweep (measured ratio 27
# at m = 9, 95 at m = 30). An attempt (two tries of _POLISH_STEPS steps) costs about
# C = 2 _POLISH_STEPS _POLISH_COST (m + 1) sweeps; the first waits until sweep C, and after a
# failed attempt at sweep k the next waits until sweep 2 k + C, so the attempts never cost
# more than the sweeps they interrupt
_POLISH_COST = 3
# prox_spatial: a window is stalled for the polish if its largest change fell by less than
# this factor from the previous window's (>= 1150 sweeps per decade; a coherent drift along
# a near-null space keeps the change constant to 1e-4 per window)
_POLISH_FLAT = 0.99
# prox_planar: the polish (full Newton steps only, _polish_planar) is tried only on problems
# with at most this many unknowns (lstsq is O(m^3); on the disk piles, m = 60 ... 600, a
# planar Newton from the Gauss–Seidel iterate does not finish the hard steps)
_POLISH_PLANAR_MAX = 64


@njit(cache=True)
def _row_dot(G, c, lam, i, m):
    """``c[i] + G[i, :] @ lam`` with four partial sums (2-3x faster for large m, no fastmath)."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = 0
    while j + 4 <= m:
        s0 += G[i, j] * lam[j]
        s1 += G[i, j + 1] * lam[j + 1]
        s2 += G[i, j + 2] * lam[j + 2]
        s3 += G[i, j + 3] * lam[j + 3]
        j += 4
    while j < m:
        s0 += G[i, j] * lam[j]
        j += 1
    return c[i] + ((s0 + s1) + (s2 + s3))


# ---------------------------------------------------------------------------
# box rows (joint friction, thesis §2.8): the last box.shape[0] unknowns, |lam_F| <= b
# ---------------------------------------------------------------------------
#: the box bounds of a problem without box rows (the plain Signorini–Coulomb kernels)
_NO_BOX = np.zeros(0)


@njit(cache=True, inline="always")
def _box_residual(box, lam, xi, m, res):
    """``max(res, |lam_F - clip(lam_F - xi_F, -b, b)|)`` over the box rows."""
    m0 = m - box.shape[0]
    for j in range(box.shape[0]):
        i = m0 + j
        b = box[j]
        v = lam[i] - xi[i]
        if v > b:
            v = b
        elif v < -b:
            v = -b
        r = abs(lam[i] - v)
        if not (r <= res):
            res = r
    return res


@njit(cache=True, inline="always")
def _box_sweep(G, c, box, lam, alpha, dfloor, delta):
    """One Gauss–Seidel pass over the box rows, ``lam_F <- clip(lam_F - r ξ_F, -b, b)``,
    ``r = alpha / G_FF``; returns ``max(delta, largest change)``."""
    m = G.shape[0]
    m0 = m - box.shape[0]
    for j in range(box.shape[0]):
        i = m0 + j
        s = _row_dot(G, c, lam, i, m)
        gii = G[i, i] if G[i, i] > dfloor else dfloor
        b = box[j]
        v = lam[i] - (alpha / gii) * s
        if v > b:
            v = b
        elif v < -b:
            v = -b
        d = abs(v - lam[i])
        if not (d <= delta):
            delta = d
        lam[i] = v
    return delta


# ---------------------------------------------------------------------------
# residuals
# ---------------------------------------------------------------------------
@njit(cache=True)
def natural_map_residual_planar_box(G, c, mu, n_bil, box, lam, xi):
    """Natural-map residual of the full planar law; writes ``xi = G @ lam + c``.

    Parameters
    ----------
    G : (m, m) float64 array
        Delassus matrix ``W^T M^{-1} W`` at the step's midpoint.
    c : (m,) float64 array
        Free velocity term.
    mu : (n_c,) float64 array
        Friction coefficients.
    n_bil : int
        Number of bilateral (equality) rows, placed first.
    box : (n_box,) float64 array
        Bounds ``b >= 0`` of the box rows, placed last (empty: none).
    lam : (m,) float64 array
        Impulse ``[lam_B, lam_N, lam_T, lam_F]``.
    xi : (m,) float64 array
        Output, overwritten with ``G @ lam + c``.

    Returns
    -------
    float
        ``max`` over the rows of ``|xi_B|``, ``|lam_N - max(0, lam_N - xi_N)|`` and
        ``|lam_T - clip(lam_T - xi_T, -mu lam_N^+, mu lam_N^+)|`` and
        ``|lam_F - clip(lam_F - xi_F, -b, b)|`` (unit r-factors), i.e. zero exactly at
        solutions of (D.15)–(D.18) with bilateral and box rows; ``inf`` if any entry is not
        finite.
    """
    m = G.shape[0]
    nc = (m - n_bil - box.shape[0]) // 2
    for i in range(m):
        xi[i] = _row_dot(G, c, lam, i, m)
    for i in range(m):
        if not np.isfinite(xi[i]) or not np.isfinite(lam[i]):
            return np.inf
    res = 0.0
    for i in range(n_bil):
        r = abs(xi[i])
        if not (r <= res):  # also catches NaN
            res = r
    for k in range(nc):
        i = n_bil + k
        ln = lam[i]
        v = ln - xi[i]
        if v < 0.0:
            v = 0.0
        r = abs(ln - v)
        if not (r <= res):
            res = r
        t = n_bil + nc + k
        bnd = mu[k] * ln if ln > 0.0 else 0.0
        lt = lam[t]
        v = lt - xi[t]
        if v > bnd:
            v = bnd
        elif v < -bnd:
            v = -bnd
        r = abs(lt - v)
        if not (r <= res):
            res = r
    res = _box_residual(box, lam, xi, m, res)
    if not np.isfinite(res):
        return np.inf
    return res


@njit(cache=True)
def natural_map_residual_spatial_box(G, c, mu, n_bil, box, lam, xi):
    """Spatial (dim = 3) twin of :func:`natural_map_residual_planar`.

    Layout ``[bilateral..., normals (n_c)..., tangents (2 n_c)...]`` with the two
    tangent components of contact ``k`` at ``n_bil + n_c + 2k`` and ``+1``.  The
    tangential part of the residual is the Euclidean norm of
    ``lam_T - proj_D(lam_T - xi_T)``, ``D = {|lam_T| <= mu lam_N}`` (D.13), (D.18).
    """
    m = G.shape[0]
    nc = (m - n_bil - box.shape[0]) // 3
    for i in range(m):
        xi[i] = _row_dot(G, c, lam, i, m)
    for i in range(m):
        if not np.isfinite(xi[i]) or not np.isfinite(lam[i]):
            return np.inf
    res = 0.0
    for i in range(n_bil):
        r = abs(xi[i])
        if not (r <= res):
            res = r
    for k in range(nc):
        i = n_bil + k
        ln = lam[i]
        v = ln - xi[i]
        if v < 0.0:
            v = 0.0
        r = abs(ln - v)
        if not (r <= res):
            res = r
        t = n_bil + nc + 2 * k
        bnd = mu[k] * ln if ln > 0.0 else 0.0
        v1 = lam[t] - xi[t]
        v2 = lam[t + 1] - xi[t + 1]
        nv = np.sqrt(v1 * v1 + v2 * v2)
        if nv > bnd:
            s = bnd / nv
            v1 *= s
            v2 *= s
        d1 = lam[t] - v1
        d2 = lam[t + 1] - v2
        r = np.sqrt(d1 * d1 + d2 * d2)
        if not (r <= res):
            res = r
    res = _box_residual(box, lam, xi, m, res)
    if not np.isfinite(res):
        return np.inf
    return res


# ---------------------------------------------------------------------------
# projected / prox Gauss–Seidel
# ---------------------------------------------------------------------------


@njit(cache=True)
def _diag_floor(G, m):
    dmax = 0.0
    for i in range(m):
        if G[i, i] > dmax:
            dmax = G[i, i]
    if dmax > 0.0:
        return 1e-12 * dmax
    return 1.0


@njit(cache=True, inline="always")
def _relax_control(
    delta, alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, lam, snap, snap_ok, tol
):
    """The relaxation bookkeeping after a sweep whose change is ``delta``.

    Counts growing sweeps (``grow``, from the largest change ``peak`` before the growth,
    ``grow_from``) and the stall window (``wmax`` this window, ``pwmax`` the previous one,
    ``wcount`` sweeps in it; ``snap`` holds ``lam`` at the start of the window, valid if
    ``snap_ok``). Returns the updated state and an action: 0 go on; 1 restart from
    ``lam = 0`` (``alpha`` halved after :data:`_GROW_SWEEPS` growing sweeps beyond
    ``grow_from``; the caller zeroes ``lam`` and ``snap``); 2 diverged (``alpha`` would
    fall below :data:`_ALPHA_MIN`). A stalled window (``wmax >= pwmax``) halves ``alpha``
    and goes on (action 0) if its net displacement ``max|lam - snap|`` is below
    ``_STALL_COHERENCE * _STALL_WINDOW * wmax`` (the sweeps cycle), or if every change in
    it was below ``tol`` (the sweeps stall at the stopping test's floor: the change says
    converged, the residual does not); a stalled, coherent window with changes above
    ``tol`` (slow convergence, drift along a null space of ``G``) leaves ``alpha`` alone.
    """
    if delta > prev:
        if grow == 0:
            grow_from = peak
        grow += 1
    else:
        grow = 0
    prev = delta
    if delta > peak:
        peak = delta
    if delta > wmax:
        wmax = delta
    wcount += 1
    if wcount == _STALL_WINDOW:
        if wmax >= pwmax and alpha > _ALPHA_MIN:
            if wmax < tol:
                alpha *= 0.5
            elif snap_ok:
                disp = 0.0
                for i in range(lam.shape[0]):
                    d = abs(lam[i] - snap[i])
                    if d > disp:
                        disp = d
                if disp < _STALL_COHERENCE * _STALL_WINDOW * wmax:
                    alpha *= 0.5
        for i in range(lam.shape[0]):
            snap[i] = lam[i]
        snap_ok = True
        pwmax = wmax
        wmax = 0.0
        wcount = 0
    action = 0
    if grow >= _GROW_SWEEPS and delta > grow_from:
        alpha *= 0.5
        wmax = 0.0
        pwmax = np.inf
        wcount = 0
        if alpha < _ALPHA_MIN:
            action = 2
        else:
            action = 1
            grow = 0
            peak = 0.0
            prev = np.inf
    return alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, snap_ok, action


@njit(cache=True)
def _polish_planar_box(G, c, mu, n_bil, box, lam, tol):
    """Planar twin of the first try of :func:`_polish_spatial`: up to
    :data:`_POLISH_STEPS` full projected Newton steps on the planar natural map
    (:func:`contact.newton.natural_map_jacobian_planar`, least squares, minimum norm) from
    ``lam``. Returns ``True`` and overwrites ``lam`` only if an iterate reached a
    natural-map residual ``<= tol``; otherwise ``lam`` is untouched. Allocates its work
    arrays (a rare path)."""
    m = G.shape[0]
    x = np.empty(m)
    xi = np.empty(m)
    F = np.empty(m)
    J = np.empty((m, m))
    for i in range(m):
        x[i] = lam[i]
    for _ in range(_POLISH_STEPS):
        natural_map_jacobian_planar_box(G, c, mu, n_bil, box, x, xi, F, J)
        for i in range(m):
            F[i] = -F[i]
        d = np.linalg.lstsq(J, F, 1e-14)[0]
        for i in range(m):
            x[i] += d[i]
        project_planar_box(x, n_bil, mu, box)
        r = natural_map_residual_planar_box(G, c, mu, n_bil, box, x, xi)
        if r <= tol:
            for i in range(m):
                lam[i] = x[i]
            return True
        if not np.isfinite(r):
            break
    return False


@njit(cache=True)
def prox_planar_box(G, c, mu, n_bil, box, lam, xi, tol, max_iter):
    """Projected (prox) Gauss–Seidel with r-factors, in place.

    One sweep visits the bilateral rows as free (unprojected) Gauss–Seidel rows
    ``lam_B <- lam_B - r xi_B``, then every contact ``k``:
    ``lam_N <- max(0, lam_N - r_N xi_N)`` and
    ``lam_T <- clip(lam_T - r_T xi_T, -mu lam_N, mu lam_N)`` (the proximal-point forms of Signorini
    and Coulomb), then every box row ``lam_F <- clip(lam_F - r_F xi_F, -b, b)``,
    with ``r_X = alpha / G_XX`` and ``alpha = 1``.  If the sweep-to-sweep change
    ``||lam - lam_old||_inf`` grows for 10 consecutive sweeps and beyond every change
    seen since the (re)start (transient rises are not divergence), ``alpha`` is halved and
    the iteration restarts from ``lam = 0``.  In addition (beyond that basic scheme),
    if the largest change over a window of 50 sweeps is not below the previous window's
    **and** either the iterate came back near where the window started (net displacement
    below a quarter of 50 × the largest change: the non-associated friction law makes the
    sweeps cycle) or every change in the window was below ``tol`` while the residual was
    not (a stall at the stopping test's floor), ``alpha`` is halved and the sweeps continue
    from the current iterate; ``alpha`` never goes below 1/1024.  A window that does not
    shrink but moves the same way every sweep by more than ``tol`` (slow convergence, or
    the drift along the null space of a hyperstatic ``G`` that precedes a contact switch)
    keeps ``alpha``: halving it there only slows the drift down.  ``xi`` serves as the
    window's snapshot of ``lam`` until the end.

    Also beyond the basic scheme: for ``m <= _POLISH_PLANAR_MAX`` unknowns, at the end of a slow
    window (:func:`_polish_due`) and rationed like the spatial polish (first after
    ``_POLISH_STEPS _POLISH_COST (m + 1)`` sweeps, after a failed attempt at sweep ``k``
    the next after ``2 k`` + that), full projected Newton steps on the planar natural
    map try to finish (:func:`_polish_planar`); the run returns converged only if they
    reach a residual ``<= tol``, and a failed attempt changes nothing. This finishes the
    rank-deficient problems on which the sweeps converge linearly but slowly
    (``tests/contact/test_prox_polish_planar.py``).

    Parameters
    ----------
    G, c, mu, n_bil, box
        Problem data (see :func:`natural_map_residual_planar_box`).
    lam : (m,) float64 array
        Warm start in, solution out.
    xi : (m,) float64 array
        Output ``G @ lam + c`` at the returned ``lam``.
    tol : float
        Convergence when ``||lam - lam_old||_inf < tol`` **and** the natural-map
        residual ``<= tol`` (thesis tolerance 1e-9, §3.4.2).
    max_iter : int
        Maximum number of sweeps (all restarts included).

    Returns
    -------
    iterations : int
        Sweeps performed.
    status : int
        0 converged, 1 ``max_iter`` reached, 2 non-finite / diverged.
    """
    m = G.shape[0]
    nc = (m - n_bil - box.shape[0]) // 2
    if m == 0:
        return 0, PROX_CONVERGED
    dfloor = _diag_floor(G, m)
    alpha, grow, grow_from, peak = 1.0, 0, np.inf, 0.0
    prev, wmax, pwmax, wcount = np.inf, 0.0, np.inf, 0
    # xi is free until the end (every return rewrites it as G lam + c): it holds lam at
    # the start of the stall window; a residual check overwrites it (snap_ok = False)
    for i in range(m):
        xi[i] = lam[i]
    snap_ok = True
    polish_cost = _POLISH_STEPS * _POLISH_COST * (m + 1)
    polish_at = polish_cost if m <= _POLISH_PLANAR_MAX else max_iter + 1
    it = 0
    while it < max_iter:
        it += 1
        delta = 0.0
        for i in range(n_bil):
            s = _row_dot(G, c, lam, i, m)
            gii = G[i, i] if G[i, i] > dfloor else dfloor
            new = lam[i] - (alpha / gii) * s
            d = abs(new - lam[i])
            if not (d <= delta):
                delta = d
            lam[i] = new
        for k in range(nc):
            i = n_bil + k
            s = _row_dot(G, c, lam, i, m)
            gii = G[i, i] if G[i, i] > dfloor else dfloor
            new = lam[i] - (alpha / gii) * s
            if new < 0.0:
                new = 0.0
            d = abs(new - lam[i])
            if not (d <= delta):
                delta = d
            lam[i] = new
            t = n_bil + nc + k
            s = _row_dot(G, c, lam, t, m)
            gtt = G[t, t] if G[t, t] > dfloor else dfloor
            bnd = mu[k] * new
            v = lam[t] - (alpha / gtt) * s
            if v > bnd:
                v = bnd
            elif v < -bnd:
                v = -bnd
            d = abs(v - lam[t])
            if not (d <= delta):
                delta = d
            lam[t] = v
        delta = _box_sweep(G, c, box, lam, alpha, dfloor, delta)
        if not np.isfinite(delta):
            natural_map_residual_planar_box(G, c, mu, n_bil, box, lam, xi)
            return it, PROX_DIVERGED
        if delta < tol:
            res = natural_map_residual_planar_box(G, c, mu, n_bil, box, lam, xi)
            if res <= tol:
                return it, PROX_CONVERGED
            if res == np.inf:
                return it, PROX_DIVERGED
            snap_ok = False
        if wcount + 1 == _STALL_WINDOW and it >= polish_at:
            if _polish_due(max(wmax, delta), pwmax, tol, polish_cost):
                if _polish_planar_box(G, c, mu, n_bil, box, lam, tol):
                    natural_map_residual_planar_box(G, c, mu, n_bil, box, lam, xi)
                    return it, PROX_CONVERGED
                polish_at = 2 * it + polish_cost
        alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, snap_ok, action = _relax_control(
            delta, alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, lam, xi, snap_ok, tol
        )
        if action == 2:
            natural_map_residual_planar_box(G, c, mu, n_bil, box, lam, xi)
            return it, PROX_DIVERGED
        if action == 1:
            for i in range(m):
                lam[i] = 0.0
                xi[i] = 0.0
            snap_ok = True
    natural_map_residual_planar_box(G, c, mu, n_bil, box, lam, xi)
    return it, PROX_MAX_ITER


@njit(cache=True)
def _sweep_spatial_box(G, c, mu, n_bil, box, lam, alpha, dfloor):
    """One prox Gauss–Seidel sweep of :func:`prox_spatial` with relaxation ``alpha``, in
    place; returns the largest change of an unknown (``nan``/``inf`` if non-finite)."""
    m = G.shape[0]
    nc = (m - n_bil - box.shape[0]) // 3
    delta = 0.0
    for i in range(n_bil):
        s = _row_dot(G, c, lam, i, m)
        gii = G[i, i] if G[i, i] > dfloor else dfloor
        new = lam[i] - (alpha / gii) * s
        d = abs(new - lam[i])
        if not (d <= delta):
            delta = d
        lam[i] = new
    for k in range(nc):
        i = n_bil + k
        s = _row_dot(G, c, lam, i, m)
        gii = G[i, i] if G[i, i] > dfloor else dfloor
        new = lam[i] - (alpha / gii) * s
        if new < 0.0:
            new = 0.0
        d = abs(new - lam[i])
        if not (d <= delta):
            delta = d
        lam[i] = new
        t = n_bil + nc + 2 * k
        s1 = _row_dot(G, c, lam, t, m)
        s2 = _row_dot(G, c, lam, t + 1, m)
        gtt = G[t, t] if G[t, t] > G[t + 1, t + 1] else G[t + 1, t + 1]
        if gtt < dfloor:
            gtt = dfloor
        r = alpha / gtt
        v1 = lam[t] - r * s1
        v2 = lam[t + 1] - r * s2
        bnd = mu[k] * new
        nv = np.sqrt(v1 * v1 + v2 * v2)
        if nv > bnd:
            sc = bnd / nv
            v1 *= sc
            v2 *= sc
        d = max(abs(v1 - lam[t]), abs(v2 - lam[t + 1]))
        if not (d <= delta):
            delta = d
        lam[t] = v1
        lam[t + 1] = v2
    return _box_sweep(G, c, box, lam, alpha, dfloor, delta)


@njit(cache=True)
def _polish_due(w, pw, tol, cost):
    """Whether a window whose largest change is ``w`` (previous window ``pw``) is slow
    enough for a polish attempt costing ``cost`` sweeps: the change fell by less than
    :data:`_POLISH_FLAT` (a stall or a creep), or at the window's linear rate
    ``q = w / pw`` the sweeps need more than ``cost`` further sweeps to bring the change
    to ``tol`` (``_STALL_WINDOW log(tol / w) / log q > cost``)."""
    if not (w >= 0.0 and pw > 0.0):
        return False
    if w >= _POLISH_FLAT * pw:
        return True
    if w <= tol or w == 0.0:
        return False
    return _STALL_WINDOW * np.log(tol / w) / np.log(w / pw) > cost


@njit(cache=True)
def _polish_spatial_box(G, c, mu, n_bil, box, lam, tol):
    """Try to finish a stalled ``prox_spatial`` run by projected semismooth Newton.

    Up to :data:`_POLISH_STEPS` full steps ``x <- proj(x + d)``, ``J d = -F(x)`` solved in
    the least-squares, minimum-norm sense (``J`` is singular along the null space of a
    hyperstatic ``G``), on the natural map of :mod:`contact.newton`, starting from ``lam``.
    If that does not reach ``tol``, a second try from ``lam`` follows each Newton step by
    :data:`_POLISH_GS` plain Gauss–Seidel sweeps (on a near-singular ``G`` the full steps
    can cycle between two active sets; the sweeps settle the well-conditioned part before
    the next linearization). Returns ``True`` and overwrites ``lam`` only if an iterate
    reached a natural-map residual ``<= tol``; otherwise ``lam`` is left untouched and the
    Gauss–Seidel run continues exactly as without the attempt. Allocates its work arrays
    (a rare path).
    """
    m = G.shape[0]
    dfloor = _diag_floor(G, m)
    x = np.empty(m)
    xi = np.empty(m)
    F = np.empty(m)
    J = np.empty((m, m))
    for variant in range(2):
        for i in range(m):
            x[i] = lam[i]
        for _ in range(_POLISH_STEPS):
            natural_map_jacobian_spatial_box(G, c, mu, n_bil, box, x, xi, F, J)
            for i in range(m):
                F[i] = -F[i]
            d = np.linalg.lstsq(J, F, 1e-14)[0]
            for i in range(m):
                x[i] += d[i]
            project_spatial_box(x, n_bil, mu, box)
            r = natural_map_residual_spatial_box(G, c, mu, n_bil, box, x, xi)
            if r <= tol:
                for i in range(m):
                    lam[i] = x[i]
                return True
            if variant == 1:
                for _s in range(_POLISH_GS):
                    _sweep_spatial_box(G, c, mu, n_bil, box, x, 1.0, dfloor)
                r = natural_map_residual_spatial_box(G, c, mu, n_bil, box, x, xi)
                if r <= tol:
                    for i in range(m):
                        lam[i] = x[i]
                    return True
            if not np.isfinite(r):
                break
    return False


@njit(cache=True)
def prox_spatial_box(G, c, mu, n_bil, box, lam, xi, tol, max_iter):
    """Spatial (dim = 3) twin of :func:`prox_planar`.

    Per contact the normal row is projected on ``R_+`` and the two tangent rows are
    updated together, ``lam_T <- proj_D(lam_T - r_T xi_T)`` with the radial projection on
    the disk ``D = {|lam_T| <= mu lam_N}`` and ``r_T = alpha / max(G_T1T1,
    G_T2T2)``.  Same stopping rule, restarts and status codes as :func:`prox_planar`.

    In addition (beyond the basic scheme), at the end of a stalled window (its largest change not
    below the previous window's, the test of the stall rule) the kernel tries to finish
    by a few projected semismooth Newton steps on the natural map (:func:`_polish_spatial`),
    and returns converged if they reach a natural-map residual ``<= tol``; a failed attempt
    changes nothing. Attempts are rationed so that they cost at most as much as the sweeps
    (:data:`_POLISH_COST`). This finishes the hyperstatic steps on which Gauss–Seidel
    creeps: e.g. a compliant tripod whose three feet's six tangential impulses are
    statically indeterminate (``G`` of rank 6 + O(1e-9)) while two feet slide at
    ~5e-8: the sweeps drift along the near-null space at a constant change and residual
    (≈ 5e-8) for more than 10 000 sweeps, Newton ends it in 2–3 steps
    (``contact/fixtures/spatial_tripod_k1e5_step*.npz``).
    """
    m = G.shape[0]
    if m == 0:
        return 0, PROX_CONVERGED
    dfloor = _diag_floor(G, m)
    alpha, grow, grow_from, peak = 1.0, 0, np.inf, 0.0
    prev, wmax, pwmax, wcount = np.inf, 0.0, np.inf, 0
    # xi is free until the end (every return rewrites it as G lam + c): it holds lam at
    # the start of the stall window; a residual check overwrites it (snap_ok = False)
    for i in range(m):
        xi[i] = lam[i]
    snap_ok = True
    polish_cost = 2 * _POLISH_STEPS * _POLISH_COST * (m + 1)
    polish_at = polish_cost
    it = 0
    while it < max_iter:
        it += 1
        delta = _sweep_spatial_box(G, c, mu, n_bil, box, lam, alpha, dfloor)
        if not np.isfinite(delta):
            natural_map_residual_spatial_box(G, c, mu, n_bil, box, lam, xi)
            return it, PROX_DIVERGED
        if delta < tol:
            res = natural_map_residual_spatial_box(G, c, mu, n_bil, box, lam, xi)
            if res <= tol:
                return it, PROX_CONVERGED
            if res == np.inf:
                return it, PROX_DIVERGED
            snap_ok = False
        if wcount + 1 == _STALL_WINDOW and it >= polish_at:
            stalled = _polish_due(max(wmax, delta), pwmax, tol, polish_cost)
        else:
            stalled = False
        if stalled:
            if _polish_spatial_box(G, c, mu, n_bil, box, lam, tol):
                natural_map_residual_spatial_box(G, c, mu, n_bil, box, lam, xi)
                return it, PROX_CONVERGED
            polish_at = 2 * it + polish_cost
        alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, snap_ok, action = _relax_control(
            delta, alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, lam, xi, snap_ok, tol
        )
        if action == 2:
            natural_map_residual_spatial_box(G, c, mu, n_bil, box, lam, xi)
            return it, PROX_DIVERGED
        if action == 1:
            for i in range(m):
                lam[i] = 0.0
                xi[i] = 0.0
            snap_ok = True
    natural_map_residual_spatial_box(G, c, mu, n_bil, box, lam, xi)
    return it, PROX_MAX_ITER


# ---------------------------------------------------------------------------
# Lemke's complementary pivoting on the two-sided-tangent LCP
# ---------------------------------------------------------------------------
@njit(cache=True)
def lu_factor(A, piv, tiny):
    """In-place LU factorization with partial pivoting, ``P A = L U``.

    Parameters
    ----------
    A : (n, n) float64 array
        Overwritten with ``L`` (unit diagonal, not stored) below and ``U`` on and above
        the diagonal.
    piv : (n,) int64 array
        Output: row ``k`` was swapped with row ``piv[k]`` at step ``k``.
    tiny : float
        A pivot of magnitude ``<= tiny`` (or NaN) means singular; ``0.0`` for exact
        singularity only.

    Returns
    -------
    bool
        ``False`` if singular (``A`` is then partly factored).
    """
    n = A.shape[0]
    for k in range(n):
        p = k
        amax = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > amax:
                amax = abs(A[i, k])
                p = i
        piv[k] = p
        if not amax > tiny:
            return False
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        for i in range(k + 1, n):
            A[i, k] /= A[k, k]
            f = A[i, k]
            for j in range(k + 1, n):
                A[i, j] -= f * A[k, j]
    return True


@njit(cache=True)
def lu_solve(A, piv, x):
    """Solve ``A x = b`` in place (``x`` holds ``b`` in, the solution out) with the factors
    of :func:`lu_factor`."""
    n = A.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = x[k]
            x[k] = x[p]
            x[p] = tmp
    for i in range(n):
        v = x[i]
        for j in range(i):
            v -= A[i, j] * x[j]
        x[i] = v
    for i in range(n - 1, -1, -1):
        v = x[i]
        for j in range(i + 1, n):
            v -= A[i, j] * x[j]
        x[i] = v / A[i, i]


@njit(cache=True)
def _solve_dense(A, b, x):
    """``x = A⁻¹ b`` by :func:`lu_factor` on a copy of ``A``; ``False`` (``x`` untouched) if
    a pivot is ``<= 1e-14 max|A|``."""
    n = A.shape[0]
    scale = 0.0
    for i in range(n):
        for j in range(n):
            if abs(A[i, j]) > scale:
                scale = abs(A[i, j])
    if scale == 0.0:
        return n == 0
    M = A.copy()
    piv = np.empty(n, dtype=np.int64)
    if not lu_factor(M, piv, 1e-14 * scale):
        return False
    for i in range(n):
        x[i] = b[i]
    lu_solve(M, piv, x)
    return True


@njit(cache=True)
def _pivot(T, r, j):
    n, ncol = T.shape
    p = T[r, j]
    for k in range(ncol):
        T[r, k] /= p
    for i in range(n):
        if i != r:
            f = T[i, j]
            if f != 0.0:
                for k in range(ncol):
                    T[i, k] -= f * T[r, k]
            T[i, j] = 0.0
    T[r, j] = 1.0


@njit(cache=True)
def _lex_ratio(T, j, n, rhs, cand, z0_var, basis):
    """Lexicographic minimum-ratio row for entering column ``j`` (-1 = ray)."""
    dmax = 0.0
    for i in range(n):
        if abs(T[i, j]) > dmax:
            dmax = abs(T[i, j])
    eps = LEMKE_PIVOT_TOL * max(1.0, dmax)
    nc = 0
    for i in range(n):
        if T[i, j] > eps:
            cand[nc] = i
            nc += 1
    if nc == 0:
        return -1
    # ratio on the right-hand side, then on the columns of B^-1 (lexicographic rule)
    col = rhs
    level = 0
    while True:
        best = np.inf
        for a in range(nc):
            i = cand[a]
            v = T[i, col] / T[i, j]
            if v < best:
                best = v
        thr = best + 1e-12 * max(1.0, abs(best))
        k = 0
        for a in range(nc):
            i = cand[a]
            if T[i, col] / T[i, j] <= thr:
                cand[k] = i
                k += 1
        nc = k
        if level == 0:
            # the artificial variable leaves whenever it ties: that ends the run
            for a in range(nc):
                if basis[cand[a]] == z0_var:
                    return cand[a]
        if nc == 1 or level == n:
            return cand[0]
        col = level
        level += 1


@njit(cache=True)
def _lemke_core(A, b, z, max_pivots):
    """Lemke's method with a lexicographic ratio test on ``w = A z + b``.

    Returns ``(pivots, status)``; on status 0 ``z`` holds a solution, refined by a
    re-solve of the final basic system in the original data.
    """
    n = A.shape[0]
    for i in range(n):
        z[i] = 0.0
    if n == 0:
        return 0, LEMKE_SOLVED
    bmin = 0.0
    r = -1
    for i in range(n):
        if b[i] < bmin or (b[i] == bmin and r >= 0):
            if b[i] < bmin:
                bmin = b[i]
            r = i  # largest index among the most negative (keeps the tableau lex-positive)
    if r < 0:
        return 0, LEMKE_SOLVED
    ncol = 2 * n + 2
    rhs = 2 * n + 1
    z0_var = 2 * n
    T = np.zeros((n, ncol))
    for i in range(n):
        T[i, i] = 1.0
        for j in range(n):
            T[i, n + j] = -A[i, j]
        T[i, z0_var] = -1.0
        T[i, rhs] = b[i]
    basis = np.empty(n, dtype=np.int64)
    for i in range(n):
        basis[i] = i
    cand = np.empty(n, dtype=np.int64)
    _pivot(T, r, z0_var)
    leaving = basis[r]
    basis[r] = z0_var
    pivots = 1
    status = LEMKE_MAX_PIVOTS
    while pivots < max_pivots:
        entering = leaving + n if leaving < n else leaving - n
        r = _lex_ratio(T, entering, n, rhs, cand, z0_var, basis)
        if r < 0:
            # a ray; but if the artificial variable already sits at zero the current
            # point is complementary: pivot z0 out (a degenerate pivot) and stop
            r0 = -1
            for i in range(n):
                if basis[i] == z0_var:
                    r0 = i
            if r0 >= 0 and abs(T[r0, rhs]) <= 1e-10 * (1.0 + abs(bmin)):
                if abs(T[r0, entering]) > 1e-11:
                    _pivot(T, r0, entering)
                    pivots += 1
                    basis[r0] = entering
                    status = LEMKE_SOLVED
                else:
                    status = LEMKE_SOLVED
                    for i in range(n):
                        v = basis[i]
                        if v >= n and v < 2 * n:
                            z[v - n] = T[i, rhs] if T[i, rhs] > 0.0 else 0.0
                    if not _lcp_ok(A, b, z):
                        status = LEMKE_NUMERICAL
                    return pivots, status
                break
            status = LEMKE_RAY
            break
        _pivot(T, r, entering)
        pivots += 1
        leaving = basis[r]
        basis[r] = entering
        if not np.isfinite(T[r, rhs]):
            status = LEMKE_NUMERICAL
            break
        if leaving == z0_var:
            status = LEMKE_SOLVED
            break
    for i in range(n):
        v = basis[i]
        if v >= n and v < 2 * n:
            z[v - n] = T[i, rhs] if T[i, rhs] > 0.0 else 0.0
    if status != LEMKE_SOLVED:
        return pivots, status
    # refinement: re-solve the final complementary basis  B x_B = b  in the original data
    Bm = np.zeros((n, n))
    for k in range(n):
        v = basis[k]
        if v < n:
            Bm[v, k] = 1.0
        else:
            for i in range(n):
                Bm[i, k] = -A[i, v - n]
    xb = np.empty(n)
    if _solve_dense(Bm, b, xb):
        ok = True
        scale = 1.0
        for k in range(n):
            if abs(T[k, rhs]) > scale:
                scale = abs(T[k, rhs])
        for k in range(n):
            if not np.isfinite(xb[k]) or xb[k] < -1e-9 * scale:
                ok = False
        if ok:
            for i in range(n):
                z[i] = 0.0
            for k in range(n):
                v = basis[k]
                if v >= n:
                    z[v - n] = xb[k] if xb[k] > 0.0 else 0.0
    # never pass a wrong basis off as solved: check w = A z + b >= 0 and z'w = 0 in the
    # original data (a near-singular basis can leave a "solved" tableau far from both)
    if not _lcp_ok(A, b, z):
        return pivots, LEMKE_NUMERICAL
    return pivots, status


@njit(cache=True)
def _lcp_ok(A, b, z):
    """True if ``z >= 0``, ``w = A z + b >= -tol`` and ``|z_i w_i| <= tol`` (relative).

    ``tol = LEMKE_CHECK_TOL * (1 + max|b|) * max(1, max|A|) * max(1, max z)``: the scale of
    round-off in ``A z + b``.
    """
    n = A.shape[0]
    amax = 1.0
    bmax = 0.0
    zmax = 1.0
    for i in range(n):
        if abs(b[i]) > bmax:
            bmax = abs(b[i])
        if not np.isfinite(z[i]) or z[i] < 0.0:
            return False
        if z[i] > zmax:
            zmax = z[i]
        for j in range(n):
            if abs(A[i, j]) > amax:
                amax = abs(A[i, j])
    tol = LEMKE_CHECK_TOL * (1.0 + bmax) * amax * zmax
    for i in range(n):
        w = b[i]
        for j in range(n):
            w += A[i, j] * z[j]
        if w < -tol or z[i] * w > tol * (1.0 + z[i]):
            return False
    return True


@njit(cache=True)
def _schur_bilateral(G, c, n_bil):
    """Eliminate the bilateral unknowns: ``lam_B = -P (c_B + G_BU lam_U)``, P = pinv(G_BB).

    Returns ``(Gr, cr, P)`` with ``Gr = G_UU - G_UB P G_BU``, ``cr = c_U - G_UB P c_B``.
    The pseudo-inverse (eigen-decomposition, relative cut 1e-12) keeps redundant
    bilateral rows solvable when they are consistent; inconsistent ones show up in the
    residual.
    """
    m = G.shape[0]
    nb = n_bil
    nu = m - nb
    GBB = np.empty((nb, nb))
    for i in range(nb):
        for j in range(nb):
            GBB[i, j] = 0.5 * (G[i, j] + G[j, i])
    w, V = np.linalg.eigh(GBB)
    wmax = 0.0
    for k in range(nb):
        if w[k] > wmax:
            wmax = w[k]
    cut = 1e-12 * wmax * nb
    P = np.zeros((nb, nb))
    for k in range(nb):
        if w[k] > cut and w[k] > 0.0:
            inv = 1.0 / w[k]
            for i in range(nb):
                for j in range(nb):
                    P[i, j] += V[i, k] * V[j, k] * inv
    S = np.zeros((nu, nb))  # G_UB P
    for i in range(nu):
        for j in range(nb):
            s = 0.0
            for k in range(nb):
                s += G[nb + i, k] * P[k, j]
            S[i, j] = s
    Gr = np.empty((nu, nu))
    cr = np.empty(nu)
    for i in range(nu):
        s = c[nb + i]
        for k in range(nb):
            s -= S[i, k] * c[k]
        cr[i] = s
        for j in range(nu):
            s = G[nb + i, nb + j]
            for k in range(nb):
                s -= S[i, k] * G[k, nb + j]
            Gr[i, j] = s
    for i in range(nu):
        for j in range(i + 1, nu):
            a = 0.5 * (Gr[i, j] + Gr[j, i])
            Gr[i, j] = a
            Gr[j, i] = a
    return Gr, cr, P


@njit(cache=True)
def lemke_planar_box(G, c, mu, n_bil, box, lam, xi, max_pivots):
    """Lemke's method on the two-sided-tangent LCP, in place.

    Bilateral unknowns are eliminated first by a Schur complement,
    ``lam_B = -pinv(G_BB) (c_B + G_BU lam_U)``; the reduced (still PSD) unilateral
    problem ``(Gr, cr)`` is written as the LCP in ``z = [lam_N; beta+; beta-; sigma]``
    with ``lam_T = beta+ - beta-``,

    ``A = [[Gnn, Gnt, -Gnt, 0], [Gtn, Gtt, -Gtt, I], [-Gtn, -Gtt, Gtt, I], [diag(mu), -I, -I, 0]]``,
    ``b = [cn; ct; -ct; 0]``

    (contacts with ``mu = 0`` keep only their normal row and get ``lam_T = 0``: the
    frictionless bookkeeping, which also drops their degenerate rows; box rows get the same
    split with ``sigma``'s row ``b - beta+ - beta- >= 0``, and a box row with ``b = 0`` gets
    ``lam_F = 0``), and solved
    by complementary pivoting with covering vector ``e`` and a lexicographic
    minimum-ratio test (degenerate pivots cannot cycle); tableau entries below
    ``LEMKE_PIVOT_TOL`` (relative to their column) are not pivot candidates, so round-off
    differences between redundant contacts' rows are never pivoted on.  On success the
    final basic system is re-solved in the original data to remove the round-off
    accumulated by the tableau updates, and the result is checked twice: against the LCP
    in the original data (else status 3) and by the natural-map residual of the full law,
    which must be ``<= LEMKE_RESIDUAL_TOL * max(1, max|c|)`` (else status 3).  Status 0 is
    thus never returned with a wrong answer.

    Parameters
    ----------
    G, c, mu, n_bil, box
        Problem data (see :func:`natural_map_residual_planar_box`).
    lam : (m,) float64 array
        Output impulse (its input value is ignored: pivoting starts from ``z = 0``).
    xi : (m,) float64 array
        Output ``G @ lam + c``.
    max_pivots : int
        Pivot budget.

    Returns
    -------
    pivots : int
        Pivots performed.
    status : int
        0 solved, 1 ray termination, 2 ``max_pivots`` reached, 3 numerical failure.
    """
    m = G.shape[0]
    nb = n_bil
    nc = (m - nb - box.shape[0]) // 2
    if nb > 0:
        Gr, cr, P = _schur_bilateral(G, c, nb)
    else:
        Gr = G
        cr = c
        P = np.zeros((0, 0))
    # frictionless contacts (mu = 0) keep only their normal row: Lambda_T = 0
    # (frictionless bookkeeping); the others get beta+, beta-, sigma. The box rows are split
    # the same way with the constant bound b in place of mu lam_N (sigma row: b - beta+ -
    # beta- >= 0); a box row with b = 0 has Lambda_F = 0 and is dropped like mu = 0
    nx = box.shape[0]
    fidx = np.empty(nc + nx, dtype=np.int64)  # row of the unknown in (Gr, cr)
    fk = np.empty(nc + nx, dtype=np.int64)  # its contact, -1 for a box row
    fb = np.zeros(nc + nx)  # the box row's bound
    nf = 0
    for k in range(nc):
        if mu[k] > 0.0:
            fidx[nf] = nc + k
            fk[nf] = k
            nf += 1
    for j in range(nx):
        if box[j] > 0.0:
            fidx[nf] = 2 * nc + j
            fk[nf] = -1
            fb[nf] = box[j]
            nf += 1
    n = nc + 3 * nf
    A = np.zeros((n, n))
    b = np.zeros(n)
    p1 = nc  # beta+ block
    p2 = nc + nf  # beta- block
    p3 = nc + 2 * nf  # sigma block
    for i in range(nc):
        b[i] = cr[i]
        for j in range(nc):
            A[i, j] = Gr[i, j]
        for a in range(nf):
            gnt = Gr[i, fidx[a]]
            A[i, p1 + a] = gnt
            A[i, p2 + a] = -gnt
    for a in range(nf):
        t = fidx[a]
        b[p1 + a] = cr[t]
        b[p2 + a] = -cr[t]
        for j in range(nc):
            gtn = Gr[t, j]
            A[p1 + a, j] = gtn
            A[p2 + a, j] = -gtn
        for e in range(nf):
            gtt = Gr[t, fidx[e]]
            A[p1 + a, p1 + e] = gtt
            A[p1 + a, p2 + e] = -gtt
            A[p2 + a, p1 + e] = -gtt
            A[p2 + a, p2 + e] = gtt
        A[p1 + a, p3 + a] = 1.0
        A[p2 + a, p3 + a] = 1.0
        k = fk[a]
        if k >= 0:
            A[p3 + a, k] = mu[k]
        else:
            b[p3 + a] = fb[a]
        A[p3 + a, p1 + a] = -1.0
        A[p3 + a, p2 + a] = -1.0
    for i in range(n):
        if not np.isfinite(b[i]):
            for k in range(m):
                lam[k] = np.nan
                xi[k] = np.nan
            return 0, LEMKE_NUMERICAL
    z = np.empty(n)
    pivots, status = _lemke_core(A, b, z, max_pivots)
    for i in range(nc):
        lam[nb + i] = z[i]
        lam[nb + nc + i] = 0.0
    for j in range(nx):
        lam[nb + 2 * nc + j] = 0.0
    for a in range(nf):
        lam[nb + fidx[a]] = z[p1 + a] - z[p2 + a]
    for i in range(nb):
        s = c[i]
        for j in range(nb, m):
            s += G[i, j] * lam[j]
        xi[i] = s  # c_B + G_BU lam_U
    for i in range(nb):
        s = 0.0
        for j in range(nb):
            s -= P[i, j] * xi[j]
        lam[i] = s
    res = natural_map_residual_planar_box(G, c, mu, n_bil, box, lam, xi)
    if status == LEMKE_SOLVED:
        cmax = 1.0
        for i in range(m):
            if abs(c[i]) > cmax:
                cmax = abs(c[i])
        if not res <= LEMKE_RESIDUAL_TOL * cmax:
            # e.g. inconsistent bilateral rows, or round-off beyond what the LCP check sees
            status = LEMKE_NUMERICAL
    return pivots, status


# ---------------------------------------------------------------------------
# the kernels of problems without box rows (the plain Signorini–Coulomb layout)
# ---------------------------------------------------------------------------
@njit(cache=True)
def natural_map_residual_planar(G, c, mu, n_bil, lam, xi):
    """:func:`natural_map_residual_planar_box` without box rows."""
    return natural_map_residual_planar_box(G, c, mu, n_bil, _NO_BOX, lam, xi)


@njit(cache=True)
def natural_map_residual_spatial(G, c, mu, n_bil, lam, xi):
    """:func:`natural_map_residual_spatial_box` without box rows."""
    return natural_map_residual_spatial_box(G, c, mu, n_bil, _NO_BOX, lam, xi)


@njit(cache=True)
def prox_planar(G, c, mu, n_bil, lam, xi, tol, max_iter):
    """:func:`prox_planar_box` without box rows."""
    return prox_planar_box(G, c, mu, n_bil, _NO_BOX, lam, xi, tol, max_iter)


@njit(cache=True)
def prox_spatial(G, c, mu, n_bil, lam, xi, tol, max_iter):
    """:func:`prox_spatial_box` without box rows."""
    return prox_spatial_box(G, c, mu, n_bil, _NO_BOX, lam, xi, tol, max_iter)


@njit(cache=True)
def lemke_planar(G, c, mu, n_bil, lam, xi, max_pivots):
    """:func:`lemke_planar_box` without box rows."""
    return lemke_planar_box(G, c, mu, n_bil, _NO_BOX, lam, xi, max_pivots)
