"""Min-of-N wall time of prox_spatial (cold, tol 1e-9, cap 10 000) on the polish fixtures; cwd = tree."""
import sys, glob, time, numpy as np
sys.path.insert(0, '.')
from contact import ContactProblem
from contact.kernels import prox_spatial
files = sorted(glob.glob('/work/wt/polish/tests/contact/fixtures/spatial_*.npz')) + sorted(glob.glob('/work/wt/polish/contact/fixtures/spatial_tripod_k1e5_step*.npz'))
reps = int(sys.argv[1]) if len(sys.argv) > 1 else 10
tot = 0.0; out = []
for f in files:
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); m = p.size
    best = np.inf
    for r in range(reps):
        lam, xi = np.zeros(m), np.empty(m)
        t = time.perf_counter(); it, st = prox_spatial(G, c, mu, p.n_bilateral, lam, xi, 1e-9, 10000); t = time.perf_counter() - t
        best = min(best, t)
    tot += best; out.append(f"{f.split('/')[-1][:-4].replace('spatial_','')}:{it}/{st}/{best*1e6:.0f}us")
print(f'total {tot*1e3:.2f} ms |', ' '.join(out))
