import sys, glob, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from contact import ContactProblem
from contact import kernels as K
from contact.newton import natural_map_jacobian_spatial, project_spatial


def newton_rho(G, c, mu, nb, x0, tol, rhoT, rhoN=1.0, steps=8, rcond=1e-14):
    m = G.shape[0]; nc = len(mu)
    rho = np.ones(m); rho[nb:nb + nc] = rhoN; rho[nb + nc:] = rhoT
    Gs = rho[:, None] * G; cs = rho * c
    x = x0.copy(); xi = np.empty(m); F = np.empty(m); J = np.empty((m, m)); best = np.inf
    for k in range(steps):
        natural_map_jacobian_spatial(Gs, cs, mu, nb, x, xi, F, J)
        d = np.linalg.lstsq(J, -F, rcond=rcond)[0]
        x = x + d; project_spatial(x, nb, mu)
        r = K.natural_map_residual_spatial(G, c, mu, nb, x, xi); best = min(best, r)
        if r <= tol: return True, k + 1, best
        if not np.isfinite(r): break
    return False, steps, best

files = sorted(glob.glob('/work/notes/s5/polish/fails/*.npz')) + sorted(glob.glob('contact/fixtures/spatial_tripod_k1e5_step*.npz'))[::3]
rhos = [float(v) for v in sys.argv[1:]] or [1.0, 1e2, 1e4, 1e6]
for f in files:
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = p.n_bilateral; m = p.size
    df = K._diag_floor(G, m); lam = np.zeros(m); out = []
    for it in range(1, 3201):
        K._sweep_spatial(G, c, mu, nb, lam, 1.0, df)
        if it in (50, 200, 800, 3200):
            s = f'{it}:'
            for rT in rhos:
                ok, k, best = newton_rho(G, c, mu, nb, lam, 1e-9, rT)
                s += (f'{k}' if ok else '-')
            out.append(s)
    print(f.split('/')[-1][:28].ljust(28), m, ' '.join(out))
