"""Planar: prox failures on bench_contact --robustness's generator, and whether a planar natural-map
Newton (session 4's prototype + bilateral rows) from the GS iterate would finish them."""
import sys, numpy as np
sys.path.insert(0, '.')
from contact import ContactProblem, solve
from contact.kernels import prox_planar, natural_map_residual_planar
def FJ(G, c, mu, nb, lam):
    m = len(lam); nc = (m - nb) // 2; xi = G @ lam + c; F = np.empty(m); J = np.zeros((m, m))
    F[:nb] = xi[:nb]; J[:nb] = G[:nb]
    for k in range(nc):
        i = nb + k
        if lam[i] - xi[i] > 0: F[i] = xi[i]; J[i] = G[i]
        else: F[i] = lam[i]; J[i, i] = 1
        t = nb + nc + k; R = mu[k] * max(lam[i], 0); w = lam[t] - xi[t]
        if abs(w) <= R: F[t] = xi[t]; J[t] = G[t]
        else:
            sg = np.sign(w); F[t] = lam[t] - R * sg; J[t, t] = 1
            if lam[i] > 0: J[t, i] -= mu[k] * sg
    return F, J
def proj(l, mu, nb):
    l = l.copy(); nc = len(mu); l[nb:nb+nc] = np.maximum(l[nb:nb+nc], 0); R = mu * l[nb:nb+nc]; l[nb+nc:] = np.clip(l[nb+nc:], -R, R); return l
def res(G, c, mu, nb, l): return natural_map_residual_planar(G, c, mu, nb, l, np.empty(len(l)))
n = int(sys.argv[1]); rng = np.random.default_rng(0)
for full in (True, False):
    for idx in range(n):
        n_c, n_b = int(rng.integers(1, 17)), int(rng.integers(0, 3))
        m = n_b + 2 * n_c
        n_dof = m + int(rng.integers(0, 4)) if full else max(1, m - int(rng.integers(1, m)))
        W = rng.normal(size=(n_dof, m)); G = W.T @ np.diag(rng.uniform(0.2, 5.0, n_dof)) @ W
        p = ContactProblem.planar(0.5 * (G + G.T), W.T @ rng.normal(size=n_dof), rng.uniform(0, 1.5, n_c), n_bilateral=n_b)
        lemke = solve(p, 'lemke')
        s = solve(p, 'prox')
        if s.success: continue
        G, c, mu = np.array(p.G), np.array(p.c), np.array(p.mu)
        out = []
        for N in (200, 1000, 5000):
            lam = np.zeros(m); prox_planar(G, c, mu, n_b, lam, np.empty(m), 1e-300, N)
            l = lam.copy(); best = np.inf; k_ok = None
            for k in range(8):
                F, J = FJ(G, c, mu, n_b, l); d = np.linalg.lstsq(J, -F, rcond=1e-14)[0]; l = proj(l + d, mu, n_b); r = res(G, c, mu, n_b, l); best = min(best, r)
                if r <= 1e-9: k_ok = k + 1; break
            out.append(f'{N}: gs {res(G, c, mu, n_b, lam):.0e} newton {"OK" + str(k_ok) if k_ok else f"{best:.0e}"}')
        lg = solve(p, 'prox', max_iter=10**6)
        print('full' if full else 'rankdef', idx, f'm={m} nb={n_b}', f'prox {s.status} {s.residual:.0e} | long prox {lg.status} {lg.iterations} | lemke {lemke.status} {lemke.residual:.0e} |', ' | '.join(out))
