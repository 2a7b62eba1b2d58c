"""Cost of one exact truncated correction at N = 1000 (k550 after 1000 NSGS sweeps):
SuperLU of the KKT vs QDLDL (symbolic+numeric, and numeric refactorisation on a fixed
pattern), vs one NSGS sweep."""
import time, numpy as np, scipy.sparse as sp, scipy.sparse.linalg as spl
import qdldl
from tnnmg import Step, kkt_solve, nsgs
from tresca_diag import xi_of
from nsmb.scenes import disk_pile_kernels as K
import sys
f = sys.argv[1] if len(sys.argv) > 1 else '/work/notes/s4/admm/dumps/n1000_k550.npz'
d = dict(np.load(f)); st = Step(d); nc = st.nc
ln, lt = d['ln'].copy(), d['lt'].copy(); u = (d['fx'].copy(), d['fy'].copy(), d['fw'].copy())
st.vel(ln, lt, u)
tsw = min(nsgs(d, 0.0, 1000)[2] for _ in range(3)) / 1000   # compiled loop, no call overhead
its, res, tt, ln, lt = nsgs(d, 0.0, 1000)
st.vel(ln, lt, u); xi = xi_of(st, ln, lt, u); s = st.mu * ln
F = np.flatnonzero(np.concatenate([ln > 0, (s > 0) & (np.abs(lt) < s)]))
best = lambda fn, k=5: min((lambda t: (fn(), time.perf_counter() - t)[1])(time.perf_counter()) for _ in range(k))
t_slu = best(lambda: kkt_solve(st, F, xi[F], 1e-10))
# fixed-pattern KKT over all unknowns: truncated columns zeroed numerically
a = 1e-10
free = np.zeros(2 * nc, bool); free[F] = True
W = st.W.tocsc()
def kkt_fixed():
    Wf = W.copy(); 
    # zero the truncated columns numerically, keep the pattern
    for j in np.flatnonzero(~free):
        Wf.data[Wf.indptr[j]:Wf.indptr[j+1]] = 0.0
    dg = np.where(free, -a, -1.0)
    return sp.bmat([[sp.diags(st.mdiag), -Wf], [-Wf.T, sp.diags(dg)]], format="csc")
A = kkt_fixed()
t_build = best(kkt_fixed)
Au = sp.triu(A, format='csc')
solver = qdldl.Solver(Au)
t_q = best(lambda: qdldl.Solver(Au))
t_qu = best(lambda: solver.update(Au))
b = np.concatenate([np.zeros(st.mdiag.size), np.where(free, xi, 0.0)])
t_qs = best(lambda: solver.solve(b))
x = solver.solve(b)
dl = x[st.mdiag.size:]
d_ref, _ = kkt_solve(st, F, xi[F], a)
print(f"{f.split('/')[-1]} nc {nc} |F| {F.size}: NSGS sweep {1e6*tsw:.1f} us | SuperLU KKT build+factor+solve {1e3*t_slu:.2f} ms "
      f"(= {t_slu/tsw:.0f} sweeps) | fixed-pattern KKT build {1e3*t_build:.2f} ms, QDLDL factor {1e3*t_q:.2f} ms, "
      f"numeric refactor {1e3*t_qu:.2f} ms (= {t_qu/tsw:.0f} sweeps), solve {1e3*t_qs:.3f} ms; "
      f"max|qdldl - superlu| {np.abs(dl[F]-d_ref).max():.1e} (|d| {np.abs(d_ref).max():.1e}); KKT n {A.shape[0]} nnz {A.nnz}")
