import sys, glob, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from contact import ContactProblem
from contact import kernels as K
from contact.newton import natural_map_jacobian_spatial, project_spatial

def newton_lm(G, c, mu, nb, x0, tol, nu, steps=12, gs=0):
    m = G.shape[0]; x = x0.copy(); xi = np.empty(m); F = np.empty(m); J = np.empty((m, m)); df = K._diag_floor(G, m)
    gmax = np.max(np.diag(G))
    for k in range(steps):
        natural_map_jacobian_spatial(G + nu * gmax * np.eye(m), c - nu * gmax * x, mu, nb, x, xi, F, J)
        d = np.linalg.lstsq(J, -F, rcond=1e-14)[0]
        x = x + d; project_spatial(x, nb, mu)
        for _ in range(gs): K._sweep_spatial(G, c, mu, nb, x, 1.0, df)
        r = K.natural_map_residual_spatial(G, c, mu, nb, x, xi)
        if r <= tol: return True, k + 1
        if not np.isfinite(r): break
    return False, steps

files = sys.argv[1:]
for f in files:
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = p.n_bilateral; m = p.size
    df = K._diag_floor(G, m); lam = np.zeros(m); out = []
    for it in range(1, 3201):
        K._sweep_spatial(G, c, mu, nb, lam, 1.0, df)
        if it in (200, 800, 3200):
            s = f'{it}:'
            for nu in (0, 1e-8, 1e-6, 1e-4, 1e-2):
                for gs in (0, 5):
                    ok, k = newton_lm(G, c, mu, nb, lam, 1e-9, nu, gs=gs); s += f'{k:x}' if ok else '-'
                s += ' '
            out.append(s)
    print(f.split('/')[-1][:28].ljust(28), m, ' | '.join(out))
