import sys, time, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from instr import polish_log
from contact import ContactProblem
from contact import kernels as K
for f in sys.argv[1:]:
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = p.n_bilateral; m = p.size
    df = K._diag_floor(G, m); lam = np.zeros(m); out = []
    K._sweep_spatial(G, c, mu, nb, lam.copy(), 1.0, df)
    t0 = time.perf_counter()
    for it in range(1, 8001):
        K._sweep_spatial(G, c, mu, nb, lam, 1.0, df)
        if it in (1000, 2000, 4000, 8000):
            tsw = (time.perf_counter() - t0) / it
            t = time.perf_counter(); ok, logs, x = polish_log(G, c, mu, nb, lam, 1e-9); t = time.perf_counter() - t
            nsteps = sum(1 for lg in logs for v in lg if not isinstance(v, tuple))
            out.append(f"{it}:{'OK' if ok else 'no'} steps {nsteps} cost {t / tsw:.0f} sweeps ({t / tsw / nsteps / (m + 1):.1f}(m+1)/step)")
            t0 = time.perf_counter() - tsw * it
    print(f.split('/')[-1], m, ' | '.join(out))
