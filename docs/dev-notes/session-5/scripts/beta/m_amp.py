"""Free welded pendulum (0.5 rad, off 5 cm): amplitude by parabolic interpolation of the
turning points, first vs last over 10 s, beta x h. usage: python m_amp.py CHECKOUT"""
import sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from tests.fixed.test_spatial_step import _welded_pendulum
from nsmb.spatial import simulate
m, s0, T0 = _welded_pendulum(q0=-np.pi / 2 + 0.5, off=0.05)
def amps(x):
    i = np.nonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]))[0] + 1
    a, b, c = x[i - 1], x[i], x[i + 1]
    return b + (a - c) ** 2 / (8 * (2 * b - a - c))  # vertex of the parabola
for beta in (1.0, 0.5):
    for h in (1e-3, 5e-4, 2.5e-4):
        r = simulate(m, s0, h=h, t_final=10.0, beta=beta)
        A = amps(r.q[:, 0] + np.pi / 2)
        print(f"beta={beta} h={h:g} amp first {A[0]:.10f} last {A[-1]:.10f} change {A[-1]-A[0]:.2e} n={len(A)}", flush=True)
