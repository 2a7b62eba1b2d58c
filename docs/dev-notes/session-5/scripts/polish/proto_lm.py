"""Prototype: Levenberg–Marquardt / proximal-regularised projected Newton on the natural map."""
import sys, numpy as np
sys.path.insert(0, '.')
from contact import kernels as K
from contact.newton import natural_map_jacobian_spatial, project_spatial


def merit(G, c, mu, nb, x, F, J, xi):
    natural_map_jacobian_spatial(G, c, mu, nb, x, xi, F, J)
    return float(F @ F)


def lm(G, c, mu, nb, x0, tol, steps=30, nu0=1e-3, up=10.0, down=0.25, log=None):
    m = G.shape[0]; gmax = max(np.max(np.diag(G)), 1e-300)
    x = x0.copy(); xi = np.empty(m); F = np.empty(m); J = np.empty((m, m))
    I = np.eye(m)
    nu = nu0 * gmax
    f = merit(G, c, mu, nb, x, F, J, xi)
    nfac = 0
    for k in range(steps):
        # Jacobian of the proximally regularised map at x (same F): G + nu I, c - nu x
        natural_map_jacobian_spatial(G + nu * I, c - nu * x, mu, nb, x, xi, F, J)
        nfac += 1
        try:
            d = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            nu *= up; continue
        y = x + d; project_spatial(y, nb, mu)
        Fy = np.empty(m); Jy = np.empty((m, m))
        fy = merit(G, c, mu, nb, y, Fy, Jy, xi)
        r = K.natural_map_residual_spatial(G, c, mu, nb, y, xi)
        if log is not None: log.append((k, nu / gmax, f, fy, r))
        if r <= tol:
            return True, y, nfac
        if fy < f:
            x, f = y, fy; nu = max(nu * down, 1e-14 * gmax)
        else:
            nu *= up
            if nu > 1e8 * gmax: break
    return False, x, nfac
