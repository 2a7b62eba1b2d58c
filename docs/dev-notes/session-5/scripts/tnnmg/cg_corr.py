"""Approximate correction: k CG iterations on (G_FF + a I) d = -xi_F (matrix-free through W)
in place of the exact KKT solve, same TNNMG/Tresca/Anderson loop (module disk_pile_tnnmg)."""
import sys, time
import numpy as np
sys.path.insert(0, "/work/wt/tnnmg")
from nsmb.scenes import disk_pile_tnnmg as T

def make_cg(k):
    def newton(self, F, reg):
        t0 = time.perf_counter()
        WF = self.W[:, F]
        b = -self.xi[F]
        x = np.zeros(F.size); r = b.copy(); p = r.copy(); rr = r @ r
        for _ in range(k):
            Wp = WF @ p
            Ap = WF.T @ (self.minv * Wp) + reg * p
            al = rr / (p @ Ap); x += al * p; r -= al * Ap
            rn = r @ r
            if rn < 1e-30: break
            p = r + (rn / rr) * p; rr = rn
        self.solves += 1; self.solve_s += time.perf_counter() - t0
        return x
    return newton

if __name__ == "__main__":
    k = int(sys.argv[1]); files = sys.argv[2:]
    T._Step.newton = make_cg(k)
    for f in files:
        d = dict(np.load(f))
        r = T.solve_step(d, max_outer=150)
        print(f"{f.split('/')[-1]} CG{k}: status {r['status']} outer {r['outer']} its {r['iterations']} corr {r['corrections']} "
              f"solves {r['solves']} res {r['residual']:.2e} wall {1e3*r['wall_s']:.0f} ms", flush=True)
