import sys, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
import instr
from instr import prox
from contact import ContactProblem, solve
from contact import kernels as K
# instr with the v1 trigger
def prox_v1(G, c, mu, nb, tol=1e-9, max_iter=10000):
    m = G.shape[0]; dfloor = K._diag_floor(G, m); lam = np.zeros(m); xi = lam.copy()
    alpha, grow, grow_from, peak = 1.0, 0, np.inf, 0.0
    prev, wmax, pwmax, wcount = np.inf, 0.0, np.inf, 0; snap_ok = True
    C = 48 * (m + 1); polish_at = C
    for it in range(1, max_iter + 1):
        delta = K._sweep_spatial(G, c, mu, nb, lam, alpha, dfloor)
        if delta < tol and K.natural_map_residual_spatial(G, c, mu, nb, lam, np.empty(m)) <= tol:
            return it, 0, lam
        if wcount + 1 == 50 and it >= polish_at and K._polish_due(max(wmax, delta), pwmax, tol, C):
            r0 = K.natural_map_residual_spatial(G, c, mu, nb, lam, np.empty(m))
            ok, logs, x = instr.polish_log(G, c, mu, nb, lam, tol)
            print(f'  polish at {it} alpha={alpha:g} q={max(wmax,delta)/pwmax:.4f} r0={r0:.2e} ok={ok}', [[f'{v:.0e}' if not isinstance(v, tuple) else f'g{v[1]:.0e}' for v in lg] for lg in logs])
            if ok: return it, 0, x
            polish_at = 2 * it + C
        if wcount + 1 == 50 and it % 1000 == 0:
            print(f'   it {it} alpha {alpha} w {max(wmax,delta):.2e} q {max(wmax,delta)/pwmax:.4f} res {K.natural_map_residual_spatial(G, c, mu, nb, lam, np.empty(m)):.2e}')
        (alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, snap_ok, action) = K._relax_control(
            delta, alpha, grow, grow_from, peak, prev, wmax, pwmax, wcount, lam, xi, snap_ok, tol)
        if action == 1: lam[:] = 0; xi[:] = 0; snap_ok = True; print('  restart', it, alpha)
        if action == 2: return it, 2, lam
    return it, 1, lam
for f in sys.argv[1:]:
    p = ContactProblem.load(f); G, c, mu = map(np.array, (p.G, p.c, p.mu))
    w = np.linalg.eigvalsh(G)
    print(f, 'm', p.size, 'nc', len(p.mu), 'nb', p.n_bilateral, 'rank', int((w > 1e-10*w.max()).sum()), 'mu', np.round(p.mu, 3))
    it, st, lam = prox_v1(G, c, mu, p.n_bilateral)
    print(' v1', it, st)
    s = solve(p, 'prox', max_iter=10**6); print(' prox1e6', s.status, s.iterations, f'{s.residual:.1e}')
    r = solve(p, 'clarabel-desaxce'); print(' cdx', r.status, f'{r.residual:.1e}', r.iterations, 'dxi', np.abs(r.velocity - s.velocity).max())
