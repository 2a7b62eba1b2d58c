import sys, numpy as np
sys.path.insert(0, '/work/notes/s5/polish'); sys.path.insert(0, '.')
from contact import ContactProblem, solve
from contact import kernels as K
from contact.newton import natural_map_jacobian_spatial, project_spatial
p = ContactProblem.load('/work/notes/s5/polish/fails/rd_s0_0797.npz'); G, c, mu = map(np.array, (p.G, p.c, p.mu)); nb = 1; m = 4
np.set_printoptions(precision=4, linewidth=150)
print(G, c, mu, np.linalg.eigvalsh(G))
s = solve(p, 'prox', max_iter=10**6); print('sol', s.impulse, s.velocity, s.iterations)
lam = np.zeros(m); df = K._diag_floor(G, m)
for it in range(200): K._sweep_spatial(G, c, mu, nb, lam, 1.0, df)
print('gs200', lam, G@lam+c)
x = lam.copy(); xi = np.empty(m); F = np.empty(m); J = np.empty((m, m))
for k in range(10):
    natural_map_jacobian_spatial(G, c, mu, nb, x, xi, F, J)
    d = np.linalg.lstsq(J, -F, rcond=1e-14)[0]
    print(k, 'x', x, 'F', F, 'sv', np.linalg.svd(J)[1])
    x += d; project_spatial(x, nb, mu)
    print('   r', K.natural_map_residual_spatial(G, c, mu, nb, x, xi))
