"""Anderson-accelerated NSGS for the ``disk-pile`` step (compiled, allocation-free).

Why: on the hyperstatic pile (hexagonal packing: ~6 contact rows per 3 dofs, ``G`` rank
deficient) plain NSGS converges on every step but, once the contacts stick, by a slow drift
of the impulses through the (near) null space of ``G`` -- 10^3..10^5 sweeps on the hard
steps (Siconos' 2-D NSGS needs as many on the same dense problem). Near the solution the
sweep is a fixed-point map ``lam -> g(lam)`` that is linear for a fixed sticking / sliding /
open pattern, with a few eigenvalues close to 1: the case Anderson acceleration (type II,
``mem`` differences) removes.

Per iteration: one NSGS sweep ``g = g(x)``, ``f = g - x``; the new iterate is
``x = P(g - dG gamma)`` with ``gamma = argmin ||f - dF gamma||`` over the last ``mem``
differences (normal equations with a relative Tikhonov term, Cholesky on ``mem x mem``), ``P``
the projection on the friction cones (``lam_N >= 0``, ``|lam_T| <= mu lam_N``), the velocity
rebuilt from scratch. Safeguard: every ``_CHECK`` iterations the exact natural-map residual
(``rho = 1``) is computed; if it exceeds ``_GUARD`` times the best so far, the history is
dropped and the iteration continues from the plain sweep ``g``. Stops only when that exact
residual is ``<= tol`` (as :func:`~nsmb.studies.disk_pile.kernels.pgs`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from nsmb.studies.disk_pile.kernels import (
    CONVERGED,
    MAX_ITER,
    NONFINITE,
    pgs,
    rebuild_velocity,
    residual,
    sweep,
)

_CHECK = 4  # iterations between exact residual checks
_GUARD = 10.0  # residual above _GUARD * best: drop the history (restart the acceleration)
_REG = 1e-10  # Tikhonov term relative to the trace of the Gram matrix
_STALL = 25  # checks without a 1 % gain on the best residual: drop the history
_BUDGET = 2000  # accelerated iterations before falling back to plain NSGS


# the buffers of nsgs_aa, in its argument order
AA_KEYS = ("aa_x", "aa_g", "aa_f", "aa_dg", "aa_df", "aa_h", "aa_l", "aa_b", "aa_gam")


def make_aa_workspace(cap: int, mem: int) -> dict[str, np.ndarray]:
    """Buffers of :func:`nsgs_aa` for up to ``cap`` contacts and ``mem`` differences."""
    f = np.float64
    m2 = 2 * cap
    return {"aa_x": np.zeros(m2, f), "aa_g": np.zeros(m2, f), "aa_f": np.zeros(m2, f),
            "aa_dg": np.zeros((mem, m2), f), "aa_df": np.zeros((mem, m2), f),
            "aa_h": np.zeros((mem, mem), f), "aa_l": np.zeros((mem, mem), f),
            "aa_b": np.zeros(mem, f), "aa_gam": np.zeros(mem, f)}


@njit(cache=True)
def _solve_gamma(k, H, L, b, gam):
    """``gam[:k] = (H + reg tr(H) I)^-1 b`` by Cholesky (``L`` scratch); False if singular."""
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
def nsgs_aa(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, m, inertia, r, mu, e,
            tol, max_iter, omega, k0, aa_x, aa_g, aa_f, aa_dg, aa_df, aa_h, aa_l, aa_b,
            aa_gam):
    """NSGS (``k0`` plain sweeps) then Anderson-accelerated NSGS, exact-residual stop.

    Same arguments and result ``(sweeps, status, residual)`` as
    :func:`~nsmb.studies.disk_pile.kernels.pgs`, plus ``k0`` and the buffers of
    :func:`make_aa_workspace` (their first dimension is the memory ``mem``).
    """
    inv_m = 1.0 / m
    r_inv_i = r / inertia
    mem = aa_dg.shape[0]
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, inv_m, r_inv_i)
    if nc == 0:
        return 0, CONVERGED, 0.0
    res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e)
    if res <= tol:
        return 0, CONVERGED, res
    it = 0
    # plain NSGS first: most steps converge in a few warm-started sweeps
    while it < max_iter and it < k0:
        it += 1
        delta = sweep(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, inv_m, r_inv_i, r, mu,
                      e, omega)
        if not np.isfinite(delta):
            return it, NONFINITE, np.inf
        if delta < tol:
            res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e)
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
            its, st, res = pgs(nc, ca, cb, nx, ny, gpre, ln, lt, fx, fy, fw, ux, uy, uw, m,
                               inertia, r, mu, e, tol, max_iter - it, omega)
            return it + its, st, res
        if True:
            rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, inv_m,
                             r_inv_i)
            res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e)
            if res <= tol:
                return it, CONVERGED, res
            if not np.isfinite(res):
                return it, NONFINITE, np.inf
            stall = stall + 1 if res > 0.99 * best else 0
            if res > _GUARD * best or stall > _STALL:  # astray or stalled: restart from g
                for c in range(nc):
                    ln[c] = aa_g[2 * c]
                    lt[c] = aa_g[2 * c + 1]
                rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, inv_m,
                                 r_inv_i)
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
            delta = sweep(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, inv_m, r_inv_i, r,
                          mu, e, omega)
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
            rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, inv_m,
                             r_inv_i)
        res = np.inf  # force the exact check at the top of the loop
    rebuild_velocity(nc, ca, cb, nx, ny, ln, lt, fx, fy, fw, ux, uy, uw, inv_m, r_inv_i)
    res = residual(nc, ca, cb, nx, ny, gpre, ln, lt, ux, uy, uw, r, mu, e)
    return it, (CONVERGED if res <= tol else MAX_ITER), res
