"""Canonical TNNMG post-processing on one Tresca problem: the truncated Newton correction
(G_FF + a I) d = -xi_F projected onto the box (component-wise clip), exact line search on J along
the projected direction (alpha in [0, alpha_max]). Prints Tresca residual per iteration."""
import sys, time
import numpy as np
sys.path.insert(0, "/work/wt/tnnmg")
from nsmb.scenes import disk_pile_tnnmg as T

def run(d, a, its):
    st = T._Step(d); nc = st.nc; s = st.mu * d["ln"]
    ln, lt = d["ln"].copy(), d["lt"].copy(); st.refresh(ln, lt)
    lo = np.concatenate([np.zeros(nc), -s]); hi = np.concatenate([np.full(nc, np.inf), s])
    out = []
    for it in range(its):
        T.tresca_sweep(*st.geo, ln, lt, s, *st.u, st.inv_m, st.r_inv_i, st.r, st.e)
        st.refresh(ln, lt)
        tr = T.tresca_residual(nc, ln, lt, st.xi, s); out.append(tr)
        if tr <= 1e-10: break
        F = np.flatnonzero(np.concatenate([ln > 0.0, (s > 0.0) & (np.abs(lt) < s)]))
        lam = np.concatenate([ln, lt]); v = np.zeros(2 * nc); v[F] = st.newton(F, a)
        v = np.clip(lam + v, lo, hi) - lam
        g = st.xi @ v
        if not g < 0: continue
        Wv = st.W @ v; q = Wv @ (st.minv * Wv)
        with np.errstate(divide="ignore", invalid="ignore"):
            am = np.where(v < 0, (lo - lam) / v, np.where(v > 0, (hi - lam) / v, np.inf))
        alpha = min(-g / q if q > 0 else np.inf, am.min())
        lam = np.clip(lam + alpha * v, lo, hi); ln[:] = lam[:nc]; lt[:] = lam[nc:]; st.refresh(ln, lt)
    return out, st.solves

for f in sys.argv[2:]:
    d = dict(np.load(f))
    for a in [float(x) for x in sys.argv[1].split(",")]:
        t0 = time.perf_counter(); h, ns = run(d, a, 30)
        print(f"{f.split('/')[-1]} a {a:g}: {len(h)} its, solves {ns}, {time.perf_counter()-t0:.1f} s: " + " ".join(f"{x:.0e}" for x in h), flush=True)
