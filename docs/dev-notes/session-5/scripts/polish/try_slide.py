import sys, glob, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from try_rho import newton_rho
from contact import ContactProblem
from contact import kernels as K

def slide_guess(G, c, mu, nb, x, thr):
    m = len(x); nc = len(mu); y = x.copy(); xi = G @ y + c
    for k in range(nc):
        i = nb + k; t = nb + nc + 2 * k
        s = np.linalg.norm(xi[t:t+2])
        if s > thr and y[i] > 0:
            y[t:t+2] = -mu[k] * y[i] * xi[t:t+2] / s
    return y

files = sorted(glob.glob('/work/notes/s5/polish/fails/*.npz')) + sorted(glob.glob('contact/fixtures/spatial_tripod_k1e5_step*.npz'))[::3]
for f in files:
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = p.n_bilateral; m = p.size
    df = K._diag_floor(G, m); lam = np.zeros(m); out = []
    for it in range(1, 3201):
        K._sweep_spatial(G, c, mu, nb, lam, 1.0, df)
        if it in (50, 200, 800, 3200):
            s = f'{it}:'
            ok, k, best = newton_rho(G, c, mu, nb, lam, 1e-9, 1.0, steps=8); s += f'{k:x}' if ok else '-'
            for thr in (1e-9, 1e-7):
                ok, k, best = newton_rho(G, c, mu, nb, slide_guess(G, c, mu, nb, lam, thr), 1e-9, 1.0, steps=8); s += f'{k:x}' if ok else '-'
            out.append(s)
    print(f.split('/')[-1][:28].ljust(28), m, ' '.join(out))
