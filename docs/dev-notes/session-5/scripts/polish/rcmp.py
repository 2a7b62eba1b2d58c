"""Per-problem prox record on the s4 random spatial set; cwd = tree. Usage: rcmp.py N SEED OUT.npz"""
import sys, time, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from gen import problems
from contact.kernels import prox_spatial
n, seed, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
rec, X = [], []
for full, idx, p in problems(n, seed):
    G, c, mu = np.array(p.G), np.array(p.c), np.array(p.mu); m = p.size
    lam, xi = np.zeros(m), np.empty(m)
    prox_spatial(G, c, mu, p.n_bilateral, lam.copy(), xi, 1e-9, 10) if idx == 0 else None
    t = time.perf_counter(); it, st = prox_spatial(G, c, mu, p.n_bilateral, lam, xi, 1e-9, 10000); t = time.perf_counter() - t
    rec.append((full, st, it, t, m)); X.append(np.concatenate([lam, xi]))
a = np.array(rec, dtype=float)
np.savez(out, rec=a, X=np.array(X, dtype=object), allow_pickle=True)
for full in (1.0, 0.0):
    b = a[a[:, 0] == full]
    print('full' if full else 'rankdef', len(b), 'fails', int((b[:, 1] != 0).sum()), 'sweeps', int(b[:, 2].sum()), 'kernel wall %.3f s' % b[:, 3].sum())
