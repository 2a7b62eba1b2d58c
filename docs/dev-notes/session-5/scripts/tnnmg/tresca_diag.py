"""Pure inner problem: s frozen (mu lam_N after K0 NSGS sweeps), TNNMG on the Tresca energy;
prints the Tresca natural-map residual per iteration."""
import sys, time
import numpy as np
from tnnmg import Step, kkt_solve, tresca_sweep, tresca_res, nsgs
from nsmb.scenes import disk_pile_kernels as K

def xi_of(st, ln, lt, u):
    uvec = np.empty(st.mdiag.size); uvec[0::3], uvec[1::3], uvec[2::3] = u
    xi = st.Wt @ uvec; xi[:st.nc] += float(st.d["e"]) * st.d["gpre"]; return xi

def run(d, k0, a, its, split=False, nu=1, verbose=True, eps=0.0):
    st = Step(d); nc = st.nc; r, e = float(d["r"]), float(d["e"])
    ln, lt = d["ln"].copy(), d["lt"].copy(); u = (d["fx"].copy(), d["fy"].copy(), d["fw"].copy())
    st.vel(ln, lt, u)
    for _ in range(k0):
        K.sweep(*st.args, ln, lt, *u, st.inv_m, st.r_inv_i, r, st.mu, e, 1.0)
    s = st.mu * ln.copy()
    out = []
    for it in range(its):
        for _ in range(nu):
            tresca_sweep(*st.args, ln, lt, s, *u, st.inv_m, st.r_inv_i, r, e)
        st.vel(ln, lt, u)
        xi = xi_of(st, ln, lt, u)
        tr = tresca_res(nc, ln, lt, xi, s)
        out.append(tr)
        if tr < 1e-12: break
        lam = np.concatenate([ln, lt])
        F = np.flatnonzero(np.concatenate([ln > eps, (s > eps) & (np.abs(lt) < s - eps)]))
        dirs = []
        if split:
            d1, _ = kkt_solve(st, F, xi[F], a); d2, _ = kkt_solve(st, F, xi[F], 10 * a)
            # d(a) = r + n/a  ->  n = (d1 - d2) / (1/a - 1/(10a)), r = d1 - n/a
            n = (d1 - d2) / (1 / a - 1 / (10 * a)); rr = d1 - n / a
            dirs = [n, rr]
        else:
            d1, _ = kkt_solve(st, F, xi[F], a); dirs = [d1]
        for dl in dirs:
            v = np.zeros(2 * nc); v[F] = dl
            g = xi @ v
            if g >= 0: continue
            Wv = st.W @ v; q = Wv @ (st.minv * Wv)
            vn, vt = v[:nc], v[nc:]; amax = np.inf
            k = vn < 0
            if k.any(): amax = min(amax, np.min(-ln[k] / vn[k]))
            k = vt > 0
            if k.any(): amax = min(amax, np.min((s[k] - lt[k]) / vt[k]))
            k = vt < 0
            if k.any(): amax = min(amax, np.min((-s[k] - lt[k]) / vt[k]))
            alpha = amax if q <= 0 else min(-g / q, amax)
            ln += alpha * vn; lt += alpha * vt
            np.maximum(ln, 0, out=ln); np.clip(lt, -s, s, out=lt)
            st.vel(ln, lt, u); xi = xi_of(st, ln, lt, u)
            if verbose:
                print(f"  it {it} |F| {F.size} g {g:.2e} q {q:.2e} alpha {alpha:.3g} amax {amax:.3g}")
    return out

if __name__ == "__main__":
    f = sys.argv[1]; k0 = int(sys.argv[2]); a = float(sys.argv[3]); its = int(sys.argv[4])
    split = len(sys.argv) > 5 and sys.argv[5] == "split"
    d = dict(np.load(f))
    h = run(d, k0, a, its, split, verbose=False)
    print(f"{f.split('/')[-1]} k0 {k0} a {a} split {split}: Tresca res " + " ".join(f"{x:.1e}" for x in h))
