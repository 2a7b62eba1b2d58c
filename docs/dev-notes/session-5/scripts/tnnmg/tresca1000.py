"""One Tresca problem (s = mu lam_N of the warm start) by TNNMG: iterations/solves vs max_resolves."""
import sys, time
import numpy as np
sys.path.insert(0, "/work/wt/tnnmg")
from nsmb.scenes import disk_pile_tnnmg as T
f = sys.argv[1]; mr = int(sys.argv[2]); mi = int(sys.argv[3])
d = dict(np.load(f)); s = float(d["mu"]) * d["ln"]
t0 = time.perf_counter()
r = T.solve_tresca(d, s, inner_tol=1e-10, max_inner=mi, max_resolves=mr)
print(f"{f.split('/')[-1]} nc {int(d['nc'])} max_resolves {mr}: Tresca res {r['residual']:.1e} iterations {r['iterations']} "
      f"corrections {r['corrections']} solves {r['solves']} wall {time.perf_counter()-t0:.1f} s", flush=True)
