"""Fixed grasp, in process: per-step midpoint weld errors and the alternating part of the
weld wrench for each beta. usage: python fg_diag.py CHECKOUT [h] [betas...]"""
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1]); sys.path.insert(0, "/work/notes/s5/beta-scripts")
import nsmb.cooperative.engine_closure as ec
from nsmb.scenes.fixed_grasp import simulate as fg, errors
from gmid import weld_errors
h = float(sys.argv[2]) if len(sys.argv) > 2 else 1e-4
betas = [float(b) for b in sys.argv[3:]] or [1.0, 0.5]
cap = {}
orig = ec.simulate
def wrapped(model, s0, **kw):
    r = orig(model, s0, **kw); cap["r"] = r; cap["model"] = model; return r
ec.simulate = wrapped
def alt(x):  # amplitude of the (-1)^k component: second difference / 4
    d2 = (x[2:] - 2 * x[1:-1] + x[:-2]) / 4.0
    return float(np.sqrt(np.mean(d2 ** 2)))
for beta in betas:
    res, p = fg(h=h, bilateral_beta=beta, record_every=1, t_final=1.0)
    r, m = cap["r"], cap["model"]
    gM, gE = weld_errors(m, r, h)
    n = gM.shape[0]
    late = slice(int(0.7 / h), n)
    mid = slice(int(0.2 / h), int(0.45 / h))
    out = dict(beta=beta, h=h)
    for name, sl in (("free", mid), ("late", late)):
        g = gM[sl]
        i = np.argmax(np.abs(g).max(axis=0))
        x = g[:, i]
        big = np.abs(x[1:]) > 1e-14
        s = np.sign(x)
        out[name] = dict(gM_max=float(np.abs(g).max()), flip_frac=float(np.count_nonzero((s[1:] * s[:-1] < 0) & big) / len(x)),
                         gM_alt=max(alt(g[:, j]) for j in range(g.shape[1])),
                         gE_max=float(np.abs(gE[sl]).max()),
                         LB_alt_N=max(alt(r.lambda_b[sl, j] / h) for j in range(12)))
    e = errors(res)
    L = res.t >= 0.9
    out["late_df_I_max"] = float(np.abs(e["df_I"][L]).max())
    out["late_df_I_even_odd"] = [float(np.abs(e["df_I"][L][0::2]).mean()), float(np.abs(e["df_I"][L][1::2]).mean())]
    out["end_df_I"] = float(np.abs(e["df_I"][-1]).max())
    out["end_df_I_mean2"] = float(np.abs(0.5 * (e["df_I"][-1] + e["df_I"][-2])).max())
    print(json.dumps(out), flush=True)
