import sys, glob, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from instr import polish_log
from contact import ContactProblem
from contact import kernels as K
for f in sorted(glob.glob('/work/notes/s5/polish/fails/*.npz')):
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = p.n_bilateral; m = p.size
    dfloor = K._diag_floor(G, m); lam = np.zeros(m); out = []
    for it in range(1, 5001):
        K._sweep_spatial(G, c, mu, nb, lam, 1.0, dfloor)
        if it in (50, 100, 200, 400, 800, 1600, 3200):
            ok, logs, x = polish_log(G, c, mu, nb, lam, 1e-9)
            out.append(f"{it}:{'OK' if ok else 'no'}{len(logs)}:{min(v if not isinstance(v, tuple) else v[1] for lg in logs for v in lg):.0e}")
    print(f.split('/')[-1], m, ' '.join(out))
