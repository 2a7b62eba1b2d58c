"""Planar: an RR arm with a disk welded to its tip falls onto a rigid floor (tests/engine
test_projection fixture), plain step, beta x h. usage: python m_pfloor_planar.py CHECKOUT"""
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from nsmb.model import ChainBody, Contact, HalfPlane, Model, RigidBody, State, Weld, Disk
from nsmb.robots.planar import planar_rr
from nsmb.simulate import simulate
chain = planar_rr(base=(0.0, 0.5))
q_arm = np.array([-1.3, 0.5])
tip = chain.point(q_arm)
phi = float(q_arm.sum())
for mu in (0.3, 0.0):
    model = Model(bodies=(ChainBody("arm", chain), RigidBody("disk", 0.5, 0.0025, Disk(0.1))),
                  obstacles=(HalfPlane("ground", (0.0, tip[1] - 0.1 - 1e-3)),),
                  contacts=(Contact("disk", "ground", mu=mu),),
                  constraints=(Weld("arm", "disk", (0.3, 0.0), (0.0, 0.0), phi),))
    s0 = State(0.0, [*q_arm, *tip, 0.0], np.zeros(5))
    for beta in (1.0, 0.5, 0.0):
        for h in (1e-3, 5e-4):
            tr = simulate(model, s0, h=h, t_final=2.0, bilateral_beta=beta)
            rest = tr.t[1:] > 1.0
            weld = np.array([np.linalg.norm(chain.point(q[:2]) - q[2:4]) for q in tr.q])
            print(json.dumps(dict(mu=mu, beta=beta, h=h, unconv=int(tr.n_unconverged),
                u_end=float(np.abs(tr.u[-1]).max()), u_late_max=float(np.abs(tr.u[1:][rest]).max()),
                zeroLN_frac=float(np.count_nonzero(tr.lambda_n[rest, 0] == 0) / rest.sum()),
                gap_end=float(tr.gap[-1, 0]), weld_end=float(weld[-1]), weld_max=float(weld.max()),
                us=float(tr.metadata.get("us_per_step", np.nan)))), flush=True)
