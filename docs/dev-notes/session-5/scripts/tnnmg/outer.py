"""Mode B done properly: inner TNNMG on the Tresca problem (s frozen) to tresca res <= tin,
then s = mu lam_N (fixed point), stop on the Coulomb natural-map residual <= tol."""
import sys, time
import numpy as np
from tnnmg import Step, kkt_solve, tresca_sweep, tresca_res, nsgs
from tresca_diag import xi_of
from nsmb.scenes import disk_pile_kernels as K

def linesearch(st, ln, lt, s, xi, v):
    nc = st.nc
    g = xi @ v
    if not g < 0: return 0.0, g
    Wv = st.W @ v; q = Wv @ (st.minv * Wv)
    vn, vt = v[:nc], v[nc:]; amax = np.inf
    k = vn < 0
    if k.any(): amax = min(amax, np.min(-ln[k] / vn[k]))
    k = vt > 0
    if k.any(): amax = min(amax, np.min((s[k] - lt[k]) / vt[k]))
    k = vt < 0
    if k.any(): amax = min(amax, np.min((-s[k] - lt[k]) / vt[k]))
    alpha = amax if q <= 0 else min(-g / q, amax)
    if not np.isfinite(alpha): return 0.0, g
    ln += alpha * vn; lt += alpha * vt
    np.maximum(ln, 0, out=ln); np.clip(lt, -s, s, out=lt)
    return alpha, g

def solve(d, tol=1e-6, tin=1e-9, a=1e-10, max_inner=30, max_outer=500, nu=1, k0=0,
          verbose=False, relax=1.0):
    st = Step(d); nc = st.nc; r, e, mu = float(d["r"]), float(d["e"]), st.mu
    ln, lt = d["ln"].copy(), d["lt"].copy(); u = (d["fx"].copy(), d["fy"].copy(), d["fw"].copy())
    st.vel(ln, lt, u)
    t0 = time.perf_counter()
    for _ in range(k0):
        K.sweep(*st.args, ln, lt, *u, st.inv_m, st.r_inv_i, r, mu, e, 1.0)
    sweeps = k0; corr = 0; outer = 0; t_fac = 0.0
    st.vel(ln, lt, u)
    res = st.coulomb_res(ln, lt, u)
    s = mu * ln.copy()
    hist = []
    while res > tol and outer < max_outer:
        outer += 1
        for inner in range(max_inner):
            for _ in range(nu):
                tresca_sweep(*st.args, ln, lt, s, *u, st.inv_m, st.r_inv_i, r, e)
            sweeps += nu
            st.vel(ln, lt, u); xi = xi_of(st, ln, lt, u)
            tr = tresca_res(nc, ln, lt, xi, s)
            res = st.coulomb_res(ln, lt, u)
            if tr <= tin or res <= tol: break
            F = np.flatnonzero(np.concatenate([ln > 0, (s > 0) & (np.abs(lt) < s)]))
            t1 = time.perf_counter()
            dl, _ = kkt_solve(st, F, xi[F], a)
            t_fac += time.perf_counter() - t1
            corr += 1
            v = np.zeros(2 * nc); v[F] = dl
            linesearch(st, ln, lt, s, xi, v)
        st.vel(ln, lt, u)
        res = st.coulomb_res(ln, lt, u)
        hist.append((inner + 1, tr, res))
        if verbose: print(f"  outer {outer}: inner {inner+1} tresca {tr:.1e} coulomb {res:.2e}")
        s = (1 - relax) * s + relax * mu * ln
    return dict(outer=outer, sweeps=sweeps, corr=corr, res=res, wall=time.perf_counter() - t0,
                t_fac=t_fac, ln=ln, lt=lt, u=u, hist=hist)

if __name__ == "__main__":
    import argparse
    ap = argparse.ArgumentParser(); ap.add_argument("files", nargs="+")
    ap.add_argument("--tin", type=float, default=1e-9); ap.add_argument("--a", type=float, default=1e-10)
    ap.add_argument("--max-outer", type=int, default=200); ap.add_argument("--max-inner", type=int, default=30)
    ap.add_argument("--k0", type=int, default=0); ap.add_argument("--nu", type=int, default=1)
    ap.add_argument("--relax", type=float, default=1.0)
    ap.add_argument("-v", action="store_true"); ap.add_argument("--nsgs", action="store_true")
    A = ap.parse_args()
    for f in A.files:
        d = dict(np.load(f))
        ns = ""
        if A.nsgs:
            its, rn, tn, *_ = nsgs(d); ns = f" | NSGS {its} sweeps res {rn:.1e} {1e3*tn:.1f} ms"
        R = solve(d, tin=A.tin, a=A.a, max_outer=A.max_outer, max_inner=A.max_inner, k0=A.k0,
                  nu=A.nu, verbose=A.v, relax=A.relax)
        print(f"{f.split('/')[-1]} nc {int(d['nc'])}: outer {R['outer']} corr {R['corr']} sweeps "
              f"{R['sweeps']} res {R['res']:.2e} wall {1e3*R['wall']:.0f} ms (solves {1e3*R['t_fac']:.0f})" + ns,
              flush=True)
