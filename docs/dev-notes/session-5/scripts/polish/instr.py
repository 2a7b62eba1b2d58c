"""Python copy of prox_spatial's control flow (same numba pieces), logging polish attempts."""
import sys, numpy as np
sys.path.insert(0, '.')
from contact import kernels as K
from contact.newton import natural_map_jacobian_spatial, project_spatial


def polish_log(G, c, mu, nb, lam, tol, steps=8, gs=5):
    m = G.shape[0]; dfloor = K._diag_floor(G, m)
    x = np.empty(m); xi = np.empty(m); F = np.empty(m); J = np.empty((m, m))
    logs = []
    for variant in range(2):
        x[:] = lam; lg = []
        for _ in range(steps):
            natural_map_jacobian_spatial(G, c, mu, nb, x, xi, F, J)
            d = np.linalg.lstsq(J, -F, rcond=1e-14)[0]
            x += d; project_spatial(x, nb, mu)
            r = K.natural_map_residual_spatial(G, c, mu, nb, x, xi)
            lg.append(r)
            if r <= tol:
                logs.append(lg); return True, logs, x.copy()
            if variant == 1:
                for _s in range(gs):
                    K._sweep_spatial(G, c, mu, nb, x, 1.0, dfloor)
                r = K.natural_map_residual_spatial(G, c, mu, nb, x, xi)
                lg.append(('gs', r))
                if r <= tol:
                    logs.append(lg); return True, logs, x.copy()
            if not np.isfinite(r): break
        logs.append(lg)
    return False, logs, None


def prox(G, c, mu, nb, tol=1e-9, max_iter=10000, lam=None, verbose=True, hook=None):
    m = G.shape[0]; dfloor = K._diag_floor(G, m)
    lam = np.zeros(m) if lam is None else lam.copy(); xi = lam.copy()
    alpha, grow, grow_from, peak = 1.0, 0, np.inf, 0.0
    prev, wmax, pwmax, wcount = np.inf, 0.0, np.inf, 0
    snap_ok = True; C = 2 * 8 * 3 * (m + 1); polish_at = C; it = 0
    events = []
    while it < max_iter:
        it += 1
        delta = K._sweep_spatial(G, c, mu, nb, lam, alpha, dfloor)
        if delta < tol:
            res = K.natural_map_residual_spatial(G, c, mu, nb, lam, np.empty(m))
            if res <= tol:
                return it, 0, lam, events
            snap_ok = False
        stalled = wcount + 1 == 50 and max(wmax, delta) >= 0.99 * pwmax
        if stalled and it >= polish_at:
            r0 = K.natural_map_residual_spatial(G, c, mu, nb, lam, np.empty(m))
            ok, logs, x = (hook or polish_log)(G, c, mu, nb, lam, tol)
            events.append((it, alpha, r0, ok, logs))
            if verbose:
                print(f'  polish at {it} alpha={alpha:g} r0={r0:.2e} ok={ok}', [[f'{v:.1e}' if not isinstance(v, tuple) else f'gs{v[1]:.1e}' for v in lg] for lg in logs])
            if ok:
                return it, 0, x, events
            polish_at = 2 * it + C
        (alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, snap_ok, action) = K._relax_control(
            delta, alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, lam, xi, snap_ok, tol)
        if action == 1:
            lam[:] = 0; xi[:] = 0; snap_ok = True
            events.append((it, 'restart', alpha))
        if action == 2:
            return it, 2, lam, events
    return it, 1, lam, events
