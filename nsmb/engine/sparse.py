"""The engine's sparse path: many rigid disks in contact (:class:`nsmb.model.ContactGroup`).

A dense step problem lists its contact pairs up front and assembles ``G = Wᵀ M⁻¹ W``: right for
a handful of contacts, wrong for thousands whose partners change every step. A model with a
contact group runs the loop's ``SPARSE`` specialisation (:mod:`nsmb.engine`), the same Moreau
midpoint step (thesis (D.10)–(D.14); Newton's law (D.16) ``ξ_N = γ_N^E + e γ_N^A``, Coulomb
(D.17)), with a **uniform-grid broad phase** (cell = the largest diameter, counting sort, half
stencil: O(N) per step; each disk also meets the group's half-planes), a **sparse** ``W`` (a
contact touches at most two bodies, each ``M = diag(m, m, I)``: the per-contact diagonal blocks
``G_NN = Σ 1/m``, ``G_TT = Σ (1/m + r²/I)``, ``G_NT = 0``, the rest applied through ``W``,
never stored) and **NSGS** (:func:`pgs`: the prox iteration of ``contact.kernels.prox_planar``
with ``r_i = 1/G_ii`` in body-velocity form, contacts in detection order, warm-started from the
same pair's impulses of the previous step, optionally Anderson-accelerated, :func:`nsgs_aa`),
stopped only when the **exact** natural-map residual (``ρ = 1``, velocities rebuilt from
scratch) is ``<= tol``; a small index set left unconverged goes to the dense Lemke fallback.
Per step O(N + contacts · sweeps), no N × N array, no allocation but the fallback's.

``bd`` (n, 4): ``1/m, 1/I, r/I, r`` per disk, or the tuple of the four for a group of equal
disks: the kernels compile for each (:func:`_p`), and equal disks keep them in registers
(the per-disk loads make a sweep about 3 times slower). A contact ``(a, b)``, ``a < b``, has
its normal from ``b`` to ``a``; ``b = -1 - j`` is the group's half-plane ``j``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from contact.kernels import lemke_planar
from nsmb.engine.options import (
    METHOD_LEMKE,
    METHOD_PROX,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_OVERFLOW,
    STATUS_UNCONVERGED,
)

CONVERGED, MAX_ITER, NONFINITE = STATUS_OK, STATUS_UNCONVERGED, STATUS_NONFINITE
SLOTS = 12  # warm-start slots per disk (the pairs it owns: <= 6 neighbours + planes)
_CHECK = 4  # Anderson: iterations between exact residual checks
_GUARD = 10.0  # residual above _GUARD * best: drop the history (restart the acceleration)
_REG = 1e-10  # Tikhonov term relative to the trace of the Gram matrix
_STALL = 25  # checks without a 1 % gain on the best residual: drop the history
_BUDGET = 2000  # accelerated iterations before falling back to plain NSGS


#: the fields of :class:`SparseWork`
SPARSE_FIELDS = ("gf gi cell_of cell_start cursor order xm ym ux uy uw fx fy fw ca cb nx ny gap "
                 "gpre ln lt dg slot_b slot_n slot_t slot_c aa_x aa_g aa_f aa_dg aa_df aa_h "
                 "aa_l aa_b aa_gam").split()
SparseWork = NamedTuple("SparseWork", [(f, np.ndarray) for f in SPARSE_FIELDS])
SparseWork.__doc__ = """Every array of the sparse step, allocated once (:func:`make_sparse_work`).

``gf = (x0, y0, cell, largest gap_tol)``, ``gi = (ncx, ncy)``: the broad-phase grid;
``cell_of .. order``: its counting sort; ``xm, ym``: the disks' midpoints; ``ux, uy, uw``,
``fx, fy, fw``: their velocities and free velocities; ``ca, cb, nx, ny, gap, gpre, ln, lt``
(capacity): the step's contacts, ``γ_N^A``, impulses and ``dg`` (capacity, 2) the sweeps'
``ω / G_NN, ω / G_TT``; ``slot_*``: each disk's pairs and
impulses of the previous step (the warm start); ``aa_*``: the Anderson buffers (first
dimension the memory, 0 = plain NSGS).
"""


def make_sparse_work(fm, q: np.ndarray, aa_mem: int = 0, capacity: int | None = None,
                     gap_tol: float = 0.0) -> SparseWork:
    """The sparse work of flat model ``fm`` (with a contact group) at state ``q``: the grid
    (cell ``2 r_max + gap_tol``, the largest activation gap of the runs) covers the group's
    ``grid`` box, by default the disks' bounding box at ``q`` (a disk outside is binned into
    the nearest edge cell); ``capacity``: contacts per step (default ``8 n + 8``; a step
    finding more is flagged, ``STATUS_OVERFLOW``)."""
    n = fm.cg_off.shape[0]
    if n == 0 or isinstance(aa_mem, bool) or not isinstance(aa_mem, int | np.integer) \
            or aa_mem < 0:
        raise ValueError(f"fm must have a contact group and aa_mem be an integer >= 0, got "
                         f"{n} group disks and aa_mem={aa_mem!r}")
    rad = fm.cg_bd[:, 3]
    cs = 2.0 * float(rad.max()) + float(gap_tol)
    x0, y0, x1, y1 = (float(v) for v in fm.cg_par[2:6])
    if not np.isfinite(x0):
        x, y = q[fm.cg_off], q[fm.cg_off + 1]
        x0, y0 = float((x - rad).min()), float((y - rad).min())
        x1, y1 = float((x + rad).max()), float((y + rad).max())
    ncx = max(1, int(np.ceil((x1 - x0) / cs)))
    ncy = max(1, int(np.ceil((y1 - y0) / cs)) + 1)
    cap = capacity or 8 * n + 8
    f, i, z = np.float64, np.int64, np.zeros
    m2 = 2 * cap
    return SparseWork(
        gf=np.array([x0, y0, cs, gap_tol]), gi=np.array([ncx, ncy], dtype=i),
        cell_of=z(n, i), cell_start=z(ncx * ncy + 1, i), cursor=z(ncx * ncy + 1, i),
        order=z(n, i), xm=z(n), ym=z(n), ux=z(n), uy=z(n), uw=z(n), fx=z(n), fy=z(n),
        fw=z(n), ca=z(cap, i), cb=z(cap, i), nx=z(cap), ny=z(cap), gap=z(cap), gpre=z(cap),
        ln=z(cap), lt=z(cap), dg=z((cap, 2)), slot_b=np.full((n, SLOTS), -(2 ** 62), i),
        slot_n=z((n, SLOTS)), slot_t=z((n, SLOTS)), slot_c=z(n, i),
        aa_x=z(m2, f), aa_g=z(m2, f), aa_f=z(m2, f), aa_dg=z((aa_mem, m2)),
        aa_df=z((aa_mem, m2)), aa_h=z((aa_mem, aa_mem)), aa_l=z((aa_mem, aa_mem)),
        aa_b=z(aa_mem), aa_gam=z(aa_mem))


def _p(bd, a, k):
    """Property ``k`` of disk ``a``: ``bd[a, k]``, or ``bd[k]`` for equal disks (a tuple)."""


@overload(_p, inline="always", prefer_literal=True)
def _p_compiled(bd, a, k):
    if isinstance(bd, types.BaseTuple):
        kv = k.literal_value  # a constant index: the tuple's field, no load
        return lambda bd, a, k: bd[kv]
    return lambda bd, a, k: bd[a, k]


# --------------------------------------------------------------------------- the step
@njit(cache=True)
def step(off, bd, pl_p, pl_n, mu, e, sw, qM, u_A, u_E, gap_tol, tol, max_iter, omega, k0,
         lemke_max):
    """Steps 3.–5. of the midpoint step for the group: the index set ``g_N(q_M) <= gap_tol``
    (``off``: each disk's coordinate offset; ``pl_p, pl_n``: the planes' points and normals),
    ``max_iter`` sweeps at most (plain NSGS, or ``k0`` plain ones then Anderson), the Lemke
    fallback for at most ``lemke_max`` contacts, ``u_E = u_free + M⁻¹ W Λ`` (``u_E`` holds
    ``u_free`` on entry). Returns ``(contacts, largest max(0, -g_N(q_M)), sweeps, residual,
    status, method)``."""
    n = off.shape[0]
    xm, ym, ux, uy, uw, fx, fy, fw = sw.xm, sw.ym, sw.ux, sw.uy, sw.uw, sw.fx, sw.fy, sw.fw
    ca, cb, nx, ny, gap, gpre, ln, lt = sw.ca, sw.cb, sw.nx, sw.ny, sw.gap, sw.gpre, sw.ln, sw.lt
    for i in range(n):
        o = off[i]
        xm[i] = qM[o]
        ym[i] = qM[o + 1]
        fx[i] = u_E[o]
        fy[i] = u_E[o + 1]
        fw[i] = u_E[o + 2]
        ux[i] = u_A[o]
        uy[i] = u_A[o + 1]
        uw[i] = u_A[o + 2]
    found = detect(xm, ym, n, bd, pl_p, pl_n, gap_tol, sw.gf[0], sw.gf[1], sw.gf[2], sw.gi[0],
                   sw.gi[1], sw.cell_of, sw.cell_start, sw.cursor, sw.order, ca, cb, nx, ny,
                   gap)
    cap = ca.shape[0]
    nc = found if found < cap else cap
    pen = 0.0
    for c in range(nc):
        if -gap[c] > pen:
            pen = -gap[c]
    # pre-impact normal velocities gamma_N^A = W_N^T u_A (u_A in ux, uy, uw)
    for c in range(nc):
        gn, _ = _rel_vel(c, ca, cb, nx, ny, ux, uy, uw, bd)
        gpre[c] = gn
    _warm(nc, ca, cb, ln, lt, sw.slot_b, sw.slot_n, sw.slot_t, sw.slot_c)
    if sw.aa_dg.shape[0] == 0:
        its, st, res = pgs(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, bd, mu,
                           e, tol, max_iter, omega, sw.dg)
    else:
        its, st, res = nsgs_aa(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, bd,
                               mu, e, tol, max_iter, omega, k0, sw.aa_x, sw.aa_g, sw.aa_f,
                               sw.aa_dg, sw.aa_df, sw.aa_h, sw.aa_l, sw.aa_b, sw.aa_gam, sw.dg)
    meth = METHOD_PROX
    if st == MAX_ITER and nc <= lemke_max:
        st, res = lemke_fallback(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, bd,
                                 mu, e, tol)
        meth = METHOD_LEMKE
    if found > cap:
        st = STATUS_OVERFLOW
    _store(nc, ca, cb, ln, lt, sw.slot_b, sw.slot_n, sw.slot_t, sw.slot_c)
    for i in range(n):
        o = off[i]
        u_E[o] = ux[i]
        u_E[o + 1] = uy[i]
        u_E[o + 2] = uw[i]
    return nc, pen, its, res, st, meth


# --------------------------------------------------------------------------- broad phase
@njit(cache=True)
def _bin(xm, ym, n, x0, y0, cs, ncx, ncy, cell_of, cell_start, cursor, order):
    """Counting sort of the disks into grid cells (row-major from the bottom up)."""
    nc = ncx * ncy
    for c in range(nc + 1):
        cell_start[c] = 0
    for i in range(n):
        cx = int((xm[i] - x0) / cs)
        cy = int((ym[i] - y0) / cs) if ym[i] - y0 > 0.0 else 0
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
def detect(xm, ym, n, bd, pl_p, pl_n, gap_tol, x0, y0, cs, ncx, ncy, cell_of, cell_start,
           cursor, order, ca, cb, nx, ny, gap):
    """Index set of the step (``g_N(q_M) <= gap_tol``, thesis (D.12); a disk pair: its
    centre distance ``< r_a + r_b + gap_tol``): planes, then grid pairs (``gap_tol`` below a
    cell's width ``cs``).

    Returns the number of contacts found (may exceed the capacity: then only the first
    ``capacity`` are stored and the caller flags the step). The pair test is written out in
    the loop: as a called kernel (with the contact arrays as arguments) it made the detection
    2.5-3.7x slower.
    """
    cap = ca.shape[0]
    n_pl = pl_p.shape[0]
    _bin(xm, ym, n, x0, y0, cs, ncx, ncy, cell_of, cell_start, cursor, order)
    k = 0
    for s in range(n):
        i = order[s]
        ri = _p(bd, i, 3)
        for j in range(n_pl):
            g = (pl_n[j, 0] * (xm[i] - pl_p[j, 0]) + pl_n[j, 1] * (ym[i] - pl_p[j, 1])) - ri
            if g <= gap_tol:
                if k < cap:
                    ca[k] = i
                    cb[k] = -1 - j
                    nx[k] = pl_n[j, 0]
                    ny[k] = pl_n[j, 1]
                    gap[k] = g
                k += 1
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
                rab = ri + _p(bd, j, 3)
                rg = rab + gap_tol
                if d2 < rg * rg and d2 > 0.0:
                    d = np.sqrt(d2)
                    if k < cap:
                        ca[k] = a
                        cb[k] = b
                        nx[k] = dx / d
                        ny[k] = dy / d
                        gap[k] = d - rab
                    k += 1
    return k


# --------------------------------------------------------------------------- solvers
@njit(cache=True)
def _rel_vel(c, ca, cb, nx, ny, ux, uy, uw, bd):
    """``(γ_N, γ_T)`` of contact ``c``: ``W_cᵀ u`` (tangent ``t = (-n_y, n_x)``)."""
    a = ca[c]
    b = cb[c]
    tx = -ny[c]
    ty = nx[c]
    ra = _p(bd, a, 3)
    if b >= 0:
        dvx = ux[a] - ux[b]
        dvy = uy[a] - uy[b]
        rb = _p(bd, b, 3)
        if ra == rb:
            return nx[c] * dvx + ny[c] * dvy, tx * dvx + ty * dvy - ra * (uw[a] + uw[b])
        return nx[c] * dvx + ny[c] * dvy, tx * dvx + ty * dvy - (ra * uw[a] + rb * uw[b])
    return nx[c] * ux[a] + ny[c] * uy[a], tx * ux[a] + ty * uy[a] - ra * uw[a]


@njit(cache=True)
def _apply(c, dn, dt, ca, cb, nx, ny, ux, uy, uw, bd):
    """``u += M⁻¹ W_c (dn, dt)``."""
    a = ca[c]
    b = cb[c]
    px = nx[c] * dn - ny[c] * dt
    py = ny[c] * dn + nx[c] * dt
    ux[a] += _p(bd, a, 0) * px
    uy[a] += _p(bd, a, 0) * py
    uw[a] -= _p(bd, a, 2) * dt
    if b >= 0:
        ux[b] -= _p(bd, b, 0) * px
        uy[b] -= _p(bd, b, 0) * py
        uw[b] -= _p(bd, b, 2) * dt


@njit(cache=True)
def rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd):
    """``u = u_free + M⁻¹ W λ`` from scratch (removes incremental round-off)."""
    for i in range(ux.shape[0]):
        ux[i] = fx[i]
        uy[i] = fy[i]
        uw[i] = fw[i]
    for c in range(nc):
        _apply(c, ln[c], lt[c], ca, cb, nx, ny, ux, uy, uw, bd)


@njit(cache=True)
def residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e):
    """Natural-map residual (``ρ = 1``) of the step's law at ``(λ, u)``.

    ``max_c max(|λ_N - max(0, λ_N - ξ_N)|, |λ_T - clip(λ_T - ξ_T, ±μ λ_N^+)|)`` with
    ``ξ_N = γ_N^E + e γ_N^A``, ``ξ_T = γ_T^E`` (as
    ``contact.kernels.natural_map_residual_planar``); ``inf`` if anything is not finite.
    """
    res = 0.0
    for c in range(nc):
        gn, gt = _rel_vel(c, ca, cb, nx, ny, ux, uy, uw, bd)
        res = law_residual(res, ln[c], lt[c], gn + e * gpre[c], gt, mu)
    if not np.isfinite(res):
        return np.inf
    return res


@njit(cache=True)
def law_residual(res, lam_n, lam_t, xi_n, xi_t, mu):
    """``max(res, |λ_N - max(0, λ_N - ξ_N)|, |λ_T - clip(λ_T - ξ_T, ±μ λ_N^+)|)``: one
    contact's natural-map term (``ρ = 1``; a non-finite term propagates)."""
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
def local_inverse(nc, ca, cb, bd, omega, dg):
    """``dg[c] = (ω / G_NN, ω / G_TT)`` of each contact's diagonal block (:func:`sweep`)."""
    for c in range(nc):
        a = ca[c]
        b = cb[c]
        gnn = _p(bd, a, 0)
        gtt = _p(bd, a, 0) + _p(bd, a, 3) * _p(bd, a, 2)
        if b >= 0:
            gnn += _p(bd, b, 0)
            gtt += _p(bd, b, 0) + _p(bd, b, 3) * _p(bd, b, 2)
        dg[c, 0] = omega / gnn
        dg[c, 1] = omega / gtt


@njit(cache=True)
def sweep(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e, dg):
    """One NSGS sweep in contact order (exact local solves, ``dg`` of
    :func:`local_inverse`); returns the largest impulse change."""
    delta = 0.0
    for c in range(nc):
        gn, gt = _rel_vel(c, ca, cb, nx, ny, ux, uy, uw, bd)
        newn = ln[c] - dg[c, 0] * (gn + e * gpre[c])
        if newn < 0.0:
            newn = 0.0
        bnd = mu * newn
        newt = lt[c] - dg[c, 1] * gt
        if newt > bnd:
            newt = bnd
        elif newt < -bnd:
            newt = -bnd
        dn = newn - ln[c]
        dt = newt - lt[c]
        if dn != 0.0 or dt != 0.0:
            _apply(c, dn, dt, ca, cb, nx, ny, ux, uy, uw, bd)
            ln[c] = newn
            lt[c] = newt
            ad = abs(dn) if abs(dn) > abs(dt) else abs(dt)
            if not (ad <= delta):
                delta = ad
    return delta


@njit(cache=True)
def pgs(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, bd, mu, e, tol, max_iter,
        omega, dg):
    """Plain NSGS from the warm start ``ln, lt`` with the exact-residual stop.

    Why plain: the hexagonal pile is hyperstatic (``G`` rank deficient); a relaxation-halving
    guard and a cold restart stall at 1e-6..1e-4, while plain NSGS converges on every step
    measured (Siconos' 2-D NSGS needs as many sweeps on the same dense problem). When the
    largest impulse change of a sweep is ``< tol`` (at most every ``it/8`` sweeps) the exact
    residual is checked, and confirmed on velocities rebuilt from scratch.
    ``dg`` (at least ``(nc, 2)``): scratch for :func:`local_inverse`. Returns ``(sweeps,
    status, residual)``.
    """
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd)
    if nc == 0:
        return 0, CONVERGED, 0.0
    local_inverse(nc, ca, cb, bd, omega, dg)
    res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e)
    if res <= tol:
        return 0, CONVERGED, res
    it = 0
    next_check = 1
    while it < max_iter:
        it += 1
        delta = sweep(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e, dg)
        if not np.isfinite(delta):
            return it, NONFINITE, np.inf
        if delta < tol and it >= next_check:
            # exact check, at most every it/8 sweeps (in a slow tail delta < tol every sweep)
            next_check = it + 1 + it // 8
            res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e)
            if res <= tol:
                # confirm on velocities rebuilt from scratch (no incremental round-off)
                rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd)
                res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e)
                if res <= tol:
                    return it, CONVERGED, res
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd)
    res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e)
    return it, (CONVERGED if res <= tol else MAX_ITER), res


@njit(cache=True)
def _solve_gamma(k, H, L, b, gam):
    """``gam[:k] = (H + reg tr(H) I)⁻¹ b`` by Cholesky (``L`` scratch); False if singular."""
    tr = 0.0
    for i in range(k):
        tr += H[i, i]
    if not (tr > 0.0):
        return False
    reg = _REG * tr
    for i in range(k):
        for j in range(i + 1):
            s = H[i, j] + (reg if i == j else 0.0)
            for q in range(j):
                s -= L[i, q] * L[j, q]
            if i == j:
                if not (s > 0.0):
                    return False
                L[i, i] = np.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    for i in range(k):
        s = b[i]
        for q in range(i):
            s -= L[i, q] * gam[q]
        gam[i] = s / L[i, i]
    for i in range(k - 1, -1, -1):
        s = gam[i]
        for q in range(i + 1, k):
            s -= L[q, i] * gam[q]
        gam[i] = s / L[i, i]
    return True


@njit(cache=True)
def nsgs_aa(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, bd, mu, e, tol,
            max_iter, omega, k0, aa_x, aa_g, aa_f, aa_dg, aa_df, aa_h, aa_l, aa_b, aa_gam, dg):
    """NSGS (``k0`` plain sweeps) then Anderson-accelerated NSGS, exact-residual stop.

    On the hyperstatic pile plain NSGS converges, once the contacts stick, by a slow drift
    through the near null space of ``G`` (10³..10⁵ sweeps on the hard steps); near the solution
    the sweep is a fixed-point map ``λ -> g(λ)`` with a few eigenvalues close to 1, what
    Anderson acceleration (type II, ``mem = aa_dg.shape[0]`` differences) removes:
    ``x = P(g - dG γ)``, ``γ = argmin ||f - dF γ||`` (``f = g - x``, a relative Tikhonov term),
    ``P`` the projection on the friction cones. The exact residual every ``_CHECK`` iterations
    drops the history when above ``_GUARD`` times the best or stalled ``_STALL`` checks; after
    ``_BUDGET`` accelerated iterations plain NSGS finishes. Arguments and result as
    :func:`pgs`, plus ``k0`` and the buffers.
    """
    mem = aa_dg.shape[0]
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd)
    if nc == 0:
        return 0, CONVERGED, 0.0
    res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e)
    if res <= tol:
        return 0, CONVERGED, res
    local_inverse(nc, ca, cb, bd, omega, dg)
    it = 0
    # plain NSGS first: most steps converge in a few warm-started sweeps
    while it < max_iter and it < k0:
        it += 1
        delta = sweep(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e, dg)
        if not np.isfinite(delta):
            return it, NONFINITE, np.inf
        if delta < tol:
            res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e)
            if res <= tol:
                break
    n2 = 2 * nc
    best = np.inf
    stall = 0
    count = 0  # differences stored (<= mem)
    head = 0  # ring slot of the next difference
    have_last = False
    while it < max_iter:
        if it >= k0 + _BUDGET:  # robust tail: plain NSGS converged on every step measured
            its, st, res = pgs(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, bd,
                               mu, e, tol, max_iter - it, omega, dg)
            return it + its, st, res
        rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd)
        res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e)
        if res <= tol:
            return it, CONVERGED, res
        if not np.isfinite(res):
            return it, NONFINITE, np.inf
        stall = stall + 1 if res > 0.99 * best else 0
        if res > _GUARD * best or stall > _STALL:  # astray or stalled: restart from g
            for c in range(nc):
                ln[c] = aa_g[2 * c]
                lt[c] = aa_g[2 * c + 1]
            rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd)
            count = 0
            head = 0
            have_last = False
            best = np.inf
            stall = 0
        elif res < best:
            best = res
        for _ in range(_CHECK):
            if it >= max_iter:
                break
            it += 1
            for c in range(nc):
                aa_x[2 * c] = ln[c]
                aa_x[2 * c + 1] = lt[c]
            delta = sweep(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e, dg)
            if not np.isfinite(delta):
                return it, NONFINITE, np.inf
            # new difference column dG = g - g_last, dF = f - f_last at the ring head
            for c in range(nc):
                g0 = ln[c]
                g1 = lt[c]
                f0 = g0 - aa_x[2 * c]
                f1 = g1 - aa_x[2 * c + 1]
                if have_last:
                    aa_dg[head, 2 * c] = g0 - aa_g[2 * c]
                    aa_dg[head, 2 * c + 1] = g1 - aa_g[2 * c + 1]
                    aa_df[head, 2 * c] = f0 - aa_f[2 * c]
                    aa_df[head, 2 * c + 1] = f1 - aa_f[2 * c + 1]
                aa_g[2 * c] = g0
                aa_g[2 * c + 1] = g1
                aa_f[2 * c] = f0
                aa_f[2 * c + 1] = f1
            if not have_last:
                have_last = True
                continue
            if count < mem:
                count += 1
            for j in range(count):
                s = 0.0
                for i in range(n2):
                    s += aa_df[head, i] * aa_df[j, i]
                aa_h[head, j] = s
                aa_h[j, head] = s
            head = (head + 1) % mem
            # gamma over the stored slots (order irrelevant for the least squares)
            for j in range(count):
                s = 0.0
                for i in range(n2):
                    s += aa_df[j, i] * aa_f[i]
                aa_b[j] = s
            if not _solve_gamma(count, aa_h, aa_l, aa_b, aa_gam):
                count = 0
                head = 0
                continue  # keep the plain sweep
            for c in range(nc):
                v0 = aa_g[2 * c]
                v1 = aa_g[2 * c + 1]
                for j in range(count):
                    v0 -= aa_gam[j] * aa_dg[j, 2 * c]
                    v1 -= aa_gam[j] * aa_dg[j, 2 * c + 1]
                if v0 < 0.0:
                    v0 = 0.0
                bnd = mu * v0
                if v1 > bnd:
                    v1 = bnd
                elif v1 < -bnd:
                    v1 = -bnd
                ln[c] = v0
                lt[c] = v1
            rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd)
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd)
    res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e)
    return it, (CONVERGED if res <= tol else MAX_ITER), res


@njit(cache=True)
def _jrow(c, body, ca, cb, nx, ny, bd):
    """Rows ``(W_N, W_T)`` of contact ``c`` restricted to ``body`` (3 entries each)."""
    sg = 1.0 if ca[c] == body else -1.0
    return (sg * nx[c], sg * ny[c], 0.0), (-sg * ny[c], sg * nx[c], -_p(bd, body, 3))


@njit(cache=True)
def dense_problem(nc, ca, cb, nx, ny, gpre, fx, fy, fw, bd, e):
    """Dense ``G = Wᵀ M⁻¹ W`` and ``c = Wᵀ u_free + e [γ_N^A; 0]`` (``contact`` ordering
    ``[normals, tangents]``), for the Lemke fallback of small unconverged steps."""
    G = np.zeros((2 * nc, 2 * nc))
    cvec = np.zeros(2 * nc)
    ux = fx.copy()
    uy = fy.copy()
    uw = fw.copy()
    for c in range(nc):
        gn, gt = _rel_vel(c, ca, cb, nx, ny, ux, uy, uw, bd)
        cvec[c] = gn + e * gpre[c]
        cvec[nc + c] = gt
    for c in range(nc):
        for d in range(c, nc):
            for body in (ca[c], cb[c]):
                if body < 0 or (body != ca[d] and body != cb[d]):
                    continue
                mi = (_p(bd, body, 0), _p(bd, body, 0), _p(bd, body, 1))
                nc_, tc = _jrow(c, body, ca, cb, nx, ny, bd)
                nd, td = _jrow(d, body, ca, cb, nx, ny, bd)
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
def lemke_fallback(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, bd, mu, e, tol):
    """Solve the step's problem densely with ``contact.kernels.lemke_planar`` (allocates).

    Used only when the sweeps did not converge and ``nc`` is small; the result is accepted
    only if its exact residual is ``<= tol``. Returns ``(status, residual)``.
    """
    G, cvec = dense_problem(nc, ca, cb, nx, ny, gpre, fx, fy, fw, bd, e)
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
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd)
    res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e)
    if res <= tol:
        return CONVERGED, res
    for c in range(nc):
        ln[c] = old_n[c]
        lt[c] = old_t[c]
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, bd)
    return MAX_ITER, residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, bd, mu, e)


# --------------------------------------------------------------------------- warm start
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
