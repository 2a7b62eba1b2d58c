#!/usr/bin/python3
"""Bouncing ball with Siconos (Debian python3-siconos), Moreau-Jean OSI + LCP.

Run with Debian's interpreter:
    /usr/bin/python3 benchmarks/peers/siconos_bouncing_ball.py [h ...]

Model (adapted from siconos-tutorials examples/mechanics/BouncingBall/BouncingBallTS.py):
  sphere radius r=0.1 m, mass m=1 kg, dropped from rest with gap h0 = 1.0 m
  (centre at z = h0 + r), gravity g = 9.81, Newton restitution e = 0.8,
  MoreauJeanOSI(theta=0.5), LCP one-step problem (default solver: Lemke),
  T = 10 s.
Reports wall time of the time loop, apex heights of the first bounces vs
analytic h_k = h0 e^(2k), first-impact time, and the time after which the
ball stays on the ground vs the analytic Zeno time
  t_inf = sqrt(2 h0/g) (1+e)/(1-e).
"""
import math
import sys
import time

import numpy as np
import siconos.kernel as sk


def run(h, T=10.0, e=0.8, theta=0.5, r=0.1, m=1.0, g=9.81, h0=1.0, solver=None):
    x = [h0 + r, 0.0, 0.0]        # [z, x, rotation]; only z matters
    v = [0.0, 0.0, 0.0]
    mass = np.eye(3) * m
    mass[2, 2] = 2.0 / 5.0 * m * r * r
    ball = sk.LagrangianLinearTIDS(x, v, mass)
    ball.setFExtPtr([-m * g, 0.0, 0.0])

    # gap y = z - r  (H q + b)
    relation = sk.LagrangianLinearTIR(np.array([[1.0, 0.0, 0.0]]), [-r])
    inter = sk.Interaction(sk.NewtonImpactNSL(e), relation)

    nsds = sk.NonSmoothDynamicalSystem(0.0, T)
    nsds.insertDynamicalSystem(ball)
    nsds.link(inter, ball)

    osi = sk.MoreauJeanOSI(theta)
    td = sk.TimeDiscretisation(0.0, h)
    lcp = sk.LCP() if solver is None else sk.LCP(solver)
    s = sk.TimeStepping(nsds, td, osi, lcp)

    N = int(round(T / h))
    zs = np.empty(N + 1)
    ts = np.empty(N + 1)
    q = ball.q()
    zs[0] = q[0] - r
    ts[0] = 0.0
    k = 1
    t_start = time.perf_counter()
    while s.hasNextEvent() and k <= N:
        s.computeOneStep()
        ts[k] = s.nextTime()
        zs[k] = ball.q()[0] - r
        k += 1
        s.nextStep()
    wall = time.perf_counter() - t_start
    return ts[:k], zs[:k], wall


def apexes(ts, zs, nmax=6):
    """local maxima of the gap after the first impact (strict peaks)"""
    out = []
    for i in range(1, len(zs) - 1):
        if zs[i] > zs[i - 1] and zs[i] >= zs[i + 1] and zs[i] > 1e-6:
            out.append((ts[i], zs[i]))
            if len(out) >= nmax:
                break
    return out


def main():
    hs = [float(a) for a in sys.argv[1:]] or [1e-3, 1e-4]
    e, h0, g = 0.8, 1.0, 9.81
    t1 = math.sqrt(2 * h0 / g)
    tinf = t1 * (1 + e) / (1 - e)
    import siconos
    print("siconos version:", siconos.version, "(Debian python3-siconos)")
    print(f"analytic: first impact t1={t1:.5f} s, Zeno time t_inf={tinf:.5f} s")
    for h in hs:
        ts, zs, wall = run(h, e=e, h0=h0, g=g)
        n = len(ts) - 1
        print(f"\nh={h:g}: {n} steps, loop wall time {wall:.3f} s "
              f"({1e6 * wall / n:.2f} us/step)")
        # first impact: first local minimum of the gap (velocity reversal)
        idx = int(np.argmax(zs[1:] > zs[:-1]))
        print(f"  first impact (first gap minimum) at t={ts[idx]:.5f} "
              f"(analytic {t1:.5f}), gap there {zs[idx]:.3e}")
        for kk, (ta, za) in enumerate(apexes(ts, zs), start=1):
            ref = h0 * e ** (2 * kk)
            print(f"  apex {kk}: t={ta:.4f} z={za:.6f}  analytic {ref:.6f}  "
                  f"rel.err {abs(za - ref) / ref:.2e}")
        # rest time: last time the gap exceeds a tolerance
        tol = 10 * g * h * h
        above = np.nonzero(zs > tol)[0]
        t_rest = ts[above[-1]] if len(above) else 0.0
        print(f"  last time gap > {tol:.1e}: t={t_rest:.4f} (analytic t_inf {tinf:.4f})")
        print(f"  min gap (penetration) {zs.min():.3e}, final gap {zs[-1]:.3e}")


if __name__ == "__main__":
    main()
