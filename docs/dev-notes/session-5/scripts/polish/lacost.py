import sys, time, numpy as np
sys.path.insert(0, '.')
from numba import njit
from contact import kernels as K
@njit(cache=False)
def ls(J, F): return np.linalg.lstsq(J, F, 1e-14)[0]
@njit(cache=False)
def chol(J, F, nu):
    A = J.T @ J
    for i in range(A.shape[0]): A[i, i] += nu
    L = np.linalg.cholesky(A)
    return np.linalg.solve(A, J.T @ F)
@njit(cache=False)
def sw(G, c, mu, lam, n):
    for _ in range(n): K._sweep_spatial(G, c, mu, 0, lam, 1.0, 1e-12)
@njit(cache=False)
def qr(J, F): return np.linalg.solve(J, F)
for m in (9, 30, 75, 147, 300):
    rng = np.random.default_rng(0); A = rng.normal(size=(m, m)); G = A @ A.T; c = rng.normal(size=m); mu = np.full(m // 3, 0.5); lam = np.zeros(m)
    J = rng.normal(size=(m, m)); F = rng.normal(size=m)
    ls(J, F); chol(J, F, 1e-3); sw(G, c, mu, lam, 1); qr(J, F)
    def tm(f, *a, n=20):
        t = time.perf_counter()
        for _ in range(n): f(*a)
        return (time.perf_counter() - t) / n
    tsw = tm(sw, G, c, mu, lam, 10) / 10
    print(m, 'sweep %.2e s' % tsw, 'lstsq/sweep %.1f' % (tm(ls, J, F) / tsw), 'JtJ+chol-solve/sweep %.1f' % (tm(chol, J, F, 1e-3) / tsw), 'LU solve/sweep %.1f' % (tm(qr, J, F) / tsw), '(m+1)=', m + 1)
