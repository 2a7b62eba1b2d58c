"""Planar engine, compare-grasps' welded/pinned disk: beta x h.
usage: python m_planar.py CHECKOUT [t_final]"""
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from nsmb.model import State
from nsmb.reference_step import _bilateral_rows
from nsmb.scenes.compare_grasps import build_model, grasp_forces
from nsmb.scenes.nonfixed_grasp_control import grasp_controller
from nsmb.scenes.nonfixed_grasp_params import initial_state, s1_params
from nsmb.simulate import simulate
T = float(sys.argv[2]) if len(sys.argv) > 2 else 0.5
def alt(x):
    d2 = (x[2:] - 2 * x[1:-1] + x[:-2]) / 4.0
    return float(np.sqrt(np.mean(d2 ** 2)))
for fixed in ("weld", "pin"):
    for h in (4e-5, 2e-5, 1e-5):
        for beta in (1.0, 0.5, 0.0):
            p = s1_params(step=0.05, h=h)
            q0, u0 = initial_state(p)
            m = build_model(p, fixed)
            tr = simulate(m, State(0.0, q0.copy(), u0.copy()), h=h, t_final=T,
                          controller=grasp_controller(p), tol=p.tol, gap_tol=p.gap_tol,
                          bilateral_beta=beta)
            n = len(tr.t) - 1
            ks = list(range(max(0, n - 2000), n))  # the last 2000 steps: g_B at q_M
            gM = np.array([_bilateral_rows(m, tr.q[k] + 0.5 * h * tr.u[k])[0] for k in ks])
            gE = np.array([_bilateral_rows(m, tr.q[k + 1])[0] for k in ks])
            i = int(np.argmax(np.abs(gM).max(axis=0)))
            x = gM[:, i]
            big = np.abs(x) > 1e-12
            flips = np.count_nonzero((np.sign(x[1:]) * np.sign(x[:-1]) < 0) & big[1:] & big[:-1])
            fn, mom = grasp_forces(p, tr, fixed)
            lb = tr.lambda_b[ks] / h
            settle = tr.t[1:] > 0.05
            print(json.dumps(dict(fixed=fixed, h=h, beta=beta, unconv=int(tr.n_unconverged),
                gM_max=float(np.abs(gM).max()), gE_max=float(np.abs(gE).max()),
                flip_frac=flips / len(x), gM_alt=max(alt(gM[:, j]) for j in range(gM.shape[1])),
                LB_alt_N=max(alt(lb[:, j]) for j in range(lb.shape[1])),
                fn_end=fn[-1].tolist(), mom_end=mom[-1].tolist(),
                min_fn=float(fn[settle].min()), max_fn=float(fn[settle].max()),
                max_mom=float(np.abs(mom[settle]).max()),
                disk_end=tr.q[-1, 2:5].tolist(),
                us=float(tr.metadata.get("us_per_step", np.nan)))), flush=True)
