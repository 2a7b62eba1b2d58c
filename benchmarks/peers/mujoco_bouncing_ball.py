"""Bouncing ball in MuJoCo (pip `mujoco`, tested with 4.0.1) with restitution
approximated through the direct ("negative") solref format.

Setup: sphere r = 0.1 m, m = 1 kg, dropped from rest with gap h0 = 1.0 m
(centre at z = h0 + r), plane at z = 0, g = 9.81, target restitution e = 0.8,
T = 10 s, timesteps 1e-3 and 1e-4.

MuJoCo contacts are soft: during contact the constraint-space dynamics are
  a + d (b v + k r) = (1 - d) a0                       (MuJoCo doc/modeling.rst)
With solref = (-stiffness, -damping) and a constant impedance
d = d0 = dwidth (solimp = "d d w 0.5 2"), the effective model is a
mass-normalised linear spring-dashpot  r'' + damping r' + stiffness r = (1-d) a0.
For a linear spring-dashpot the restitution is e = exp(-zeta pi / sqrt(1-zeta^2)),
zeta = -ln e / sqrt(pi^2 + ln^2 e), damping = 2 zeta sqrt(stiffness).
Because the normal force is clamped at zero and the discretisation is
semi-implicit, the realised e differs slightly; the script also calibrates
the damping by bisection so that the first rebound apex equals h0 e^2.

Usage: ``python benchmarks/peers/mujoco_bouncing_ball.py`` (prints a skip line without mujoco).
"""
import math
import time

import numpy as np

try:
    import mujoco
except ImportError:  # the bench prints the skip; run directly, say so and stop
    mujoco = None

R, M, G, H0, E, T = 0.1, 1.0, 9.81, 1.0, 0.8, 10.0

XML = """
<mujoco>
  <option timestep="{h}" gravity="0 0 -{g}" integrator="{integ}"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="ball" pos="0 0 {z0}">
      <freejoint/>
      <geom name="ball" type="sphere" size="{r}" mass="{m}"
            solref="-{k} -{c}" solimp="{d} {d} 0.001 0.5 2"/>
    </body>
  </worldbody>
</mujoco>
"""


def zeta_for(e):
    le = math.log(e)
    return -le / math.sqrt(math.pi ** 2 + le ** 2)


def make(h, k, c, d=0.99, integ="Euler"):
    xml = XML.format(h=h, g=G, z0=H0 + R, r=R, m=M, k=k, c=c, d=d, integ=integ)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    return model, data


def simulate(h, k, c, T=T, record=True, **kw):
    model, data = make(h, k, c, **kw)
    n = int(round(T / h))
    if not record:
        t0 = time.perf_counter()
        mujoco.mj_step(model, data, nstep=n)   # loop inside C
        return None, time.perf_counter() - t0
    z = np.empty(n + 1)
    z[0] = data.qpos[2] - R
    t0 = time.perf_counter()
    for i in range(n):
        mujoco.mj_step(model, data)
        z[i + 1] = data.qpos[2] - R
    wall = time.perf_counter() - t0
    return z, wall


def apexes(z, h, nmax=6):
    out = []
    for i in range(1, len(z) - 1):
        if z[i] > z[i - 1] and z[i] >= z[i + 1] and z[i] > 1e-4 and i * h > 0.1:
            out.append((i * h, z[i]))
            if len(out) >= nmax:
                break
    return out


def calibrate(h, k, target=H0 * E ** 2, iters=30):
    """bisection on the damping so the first apex equals h0 e^2"""
    lo, hi = 0.0, 4.0 * math.sqrt(k)
    for _ in range(iters):
        c = 0.5 * (lo + hi)
        z, _ = simulate(h, k, c, T=1.5)
        a = apexes(z, h, 1)
        if not a:                 # no rebound -> too much damping
            hi = c
            continue
        if a[0][1] > target:
            lo = c
        else:
            hi = c
    return 0.5 * (lo + hi)


def report(h, k, c, label):
    z, wall = simulate(h, k, c)
    _, wall_c = simulate(h, k, c, record=False)
    n = int(round(T / h))
    print(f"\n[{label}] h={h:g} stiffness={k:g} damping={c:.4f}")
    print(f"  python loop (recording z): {wall:.3f} s ({1e6*wall/n:.2f} us/step); "
          f"mj_step(nstep=N) in C: {wall_c:.3f} s ({1e6*wall_c/n:.2f} us/step)")
    ap = apexes(z, h)
    for kk, (ta, za) in enumerate(ap, start=1):
        ref = H0 * E ** (2 * kk)
        print(f"  apex {kk}: t={ta:.4f} z={za:.6f} analytic {ref:.6f} rel.err {abs(za-ref)/ref:.2e}"
              f"  e_eff(k)={math.sqrt(za/ (ap[kk-2][1] if kk > 1 else H0)):.4f}")
    print(f"  max penetration {-z.min():.3e} m, final gap {z[-1]:.3e} m")
    return ap


def main():
    if mujoco is None:
        print("# MuJoCo peer skipped: mujoco is not installed (pip install mujoco)")
        return
    print("mujoco", mujoco.__version__)
    zeta = zeta_for(E)
    print(f"target e={E}, zeta={zeta:.5f}; analytic apexes h0 e^(2k); "
          f"Zeno time {math.sqrt(2*H0/G)*(1+E)/(1-E):.4f} s")
    for h in (1e-3, 1e-4):
        for k in (1e4, 1e5, 1e6):
            if k * h * h > 1.0:     # omega h > 1: skip unresolved stiff contact
                continue
            c = 2 * zeta * math.sqrt(k)
            report(h, k, c, "formula")
        k = 1e5
        c_cal = calibrate(h, k)
        report(h, k, c_cal, "calibrated")


if __name__ == "__main__":
    main()
