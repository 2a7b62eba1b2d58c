"""Fixed grasp as tests/fixed's full_run (record_every=5): end figures and the alternating part
of the recorded grasp wrench over t >= 0.9 s, per beta and solver. usage: fg_rec5.py CHECKOUT"""
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from nsmb.scenes.fixed_grasp import simulate, summarize
for solver in ("prox", "cholesky"):
    for beta in (1.0, 0.5):
        res, p = simulate(solver=solver, t_final=1.0, record_every=5, bilateral_beta=beta)
        s = summarize(res)
        late = res.t >= 0.9
        H = res.h[late]
        d2 = (H[2:] - 2 * H[1:-1] + H[:-2]) / 4
        print(json.dumps(dict(solver=solver, beta=beta, end_df_I=s["end_df_I"], end_dmu_I=s["end_dmu_I"],
              alt_h_rms=float(np.sqrt((d2 ** 2).mean())), alt_h_max=float(np.abs(d2).max()),
              drift=s["engine"]["max_drift_p"], us=s["us_per_step"], sweeps=s["engine"]["mean_iterations"])), flush=True)
