"""Kernel µs (min over 15 batches of 200 solves), cold start, tol 1e-9: prox_spatial on s4's random
full-rank problems (n_c = 1…16) and prox_planar on bench_contact's grasp_like problems (n_c = 1…32);
the polish never fires on these. cwd = tree root."""
import sys, time, numpy as np
sys.path.insert(0, '.'); sys.path.insert(0, 'benchmarks')
from contact.kernels import prox_spatial, prox_planar
from bench_contact import grasp_like
def tm(f, *a):
    f(*a); best = np.inf
    for _ in range(15):
        t0 = time.perf_counter()
        for _ in range(200): r = f(*a)
        best = min(best, (time.perf_counter() - t0) / 200 * 1e6)
    return best, r
out = []
rng = np.random.default_rng(0)
for nc in (1, 2, 4, 8, 16):
    m = 3 * nc
    W = rng.normal(size=(m + 3, m)); G = W.T @ W / (m + 3) + 0.05 * np.eye(m)
    c = W.T @ rng.normal(size=m + 3); mu = np.full(nc, 0.5)
    xi = np.empty(m)
    def run(): lam = np.zeros(m); return prox_spatial(G, c, mu, 0, lam, xi, 1e-9, 10000)
    t, r = tm(run); out.append(f'S{nc}:{t:.2f}({r[0]})')
for nc in (1, 2, 4, 8, 32):
    p = grasp_like(nc); G, c, mu = np.array(p.G), np.array(p.c), np.array(p.mu); m = p.size; xi = np.empty(m)
    def run(): lam = np.zeros(m); return prox_planar(G, c, mu, 0, lam, xi, 1e-9, 10000)
    t, r = tm(run); out.append(f'P{nc}:{t:.2f}({r[0]})')
print(' '.join(out))
