"""TNNMG prototype on one disk-pile step (DiskPile.step_data dict).

Inner convex problem: Tresca bound s (frozen), J(lam) = 1/2 lam^T G lam + c^T lam over
lam_N >= 0, |lam_T| <= s. Iteration: nu smoothing sweeps (Coulomb NSGS = scene kernel, or its
Tresca twin), truncation (drop components at bounds), exact correction on the free set via a
regularised body-space KKT (SuperLU), projection onto the box, exact line search on J.

mode "A": Coulomb NSGS smoother, s = mu lam_N refreshed before every correction.
mode "B": Tresca smoother, s frozen for an inner loop (inner_its), then s = mu lam_N.
Stop: the scene's Coulomb natural-map residual (K.residual on rebuilt velocities) <= tol.
"""
from __future__ import annotations

import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from numba import njit

sys.path.insert(0, "/work/wt/tnnmg")
from nsmb.scenes import disk_pile_admm as D  # noqa: E402
from nsmb.scenes import disk_pile_kernels as K  # noqa: E402


@njit(cache=True)
def tresca_sweep(nc, ca, cb, nx, ny, gpre, ln, lt, s, ux, uy, uw, inv_m, r_inv_i, r, e):
    gnn_pair = 2.0 * inv_m
    gtt_pair = 2.0 * inv_m + 2.0 * r * r_inv_i
    gnn_wall = inv_m
    gtt_wall = inv_m + r * r_inv_i
    for c in range(nc):
        gn, gt = K._rel_vel(c, ca, cb, nx, ny, ux, uy, uw, r)
        if cb[c] >= 0:
            inn = 1.0 / gnn_pair
            itt = 1.0 / gtt_pair
        else:
            inn = 1.0 / gnn_wall
            itt = 1.0 / gtt_wall
        newn = ln[c] - inn * (gn + e * gpre[c])
        if newn < 0.0:
            newn = 0.0
        bnd = s[c]
        newt = lt[c] - itt * gt
        if newt > bnd:
            newt = bnd
        elif newt < -bnd:
            newt = -bnd
        dn = newn - ln[c]
        dt = newt - lt[c]
        if dn != 0.0 or dt != 0.0:
            K._apply(c, dn, dt, ca, cb, nx, ny, ux, uy, uw, inv_m, r_inv_i)
            ln[c] = newn
            lt[c] = newt


@njit(cache=True)
def tresca_res(nc, ln, lt, xi, s):
    res = 0.0
    for c in range(nc):
        v = ln[c] - xi[c]
        if v < 0.0:
            v = 0.0
        res = max(res, abs(ln[c] - v))
        v = lt[c] - xi[nc + c]
        if v > s[c]:
            v = s[c]
        elif v < -s[c]:
            v = -s[c]
        res = max(res, abs(lt[c] - v))
    return res


class Step:
    def __init__(self, d):
        self.d = d
        self.nc = int(d["nc"])
        self.Wt, self.mdiag, self.cv = D.step_matrices(d)
        self.minv = 1.0 / self.mdiag
        self.W = self.Wt.T.tocsr()
        self.inv_m = 1.0 / float(d["m"])
        self.r_inv_i = float(d["r"]) / float(d["inertia"])
        self.mu = float(d["mu"])
        self.args = (self.nc, d["ca"], d["cb"], d["nx"], d["ny"], d["gpre"])

    def vel(self, ln, lt, u):
        K.rebuild_velocity(self.nc, self.d["ca"], self.d["cb"], self.d["nx"], self.d["ny"], ln,
                           lt, self.d["fx"], self.d["fy"], self.d["fw"], *u, self.inv_m,
                           self.r_inv_i)

    def coulomb_res(self, ln, lt, u):
        d = self.d
        return K.residual(self.nc, d["ca"], d["cb"], d["nx"], d["ny"], d["gpre"], ln, lt, *u,
                          float(d["r"]), self.mu, float(d["e"]))


def kkt_solve(st, F, rhs, a):
    """delta_F = -(G_FF + a I)^-1 rhs_F via [[M, -W_F], [-W_F^T, -a I]] (SuperLU)."""
    WF = st.W[:, F]  # 3N x |F|
    nF = WF.shape[1]
    A = sp.bmat([[sp.diags(st.mdiag), -WF], [-WF.T, -a * sp.eye(nF)]], format="csc")
    lu = spl.splu(A)
    b = np.concatenate([np.zeros(st.mdiag.size), rhs])
    x = lu.solve(b)
    # M du - W_F dl = 0 ; -W_F^T du - a dl = rhs  ->  (G_FF + a I) dl = -rhs
    return x[st.mdiag.size:], lu


def solve(d, mode="A", nu=1, tol=1e-6, max_it=2000, a=1e-10, inner_its=5, verbose=False,
          ls=True, proj="clip"):
    st = Step(d)
    nc = st.nc
    ln, lt = d["ln"].copy(), d["lt"].copy()
    u = (d["fx"].copy(), d["fy"].copy(), d["fw"].copy())
    mu = st.mu
    r, e = float(d["r"]), float(d["e"])
    st.vel(ln, lt, u)
    res = st.coulomb_res(ln, lt, u)
    sweeps = corr = 0
    t_sw = t_c = 0.0
    s = mu * ln.copy()
    hist = []
    it = 0
    while res > tol and it < max_it:
        it += 1
        t0 = time.perf_counter()
        if mode == "B" and (it - 1) % inner_its == 0:
            s = mu * ln.copy()
        for _ in range(nu):
            if mode == "A":
                K.sweep(*st.args, ln, lt, *u, st.inv_m, st.r_inv_i, r, mu, e, 1.0)
            else:
                tresca_sweep(*st.args, ln, lt, s, *u, st.inv_m, st.r_inv_i, r, e)
        sweeps += nu
        t_sw += time.perf_counter() - t0
        st.vel(ln, lt, u)
        res = st.coulomb_res(ln, lt, u)
        if res <= tol:
            break
        t0 = time.perf_counter()
        if mode == "A":
            s = mu * ln
        lam = np.concatenate([ln, lt])
        ub = np.concatenate(u)  # not interleaved; rebuild below
        uvec = np.empty(3 * ln.size * 0 + st.mdiag.size)
        uvec[0::3], uvec[1::3], uvec[2::3] = u
        xi = st.Wt @ uvec
        xi[:nc] += e * d["gpre"]
        freeN = ln > 0.0
        freeT = (s > 0.0) & (np.abs(lt) < s)
        F = np.flatnonzero(np.concatenate([freeN, freeT]))
        dl, _ = kkt_solve(st, F, xi[F], a)
        delta = np.zeros(2 * nc)
        delta[F] = dl
        # projection onto the box
        if proj == "clip":
            newl = lam + delta
            newl[:nc] = np.maximum(newl[:nc], 0.0)
            newl[nc:] = np.clip(newl[nc:], -s, s)
            v = newl - lam
        else:
            v = delta
        g = xi @ v
        Wv = st.W @ v
        q = Wv @ (st.minv * Wv)
        # alpha_max: largest alpha with lam + alpha v in the box
        amax = np.inf
        vn, vt = v[:nc], v[nc:]
        k = vn < 0
        if k.any():
            amax = min(amax, np.min(-ln[k] / vn[k]))
        k = vt > 0
        if k.any():
            amax = min(amax, np.min((s[k] - lt[k]) / vt[k]))
        k = vt < 0
        if k.any():
            amax = min(amax, np.min((-s[k] - lt[k]) / vt[k]))
        if g >= 0.0:
            alpha = 0.0
        elif not ls:
            alpha = 1.0
        elif q <= 0.0:
            alpha = amax
        else:
            alpha = min(-g / q, amax)
        ln += alpha * vn
        lt += alpha * vt
        np.maximum(ln, 0.0, out=ln)
        corr += 1
        st.vel(ln, lt, u)
        res = st.coulomb_res(ln, lt, u)
        t_c += time.perf_counter() - t0
        if verbose:
            print(f"it {it} |F| {F.size}/{2*nc} g {g:.2e} q {q:.2e} alpha {alpha:.3g} "
                  f"amax {amax:.3g} res {res:.3e} J-dec {-(alpha*g + 0.5*alpha**2*q):.2e}")
        hist.append(res)
    return dict(it=it, sweeps=sweeps, corr=corr, res=res, t_sw=t_sw, t_c=t_c, ln=ln, lt=lt,
                u=u, hist=hist)


def nsgs(d, tol=1e-6, cap=200000):
    ln, lt = d["ln"].copy(), d["lt"].copy()
    u = (d["fx"].copy(), d["fy"].copy(), d["fw"].copy())
    t0 = time.perf_counter()
    its, _, res = K.pgs(int(d["nc"]), d["ca"], d["cb"], d["nx"], d["ny"], d["gpre"], ln, lt,
                        d["fx"], d["fy"], d["fw"], *u, float(d["m"]), float(d["inertia"]),
                        float(d["r"]), float(d["mu"]), float(d["e"]), tol, cap, 1.0)
    return its, res, time.perf_counter() - t0, ln, lt


if __name__ == "__main__":
    import argparse
    ap = argparse.ArgumentParser()
    ap.add_argument("files", nargs="+")
    ap.add_argument("--mode", default="A")
    ap.add_argument("--nu", type=int, default=1)
    ap.add_argument("--max-it", type=int, default=300)
    ap.add_argument("--a", type=float, default=1e-10)
    ap.add_argument("--inner", type=int, default=5)
    ap.add_argument("-v", action="store_true")
    ap.add_argument("--nsgs", action="store_true")
    ap.add_argument("--nols", action="store_true")
    ap.add_argument("--proj", default="clip")
    A = ap.parse_args()
    for f in A.files:
        d = dict(np.load(f))
        if A.nsgs:
            its, res, t, *_ = nsgs(d)
            print(f"{f}: NSGS {its} sweeps res {res:.2e} {1e3*t:.1f} ms")
        R = solve(d, A.mode, A.nu, max_it=A.max_it, a=A.a, inner_its=A.inner, verbose=A.v,
                  ls=not A.nols, proj=A.proj)
        print(f"{f}: nc {int(d['nc'])} TNNMG-{A.mode} nu={A.nu}: it {R['it']} sweeps "
              f"{R['sweeps']} corr {R['corr']} res {R['res']:.2e} ms sweeps "
              f"{1e3*R['t_sw']:.1f} corr {1e3*R['t_c']:.1f}", flush=True)
