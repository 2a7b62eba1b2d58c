"""Compiled Moreau midpoint step for many equal disks in a box (the ``disk-pile`` scene).

Why a scene-local step: the engine's model lists its contact pairs up front and its step
assembles a dense Delassus matrix, which is right for a handful of contacts and wrong for
thousands whose partners change every step. This module keeps the engine's time-stepping
(Moreau midpoint, thesis (D.10)–(D.14), Newton impact law (D.16) with ``xi_N = gamma_N^E +
e gamma_N^A``, Coulomb friction (D.17)) and ``contact``'s sign law and natural-map residual,
but with

* a **uniform-grid broad phase** (cell = one diameter, counting sort, half stencil): each disk
  is tested only against disks in its own and four neighbouring cells, O(N) per step;
* a **sparse contact Jacobian** ``W`` (each contact touches at most two bodies: six entries per
  row) and the **diagonal blocks** of the Delassus matrix ``G = W^T M^{-1} W`` assembled per
  contact (for equal disks ``G_NT = 0``, ``G_NN = 2/m`` and ``G_TT = 2/m + 2 r^2/I`` between
  disks, ``1/m`` and ``1/m + r^2/I`` against a wall); the off-diagonal blocks of ``G`` are
  applied through ``W`` (``G lam = W^T (M^{-1} W lam)``), never stored;
* a **projected Gauss–Seidel** (the prox iteration of ``contact.kernels.prox_planar`` with
  ``r_i = 1/G_ii``, in body-velocity form) sweeping the contacts bottom-up (detection order),
  warm-started from the previous step's impulses of the same pair, and stopped only when the
  **exact** natural-map residual (velocities rebuilt from scratch, ``rho = 1``, the residual of
  ``contact.kernels.natural_map_residual_planar``) is ``<= tol`` (plain NSGS; the default
  solver accelerates these sweeps, :mod:`nsmb.studies.disk_pile.aa`; the time loop is
  :mod:`nsmb.studies.disk_pile.step`).

Per step: O(N + n_contacts * sweeps), no N x N array anywhere, no allocation.

Coordinates: ``q = (x_1, y_1, phi_1, ..., x_N, y_N, phi_N)``; floor ``y = 0``, walls
``x = +-width/2``; gravity ``-g`` along ``y``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from contact.kernels import lemke_planar

# partner codes of wall contacts (a disk-disk contact has the partner's index >= 0)
FLOOR, LEFT, RIGHT = -1, -2, -3
# step status codes, those of the engine's Trajectory.status (5: the contact buffer overflowed)
CONVERGED, MAX_ITER, NONFINITE, OVERFLOW = 0, 1, 2, 5
SLOTS = 12  # warm-start slots per disk (pairs it owns: <= 6 neighbours + walls)


def make_workspace(n: int, width: float, y_top: float, r: float,
                   capacity: int | None = None) -> dict[str, np.ndarray]:
    """Every array the step needs, allocated once (grid sized for ``[0, y_top]``)."""
    cs = 2.0 * r
    ncx = max(1, int(np.ceil(width / cs)))
    ncy = max(1, int(np.ceil(y_top / cs)) + 1)
    cap = capacity or 8 * n + 8
    f, i = np.float64, np.int64
    return {
        "grid": np.array([ncx, ncy], dtype=i),
        "cell_of": np.zeros(n, i), "cell_start": np.zeros(ncx * ncy + 1, i),
        "cursor": np.zeros(ncx * ncy + 1, i), "order": np.zeros(n, i),
        "xm": np.zeros(n, f), "ym": np.zeros(n, f),
        "ux": np.zeros(n, f), "uy": np.zeros(n, f), "uw": np.zeros(n, f),
        "fx": np.zeros(n, f), "fy": np.zeros(n, f), "fw": np.zeros(n, f),
        "ca": np.zeros(cap, i), "cb": np.zeros(cap, i),
        "nx": np.zeros(cap, f), "ny": np.zeros(cap, f), "gap": np.zeros(cap, f),
        "gpre": np.zeros(cap, f), "ln": np.zeros(cap, f), "lt": np.zeros(cap, f),
        "slot_b": np.full((n, SLOTS), -9, i), "slot_n": np.zeros((n, SLOTS), f),
        "slot_t": np.zeros((n, SLOTS), f), "slot_c": np.zeros(n, i),
    }


@njit(cache=True)
def _bin(xm, ym, n, x0, cs, ncx, ncy, cell_of, cell_start, cursor, order):
    """Counting sort of the disks into grid cells (row-major from the floor up)."""
    nc = ncx * ncy
    for c in range(nc + 1):
        cell_start[c] = 0
    for i in range(n):
        cx = int((xm[i] - x0) / cs)
        cy = int(ym[i] / cs) if ym[i] > 0.0 else 0
        cx = 0 if cx < 0 else (ncx - 1 if cx >= ncx else cx)
        cy = 0 if cy < 0 else (ncy - 1 if cy >= ncy else cy)
        c = cy * ncx + cx
        cell_of[i] = c
        cell_start[c + 1] += 1
    for c in range(nc):
        cell_start[c + 1] += cell_start[c]
    for c in range(nc + 1):
        cursor[c] = cell_start[c]
    for i in range(n):
        c = cell_of[i]
        order[cursor[c]] = i
        cursor[c] += 1


@njit(cache=True)
def _add(k, cap, a, b, nxv, nyv, gp, ca, cb, nx, ny, gap):
    if k < cap:
        ca[k] = a
        cb[k] = b
        nx[k] = nxv
        ny[k] = nyv
        gap[k] = gp
    return k + 1


@njit(cache=True)
def detect(xm, ym, n, r, half_w, ncx, ncy, cell_of, cell_start, cursor, order,
           ca, cb, nx, ny, gap):
    """Index set of the step (gap ``g_N(q_M) <= 0``, thesis (D.12)): walls, then grid pairs.

    Returns the number of contacts found (may exceed the capacity: then only the first
    ``capacity`` are stored and the caller flags the step). A pair ``(a, b)``, ``a < b``, has
    its normal from ``b`` to ``a``. The pair test is written out in the loop: as a called
    kernel (with the contact arrays as arguments) it made the detection 2.5-3.7x slower.
    """
    cap = ca.shape[0]
    cs = 2.0 * r
    d2max = 4.0 * r * r
    _bin(xm, ym, n, -half_w, cs, ncx, ncy, cell_of, cell_start, cursor, order)
    k = 0
    for s in range(n):
        i = order[s]
        g = ym[i] - r
        if g <= 0.0:
            k = _add(k, cap, i, FLOOR, 0.0, 1.0, g, ca, cb, nx, ny, gap)
        g = xm[i] + half_w - r
        if g <= 0.0:
            k = _add(k, cap, i, LEFT, 1.0, 0.0, g, ca, cb, nx, ny, gap)
        g = half_w - xm[i] - r
        if g <= 0.0:
            k = _add(k, cap, i, RIGHT, -1.0, 0.0, g, ca, cb, nx, ny, gap)
        c = cell_of[i]
        cx = c % ncx
        cy = c // ncx
        # the same cell (later entries only), then the half stencil (cx+1, cy),
        # (cx-1..cx+1, cy+1)
        for dc in range(5):
            if dc == 0:
                lo = s + 1
                hi = cell_start[c + 1]
            else:
                ex = cx + (1 if dc == 1 else dc - 3)
                ey = cy + (0 if dc == 1 else 1)
                if ex < 0 or ex >= ncx or ey >= ncy:
                    continue
                lo = cell_start[ey * ncx + ex]
                hi = cell_start[ey * ncx + ex + 1]
            for s2 in range(lo, hi):
                j = order[s2]
                a = i if i < j else j
                b = j if i < j else i
                dx = xm[a] - xm[b]
                dy = ym[a] - ym[b]
                d2 = dx * dx + dy * dy
                if d2 < d2max and d2 > 0.0:
                    d = np.sqrt(d2)
                    if k < cap:
                        ca[k] = a
                        cb[k] = b
                        nx[k] = dx / d
                        ny[k] = dy / d
                        gap[k] = d - 2.0 * r
                    k += 1
    return k


@njit(cache=True)
def _rel_vel(c, ca, cb, nx, ny, ux, uy, uw, r):
    """``(gamma_N, gamma_T)`` of contact ``c``: ``W_c^T u`` (tangent ``t = (-n_y, n_x)``)."""
    a = ca[c]
    b = cb[c]
    tx = -ny[c]
    ty = nx[c]
    if b >= 0:
        dvx = ux[a] - ux[b]
        dvy = uy[a] - uy[b]
        return nx[c] * dvx + ny[c] * dvy, tx * dvx + ty * dvy - r * (uw[a] + uw[b])
    return nx[c] * ux[a] + ny[c] * uy[a], tx * ux[a] + ty * uy[a] - r * uw[a]


@njit(cache=True)
def _apply(c, dn, dt, ca, cb, nx, ny, ux, uy, uw, inv_m, r_inv_i):
    """``u += M^{-1} W_c (dn, dt)``."""
    a = ca[c]
    b = cb[c]
    px = nx[c] * dn - ny[c] * dt
    py = ny[c] * dn + nx[c] * dt
    ux[a] += inv_m * px
    uy[a] += inv_m * py
    uw[a] -= r_inv_i * dt
    if b >= 0:
        ux[b] -= inv_m * px
        uy[b] -= inv_m * py
        uw[b] -= r_inv_i * dt


@njit(cache=True)
def rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, inv_m, r_inv_i):
    """``u = u_free + M^{-1} W lam`` from scratch (removes incremental round-off)."""
    n = ux.shape[0]
    for i in range(n):
        ux[i] = fx[i]
        uy[i] = fy[i]
        uw[i] = fw[i]
    for c in range(nc):
        _apply(c, ln[c], lt[c], ca, cb, nx, ny, ux, uy, uw, inv_m, r_inv_i)


@njit(cache=True)
def residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e):
    """Natural-map residual (``rho = 1``) of the step's law at ``(lam, u)``.

    ``max_c max(|lam_N - max(0, lam_N - xi_N)|, |lam_T - clip(lam_T - xi_T, +-mu lam_N^+)|)``
    with ``xi_N = gamma_N^E + e gamma_N^A``, ``xi_T = gamma_T^E`` (as
    ``contact.kernels.natural_map_residual_planar``); ``inf`` if anything is not finite.
    """
    res = 0.0
    for c in range(nc):
        gn, gt = _rel_vel(c, ca, cb, nx, ny, ux, uy, uw, r)
        res = law_residual(res, ln[c], lt[c], gn + e * gpre[c], gt, mu)
    if not np.isfinite(res):
        return np.inf
    return res


@njit(cache=True)
def law_residual(res, lam_n, lam_t, xi_n, xi_t, mu):
    """``max(res, |lam_N - max(0, lam_N - xi_N)|, |lam_T - clip(lam_T - xi_T, +-mu lam_N^+)|)``:
    one contact's natural-map term (``rho = 1``), shared by :func:`residual` and the ADMM
    solver's stop (a non-finite term propagates as in the loop it came from)."""
    v = lam_n - xi_n
    if v < 0.0:
        v = 0.0
    rr = abs(lam_n - v)
    if not (rr <= res):
        res = rr
    bnd = mu * lam_n if lam_n > 0.0 else 0.0
    v = lam_t - xi_t
    if v > bnd:
        v = bnd
    elif v < -bnd:
        v = -bnd
    rr = abs(lam_t - v)
    if not (rr <= res):
        res = rr
    return res


@njit(cache=True)
def sweep(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, inv_m, r_inv_i, r, mu, e, omega):
    """One bottom-up NSGS sweep (exact local solves, relaxation ``omega``); max change."""
    gnn_pair = 2.0 * inv_m
    gtt_pair = 2.0 * inv_m + 2.0 * r * r_inv_i
    gnn_wall = inv_m
    gtt_wall = inv_m + r * r_inv_i
    delta = 0.0
    for c in range(nc):
        gn, gt = _rel_vel(c, ca, cb, nx, ny, ux, uy, uw, r)
        if cb[c] >= 0:
            inn = omega / gnn_pair
            itt = omega / gtt_pair
        else:
            inn = omega / gnn_wall
            itt = omega / gtt_wall
        newn = ln[c] - inn * (gn + e * gpre[c])
        if newn < 0.0:
            newn = 0.0
        bnd = mu * newn
        newt = lt[c] - itt * gt
        if newt > bnd:
            newt = bnd
        elif newt < -bnd:
            newt = -bnd
        dn = newn - ln[c]
        dt = newt - lt[c]
        if dn != 0.0 or dt != 0.0:
            _apply(c, dn, dt, ca, cb, nx, ny, ux, uy, uw, inv_m, r_inv_i)
            ln[c] = newn
            lt[c] = newt
            ad = abs(dn) if abs(dn) > abs(dt) else abs(dt)
            if not (ad <= delta):
                delta = ad
    return delta


@njit(cache=True)
def pgs(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, m, inertia, r, mu, e,
        tol, max_iter, omega):
    """Projected Gauss–Seidel on the step's contact problem, exact-residual stop.

    ``ln, lt`` are the warm start in and the impulses out; ``ux, uy, uw`` hold ``u_E``. A sweep
    visits the contacts in detection order (bottom-up; alternating with top-down sweeps
    needed more sweeps, N = 30: 110 vs 76 mean). Each contact update is the exact local
    solve (the contact's own 2x2 block is diagonal, ``G_NT = 0``), relaxed by ``omega``
    (1 = plain NSGS). No relaxation-halving guard and no cold restart: on saved stalled
    steps those two made the sweeps stall at 1e-6..1e-4 (halving alpha slows the
    convergence it was meant to rescue, and the restart throws the warm start away), while
    plain NSGS converges on every step measured (Siconos' 2-D NSGS needs as many sweeps on
    the same dense problem; see ``tests/sweep/test_disk_pile.py``). When the largest
    impulse change of a sweep is ``< tol`` (at most every ``it/8`` sweeps) the exact
    residual is checked, and confirmed on velocities rebuilt from scratch.
    Returns ``(sweeps, status, residual)``.
    """
    inv_m = 1.0 / m
    r_inv_i = r / inertia
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, inv_m, r_inv_i)
    if nc == 0:
        return 0, CONVERGED, 0.0
    res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e)
    if res <= tol:
        return 0, CONVERGED, res
    alpha = omega
    it = 0
    next_check = 1
    while it < max_iter:
        it += 1
        delta = sweep(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, inv_m, r_inv_i, r, mu, e,
                      alpha)
        if not np.isfinite(delta):
            return it, NONFINITE, np.inf
        if delta < tol and it >= next_check:
            # exact check, at most every it/8 sweeps (in a slow tail delta < tol every sweep)
            next_check = it + 1 + it // 8
            res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e)
            if res <= tol:
                # confirm on velocities rebuilt from scratch (no incremental round-off)
                rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, inv_m,
                                 r_inv_i)
                res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e)
                if res <= tol:
                    return it, CONVERGED, res
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, inv_m, r_inv_i)
    res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e)
    return it, (CONVERGED if res <= tol else MAX_ITER), res


@njit(cache=True)
def _jrow(c, body, ca, cb, nx, ny, r):
    """Rows ``(W_N, W_T)`` of contact ``c`` restricted to ``body`` (3 entries each)."""
    sg = 1.0 if ca[c] == body else -1.0
    return (sg * nx[c], sg * ny[c], 0.0), (-sg * ny[c], sg * nx[c], -r)


@njit(cache=True)
def dense_problem(nc, ca, cb, nx, ny, gpre, fx, fy, fw, m, inertia, r, e):
    """Dense ``G = W^T M^{-1} W`` and ``c = W^T u_free + e [gamma_N^A; 0]`` (``contact``
    ordering ``[normals, tangents]``), for the Lemke fallback of small unconverged steps."""
    mi = (1.0 / m, 1.0 / m, 1.0 / inertia)
    G = np.zeros((2 * nc, 2 * nc))
    cvec = np.zeros(2 * nc)
    ux = fx.copy()
    uy = fy.copy()
    uw = fw.copy()
    for c in range(nc):
        gn, gt = _rel_vel(c, ca, cb, nx, ny, ux, uy, uw, r)
        cvec[c] = gn + e * gpre[c]
        cvec[nc + c] = gt
    for c in range(nc):
        for d in range(c, nc):
            for body in (ca[c], cb[c]):
                if body < 0 or (body != ca[d] and body != cb[d]):
                    continue
                nc_, tc = _jrow(c, body, ca, cb, nx, ny, r)
                nd, td = _jrow(d, body, ca, cb, nx, ny, r)
                for ii in range(3):
                    G[c, d] += nc_[ii] * mi[ii] * nd[ii]
                    G[c, nc + d] += nc_[ii] * mi[ii] * td[ii]
                    G[nc + c, d] += tc[ii] * mi[ii] * nd[ii]
                    G[nc + c, nc + d] += tc[ii] * mi[ii] * td[ii]
            if d != c:
                G[d, c] = G[c, d]
                G[nc + d, c] = G[c, nc + d]
                G[d, nc + c] = G[nc + c, d]
                G[nc + d, nc + c] = G[nc + c, nc + d]
    return G, cvec


@njit(cache=True)
def lemke_fallback(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, m, inertia, r,
                   mu, e, tol):
    """Solve the step's problem densely with ``contact.kernels.lemke_planar`` (allocates).

    Used only when the sweeps did not converge and ``nc`` is small; the result is accepted
    only if its exact residual is ``<= tol``. Returns ``(status, residual)``.
    """
    G, cvec = dense_problem(nc, ca, cb, nx, ny, gpre, fx, fy, fw, m, inertia, r, e)
    lam = np.zeros(2 * nc)
    xi = np.zeros(2 * nc)
    muv = np.full(nc, mu)
    _, st = lemke_planar(G, cvec, muv, 0, lam, xi, 50 * (2 * nc + 10))
    if st != 0:
        return MAX_ITER, np.inf
    old_n = ln[:nc].copy()
    old_t = lt[:nc].copy()
    for c in range(nc):
        ln[c] = lam[c]
        lt[c] = lam[nc + c]
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, 1.0 / m, r / inertia)
    res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e)
    if res <= tol:
        return CONVERGED, res
    for c in range(nc):
        ln[c] = old_n[c]
        lt[c] = old_t[c]
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, 1.0 / m, r / inertia)
    return MAX_ITER, residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e)


@njit(cache=True)
def _warm(nc, ca, cb, ln, lt, slot_b, slot_n, slot_t, slot_c):
    """Impulses of the same (disk, partner) pair at the previous step, else zero."""
    for c in range(nc):
        a = ca[c]
        b = cb[c]
        ln[c] = 0.0
        lt[c] = 0.0
        for s in range(slot_c[a]):
            if slot_b[a, s] == b:
                ln[c] = slot_n[a, s]
                lt[c] = slot_t[a, s]
                break


@njit(cache=True)
def _store(nc, ca, cb, ln, lt, slot_b, slot_n, slot_t, slot_c):
    for i in range(slot_c.shape[0]):
        slot_c[i] = 0
    for c in range(nc):
        a = ca[c]
        s = slot_c[a]
        if s < slot_b.shape[1]:
            slot_b[a, s] = cb[c]
            slot_n[a, s] = ln[c]
            slot_t[a, s] = lt[c]
            slot_c[a] = s + 1
