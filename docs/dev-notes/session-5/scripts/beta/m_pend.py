"""Welded pendulum (tests/fixed fixture): beta x h, free swing and on a rigid floor.
usage: python m_pend.py CHECKOUT"""
import json, sys, time
import numpy as np
sys.path.insert(0, sys.argv[1]); sys.path.insert(0, "/work/notes/s5/beta-scripts")
from tests.fixed.test_spatial_step import _welded_pendulum, _period
from nsmb.spatial import Frame, PointContact, SpatialModel, simulate
from nsmb.robots import ee_pose
from gmid import weld_errors, flip_stats
def line(**kw): print(json.dumps(kw), flush=True)
m, s0, T0 = _welded_pendulum(q0=-np.pi / 2 + 0.5, off=0.05)
# reference period at 0.5 rad: finest h, beta=1 and 0.5 agree? use h=1.25e-4 of each
for beta in (1.0, 0.5, 0.0):
    for h in (1e-3, 5e-4, 2.5e-4, 1.25e-4):
        r = simulate(m, s0, h=h, t_final=5.0, beta=beta)
        gM, gE = weld_errors(m, r, h)
        fs = flip_stats(gM, 10)
        th = r.q[:, 0] + np.pi / 2
        E = None
        line(case="pend-free", beta=beta, h=h, status=r.status, period=_period(r.t, th),
             amp_end=float(np.abs(th[-int(2 / h):]).max()),
             drift_E=float(r.drift[:, 0].max()), gM_max=fs["max_abs"], flip=fs["flip_frac"],
             alt_rms=fs["alt_rms"], mean_rms=fs["mean_rms"], us=round(r.us_per_step, 1))
m0, s0f, _ = _welded_pendulum(q0=-np.pi / 2 + 0.5)
z_floor = ee_pose(m0.chains[0], [-np.pi / 2 + 0.3])[2, 3] - 0.05
floor = PointContact(Frame.body(0), 0.05, (0, 0, z_floor), (0, 0, 1))
mf = SpatialModel(chains=m0.chains, bodies=m0.bodies, welds=m0.welds, contacts=(floor,))
for beta in (1.0, 0.5, 0.0):
    for h in (1e-3, 5e-4):
        r = simulate(mf, s0f, h=h, t_final=2.0, beta=beta)
        rest = r.t[1:] > 0.5
        gM, gE = weld_errors(mf, r, h)
        fs = flip_stats(gM, int(0.5 / h))
        line(case="pend-floor", beta=beta, h=h, status=r.status, u_end=float(np.abs(r.u[-1]).max()),
             th_end=float(r.q[-1, 0] + np.pi / 2), gap_end=float(r.gap[-1, 0]),
             zeroLN_frac=float(np.count_nonzero(r.lambda_n[rest, 0] == 0) / rest.sum()),
             drift_E_end=float(r.drift[-1, 0]), gM_end=float(np.abs(gM[-1]).max()), flip=fs["flip_frac"],
             unconv=int(r.unconverged_steps))
