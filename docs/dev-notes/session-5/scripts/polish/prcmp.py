"""Per-problem prox_planar record on bench_contact --robustness's generator; cwd = tree. Usage: prcmp.py N SEED OUT.npz"""
import sys, time, numpy as np
sys.path.insert(0, '.')
from contact import ContactProblem
from contact.kernels import prox_planar
n, seed, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
rng = np.random.default_rng(seed); rec = []; X = []
prox_planar(np.eye(2), np.array([-1., 0.3]), np.array([0.5]), 0, np.zeros(2), np.empty(2), 1e-9, 10)
for full in (True, False):
    for idx in range(n):
        n_c, n_b = int(rng.integers(1, 17)), int(rng.integers(0, 3))
        m = n_b + 2 * n_c
        n_dof = m + int(rng.integers(0, 4)) if full else max(1, m - int(rng.integers(1, m)))
        W = rng.normal(size=(n_dof, m)); G = W.T @ np.diag(rng.uniform(0.2, 5.0, n_dof)) @ W
        p = ContactProblem.planar(0.5 * (G + G.T), W.T @ rng.normal(size=n_dof), rng.uniform(0, 1.5, n_c), n_bilateral=n_b)
        G, c, mu = np.array(p.G), np.array(p.c), np.array(p.mu)
        lam, xi = np.zeros(m), np.empty(m)
        t = time.perf_counter(); it, st = prox_planar(G, c, mu, n_b, lam, xi, 1e-9, 10000); t = time.perf_counter() - t
        rec.append((full, st, it, t, m)); X.append(np.concatenate([lam, xi]))
a = np.array(rec, dtype=float)
np.savez(out, rec=a, X=np.array(X, dtype=object), allow_pickle=True)
for full in (1.0, 0.0):
    b = a[a[:, 0] == full]
    print('full' if full else 'rankdef', len(b), 'fails', int((b[:, 1] != 0).sum()), 'sweeps', int(b[:, 2].sum()), 'kernel wall %.3f s' % b[:, 3].sum())
