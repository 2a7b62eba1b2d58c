"""compare-grasps weld forces vs the acceleration-level solve (the test's quantities, printed),
for the current default beta and beta = 1.  Usage: python cg_weld_check.py CHECKOUT"""
import sys
sys.path.insert(0, sys.argv[1])
sys.path.insert(0, sys.argv[1] + "/tests/fixed")
import numpy as np  # noqa: E402
import test_compare_grasps as T  # noqa: E402

for step, t_end in ((0.0, 0.15), (0.05, 0.21)):
    p = T.s1_params(step=step)
    r = T.run_pair(p, t_end)
    tw, h = r.fixed, p.h
    qm, u = 0.5 * (tw.q[-2] + tw.q[-1]), tw.u[-1]
    ctrl = T.grasp_controller(p)
    ctrl.reset()
    tau = ctrl(tw.t[-2] + 0.5 * h, qm, u, T.Sensors(h=h))
    lam = T.weld_forces_acceleration_level(p, T.build_model(p, "weld"), qm, u, tau)
    eng = tw.lambda_b[-1] / h
    d = np.abs(lam - eng).max()
    print(f"step {step}: max |diff| {d:.2e} N, relative {d / np.abs(eng).max():.2e}", flush=True)

# the same with beta = 1 (nsmb.simulate.simulate is imported inside run_pair)
import functools  # noqa: E402

import nsmb.simulate as S  # noqa: E402

_sim = S.simulate
S.simulate = functools.partial(_sim, bilateral_beta=1.0)
print("beta = 1:")
for step, t_end in ((0.0, 0.15), (0.05, 0.21)):
    p = T.s1_params(step=step)
    r = T.run_pair(p, t_end)
    tw, h = r.fixed, p.h
    qm, u = 0.5 * (tw.q[-2] + tw.q[-1]), tw.u[-1]
    ctrl = T.grasp_controller(p)
    ctrl.reset()
    tau = ctrl(tw.t[-2] + 0.5 * h, qm, u, T.Sensors(h=h))
    lam = T.weld_forces_acceleration_level(p, T.build_model(p, "weld"), qm, u, tau)
    eng = tw.lambda_b[-1] / h
    d = np.abs(lam - eng).max()
    print(f"step {step}: max |diff| {d:.2e} N, relative {d / np.abs(eng).max():.2e}", flush=True)
S.simulate = _sim
