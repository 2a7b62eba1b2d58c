"""Cost of one polish Newton step (Jacobian + lstsq + projection + residual) in sweeps, min of repeats, interleaved."""
import sys, time, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, 'tests/contact'); sys.path.insert(0, '.')
from numba import njit
from contact import kernels as K
from contact.newton import natural_map_jacobian_spatial, project_spatial
from reference import box_grid_problem

@njit(cache=False)
def step(G, c, mu, x, xi, F, J, n):
    for _ in range(n):
        natural_map_jacobian_spatial(G, c, mu, 0, x, xi, F, J)
        d = np.linalg.lstsq(J, -F, 1e-14)[0]
        y = x + d
        project_spatial(y, 0, mu)
        K.natural_map_residual_spatial(G, c, mu, 0, y, xi)

@njit(cache=False)
def sw(G, c, mu, lam, n):
    for _ in range(n):
        K._sweep_spatial(G, c, mu, 0, lam, 1.0, 1e-12)

res = {}
for rep in range(5):
    for n in (2, 3, 5, 7, 10):
        G, c, mu = box_grid_problem(n, 1000 * n + 1, k=1e5); m = len(c)
        lam = np.zeros(m); xi = np.empty(m); F = np.empty(m); J = np.empty((m, m))
        sw(G, c, mu, lam, 200); step(G, c, mu, lam, xi, F, J, 1)
        ns = max(1, 20000 // (m * m // 50 + 1)); nst = max(1, ns // (m // 3 + 1))
        t = time.perf_counter(); sw(G, c, mu, lam.copy(), ns); ts = (time.perf_counter() - t) / ns
        t = time.perf_counter(); step(G, c, mu, lam, xi, F, J, nst); tn = (time.perf_counter() - t) / nst
        res.setdefault(m, []).append((ts, tn))
for m, v in res.items():
    ts = min(a for a, b in v); tn = min(b for a, b in v)
    print(f'm={m}: sweep {ts*1e6:.2f} us, Newton step {tn*1e6:.1f} us = {tn/ts:.0f} sweeps = {tn/ts/(m+1):.1f} (m+1)')
