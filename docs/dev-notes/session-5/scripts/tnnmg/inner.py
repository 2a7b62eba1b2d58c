"""Tresca inner problem: TNNMG with an active-set correction: the truncated Newton step is
followed to the first bound, the blocking components are truncated and the step recomputed
(at most kmax factorisations per correction)."""
import numpy as np
from tnnmg import Step, kkt_solve, tresca_sweep, tresca_res
from tresca_diag import xi_of

def correction(st, ln, lt, s, xi, a, kmax, stats, multi=False):
    nc = st.nc
    Fm = np.concatenate([ln > 0, (s > 0) & (np.abs(lt) < s)])
    lo = np.concatenate([np.zeros(nc), -s]); hi = np.concatenate([np.full(nc, np.inf), s])
    for k in range(kmax):
        F = np.flatnonzero(Fm)
        if F.size == 0: return
        dl, _ = kkt_solve(st, F, xi[F], a); stats["fact"] += 1
        v = np.zeros(2 * nc); v[F] = dl
        g = xi @ v
        if not g < 0: return
        Wv = st.W @ v; q = Wv @ (st.minv * Wv)
        lam = np.concatenate([ln, lt])
        with np.errstate(divide="ignore", invalid="ignore"):
            am = np.where(v < 0, (lo - lam) / v, np.where(v > 0, (hi - lam) / v, np.inf))
        amax = am.min()
        astar = -g / q if q > 0 else np.inf
        alpha = min(astar, amax)
        if not np.isfinite(alpha): return
        lam = lam + alpha * v
        lam = np.clip(lam, lo, hi)
        ln[:] = lam[:nc]; lt[:] = lam[nc:]
        st.vel(ln, lt, st.u_)
        xi[:] = xi_of(st, ln, lt, st.u_)
        if astar <= amax: return
        if multi:
            Fm &= ~(am <= astar)   # every component the full step would push out
        else:
            Fm &= ~(am <= amax * (1 + 1e-12))   # blocking components now at their bounds

MULTI = [False]
def tnnmg_tresca(st, ln, lt, u, s, tin, a=1e-10, kmax=20, max_it=50, nu=1, stats=None, tol=None):
    """Returns (iterations, tresca residual). Stops on tresca res <= tin (or Coulomb res <= tol)."""
    nc = st.nc; r, e = float(st.d["r"]), float(st.d["e"])
    st.u_ = u
    tr = np.inf
    for it in range(1, max_it + 1):
        for _ in range(nu):
            tresca_sweep(*st.args, ln, lt, s, *u, st.inv_m, st.r_inv_i, r, e)
        stats["sweeps"] += nu
        st.vel(ln, lt, u); xi = xi_of(st, ln, lt, u)
        tr = tresca_res(nc, ln, lt, xi, s)
        if tr <= tin or (tol is not None and st.coulomb_res(ln, lt, u) <= tol):
            return it, tr
        correction(st, ln, lt, s, xi, a, kmax, stats, MULTI[0]); stats["corr"] += 1
    return max_it, tr

if __name__ == "__main__":
    import sys
    from nsmb.scenes import disk_pile_kernels as K
    FX = '/work/wt/tnnmg/tests/sweep/fixtures/'
    for f in ['disk_pile_hard_n30.npz', 'disk_pile_hard_n100.npz']:
        d = dict(np.load(FX + f))
        for k0 in (0, 10, 100):
            for kmax in (1, 5, 20):
                st = Step(d); ln, lt = d['ln'].copy(), d['lt'].copy(); u = (d['fx'].copy(), d['fy'].copy(), d['fw'].copy())
                st.vel(ln, lt, u)
                for _ in range(k0):
                    K.sweep(*st.args, ln, lt, *u, st.inv_m, st.r_inv_i, float(d['r']), st.mu, float(d['e']), 1.0)
                s = st.mu * ln.copy()
                stats = dict(sweeps=0, corr=0, fact=0)
                it, tr = tnnmg_tresca(st, ln, lt, u, s, 1e-12, kmax=kmax, max_it=50, stats=stats)
                print(f, k0, kmax, it, f"{tr:.1e}", stats)
