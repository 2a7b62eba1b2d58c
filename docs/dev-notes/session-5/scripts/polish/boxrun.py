import sys, time, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from boxgrid import box_grid
from contact.kernels import prox_spatial
from contact import ContactProblem
out = sys.argv[1]; nseed = int(sys.argv[2]) if len(sys.argv) > 2 else 20
rec = []
for n in (3, 5, 7, 10):
    for kk in (None, 1e5):
        for seed in range(nseed):
            G, c, mu = box_grid(n, 1000 * n + seed, k=kk)
            m = len(c); lam, xi = np.zeros(m), np.empty(m)
            if seed == 0: prox_spatial(G, c, mu, 0, lam.copy(), xi, 1e-9, 5)
            t = time.perf_counter(); it, st = prox_spatial(G, c, mu, 0, lam, xi, 1e-9, 10000); t = time.perf_counter() - t
            rec.append((n, 0 if kk is None else 1, seed, st, it, t))
a = np.array(rec); np.save(out, a)
for n in (3, 5, 7, 10):
    for kk in (0, 1):
        b = a[(a[:, 0] == n) & (a[:, 1] == kk)]
        print(f"{n}x{n} {'rigid' if kk == 0 else 'k=1e5'}: {len(b)} problems, fails {int((b[:,3]!=0).sum())}, sweeps {int(b[:,4].sum())} (max {int(b[:,4].max())}), kernel {b[:,5].sum():.3f} s")
