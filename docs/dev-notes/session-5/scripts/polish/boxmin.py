"""Per-problem min-of-R kernel time on one box-grid group; cwd = tree. Usage: boxmin.py N K(0|1) R"""
import sys, time, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from boxgrid import box_grid
from contact.kernels import prox_spatial
n, kk, R = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
tot = 0.0; sw = 0; out = []
for seed in range(20):
    G, c, mu = box_grid(n, 1000 * n + seed, k=1e5 if kk else None); m = len(c)
    prox_spatial(G, c, mu, 0, np.zeros(m), np.empty(m), 1e-9, 3)
    best = np.inf
    for _ in range(R):
        lam, xi = np.zeros(m), np.empty(m)
        t = time.perf_counter(); it, st = prox_spatial(G, c, mu, 0, lam, xi, 1e-9, 10000); best = min(best, time.perf_counter() - t)
    tot += best; sw += it; out.append(f'{seed}:{it}:{best*1e3:.1f}')
print(f'{n}x{n} k={kk}: sweeps {sw} kernel(min of {R}) {tot:.3f} s |', ' '.join(out))
