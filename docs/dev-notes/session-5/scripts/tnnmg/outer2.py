"""Coulomb by the Tresca fixed point s = mu lam_N, each Tresca problem by inner.tnnmg_tresca.
Stop: the scene's Coulomb natural-map residual <= tol (velocities rebuilt)."""
import sys, time
import numpy as np
from tnnmg import Step, nsgs
from inner import tnnmg_tresca
from nsmb.scenes import disk_pile_kernels as K

def solve(d, tol=1e-6, tin=1e-10, kmax=20, max_outer=100, max_inner=30, k0=0, verbose=False,
          aitken=False, relax=1.0, aa=0):
    st = Step(d); nc = st.nc
    ln, lt = d["ln"].copy(), d["lt"].copy(); u = (d["fx"].copy(), d["fy"].copy(), d["fw"].copy())
    t0 = time.perf_counter()
    st.vel(ln, lt, u)
    for _ in range(k0):
        K.sweep(*st.args, ln, lt, *u, st.inv_m, st.r_inv_i, float(d["r"]), st.mu, float(d["e"]), 1.0)
    st.vel(ln, lt, u)
    stats = dict(sweeps=k0, corr=0, fact=0)
    res = st.coulomb_res(ln, lt, u); outer = 0; hist = []
    s = st.mu * ln.copy(); S = []; Fh = []
    while res > tol and outer < max_outer:
        outer += 1
        if outer > 1:
            fs = st.mu * ln - s
            S.append(s.copy()); Fh.append(fs.copy())
            if aa and len(S) > 1:
                S, Fh = S[-(aa + 1):], Fh[-(aa + 1):]
                dF = np.array([Fh[i + 1] - Fh[i] for i in range(len(Fh) - 1)]).T
                dS = np.array([S[i + 1] - S[i] for i in range(len(S) - 1)]).T
                gam = np.linalg.lstsq(dF, fs, rcond=None)[0]
                s = s + relax * fs - (dS + relax * dF) @ gam
                np.maximum(s, 0.0, out=s)
            else:
                s = s + relax * fs
        it, tr = tnnmg_tresca(st, ln, lt, u, s, tin, kmax=kmax, max_it=max_inner, stats=stats, tol=tol)
        st.vel(ln, lt, u); res = st.coulomb_res(ln, lt, u)
        ds = np.abs(st.mu * ln - s).max()
        np.clip(lt, -st.mu * ln, st.mu * ln, out=lt) if False else None
        hist.append((it, tr, res, ds))
        if verbose: print(f"  outer {outer}: inner {it} tresca {tr:.1e} coulomb {res:.2e} |ds| {ds:.1e}")
    return dict(outer=outer, res=res, wall=time.perf_counter() - t0, ln=ln, lt=lt, u=u, hist=hist, **stats)

if __name__ == "__main__":
    import argparse
    ap = argparse.ArgumentParser(); ap.add_argument("files", nargs="+")
    ap.add_argument("--tin", type=float, default=1e-10); ap.add_argument("--kmax", type=int, default=20)
    ap.add_argument("--max-outer", type=int, default=100); ap.add_argument("--k0", type=int, default=0)
    ap.add_argument("-v", action="store_true"); ap.add_argument("--nsgs", action="store_true")
    ap.add_argument("--max-inner", type=int, default=30); ap.add_argument("--relax", type=float, default=1.0); ap.add_argument("--aa", type=int, default=0); ap.add_argument("--multi", action="store_true")
    A = ap.parse_args()
    import inner; inner.MULTI[0] = A.multi
    for f in A.files:
        d = dict(np.load(f)); ns = ""
        if A.nsgs:
            its, rn, tn, *_ = nsgs(d); ns = f" | NSGS {its} sweeps res {rn:.1e} {1e3*tn:.1f} ms"
        R = solve(d, tin=A.tin, kmax=A.kmax, max_outer=A.max_outer, k0=A.k0, verbose=A.v, max_inner=A.max_inner, relax=A.relax, aa=A.aa)
        print(f"{f.split('/')[-1]} nc {int(d['nc'])}: outer {R['outer']} corr {R['corr']} fact {R['fact']} "
              f"sweeps {R['sweeps']} res {R['res']:.2e} wall {1e3*R['wall']:.0f} ms" + ns, flush=True)
