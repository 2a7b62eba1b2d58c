import sys, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from contact import ContactProblem, solve
from contact import kernels as K
from contact.newton import natural_map_jacobian_spatial, project_spatial
f = sys.argv[1]; nsw = int(sys.argv[2])
p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = p.n_bilateral; m = p.size; nc = len(mu)
def modes(x):
    xi = G @ x + c; out = []
    for k in range(nc):
        i = nb + k; t = nb + nc + 2 * k
        if x[i] - xi[i] <= 0: out.append('o'); continue
        w = x[t:t+2] - xi[t:t+2]; R = mu[k] * max(x[i], 0)
        out.append('s' if np.linalg.norm(w) <= R else 'L')
    return ''.join(out)
s = solve(p, 'prox', max_iter=10**6); sol = s.impulse
print('sol modes', modes(sol), 'iters', s.iterations)
lam = np.zeros(m); df = K._diag_floor(G, m)
for it in range(nsw): K._sweep_spatial(G, c, mu, nb, lam, 1.0, df)
print('gs  modes', modes(lam), 'res', K.natural_map_residual_spatial(G, c, mu, nb, lam, np.empty(m)), '|lam-sol|', np.abs(lam - sol).max())
xi_s = G @ sol + c; xi_g = G @ lam + c
print('|xi_gs - xi_sol|', np.abs(xi_g - xi_s).max())
x = lam.copy(); xi = np.empty(m); F = np.empty(m); J = np.empty((m, m))
for k in range(6):
    natural_map_jacobian_spatial(G, c, mu, nb, x, xi, F, J)
    d, *_, sv = np.linalg.lstsq(J, -F, rcond=1e-14)
    y = x + d; project_spatial(y, nb, mu)
    print(k, 'modes', modes(x), '|F|', np.abs(F).max(), '|d|', np.abs(d).max(), 'sv min', sv.min(), 'sv>1e-10', (sv > 1e-10*sv.max()).sum(), 'r(y)', K.natural_map_residual_spatial(G, c, mu, nb, y, xi), 'proj moved', np.abs(y - x - d).max())
    x = y
# per-contact detail at gs iterate for contacts whose mode differs
xs = G @ lam + c
for k in range(nc):
    if modes(lam)[k] != modes(sol)[k]:
        i = nb + k; t = nb + nc + 2 * k
        print(' contact', k, modes(lam)[k], '->', modes(sol)[k], 'lamN %.3e xiN %.2e |lamT| %.3e muLN %.3e |xiT| %.2e | sol lamN %.3e |lamT| %.3e |xiT| %.2e' % (lam[i], xs[i], np.linalg.norm(lam[t:t+2]), mu[k]*lam[i], np.linalg.norm(xs[t:t+2]), sol[i], np.linalg.norm(sol[t:t+2]), np.linalg.norm(xi_s[t:t+2])))
