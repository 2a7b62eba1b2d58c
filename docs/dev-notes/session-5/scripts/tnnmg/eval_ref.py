"""TNNMG (Tresca inner by TNNMG with active-set exact corrections, Anderson(5) on s) vs plain
NSGS on a set of saved steps. Usage: python eval_ref.py OUT.npy FILES..."""
import sys, time
import numpy as np
from outer2 import solve
from tnnmg import nsgs
out = sys.argv[1]; files = sys.argv[2:]
rows = []
for i, f in enumerate(files):
    d = dict(np.load(f))
    its, rn, tn, *_ = nsgs(d)
    R = solve(d, max_outer=150, aa=5)
    rows.append((int(d["nc"]), its, rn, tn, R["outer"], R["corr"], R["fact"], R["sweeps"], R["res"], R["wall"]))
    if i % 20 == 0:
        print(i, f.split('/')[-1], rows[-1], flush=True)
A = np.array(rows); np.save(out, A)
print(f"# {len(rows)} steps: NSGS sweeps {A[:,1].sum():.0f} wall {A[:,3].sum():.2f} s unconv {(A[:,2]>1e-6).sum():.0f} | "
      f"TNNMG outer {A[:,4].sum():.0f} (median {np.median(A[:,4]):.0f}, max {A[:,4].max():.0f}) corr {A[:,5].sum():.0f} "
      f"fact {A[:,6].sum():.0f} sweeps {A[:,7].sum():.0f} wall {A[:,9].sum():.2f} s unconv {(A[:,8]>1e-6).sum():.0f}")
