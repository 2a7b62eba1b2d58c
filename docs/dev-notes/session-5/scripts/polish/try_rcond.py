import sys, glob, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from try_rho import newton_rho
from contact import ContactProblem
from contact import kernels as K
files = sorted(glob.glob('/work/notes/s5/polish/fails/*.npz')) + sorted(glob.glob('contact/fixtures/spatial_tripod_k1e5_step*.npz'))[::3]
rc = [float(v) for v in sys.argv[1:]]
for f in files:
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = p.n_bilateral; m = p.size
    df = K._diag_floor(G, m); lam = np.zeros(m); out = []
    for it in range(1, 3201):
        K._sweep_spatial(G, c, mu, nb, lam, 1.0, df)
        if it in (50, 200, 800, 3200):
            s = f'{it}:'
            for r in rc:
                ok, k, best = newton_rho(G, c, mu, nb, lam, 1e-9, 1.0, rcond=r, steps=12)
                s += (f'{k:x}' if ok else '-')
            out.append(s)
    print(f.split('/')[-1][:28].ljust(28), m, ' '.join(out))
