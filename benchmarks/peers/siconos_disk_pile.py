#!/usr/bin/python3
"""Siconos peer benchmark: 2-D "disk pile" (N rigid disks falling into a box).

What it measures
    Cost of one Moreau-Jean time step of Siconos 4.x (Debian python3-siconos) on a
    many-body frictional impact scene, as a function of N:
      * N disks, radius 0.05 m, mass 1 kg, uniform-disk inertia m r^2 / 2,
        gravity 9.81 m/s^2 along -y, zero initial velocities, regular grid above
        the floor with a small seeded (deterministic) jitter;
      * a box made of the floor y = 0 and two walls x = 0, x = W with
        W = max(1.0, sqrt(N) * 0.12) m;
      * Coulomb friction mu = 0.3 and Newton restitution e = 0.5 on every contact
        (NewtonImpactFrictionNSL, 2-D);
      * MoreauJeanOSI(theta = 0.5), TimeStepping with one Newton iteration per
        step (the relations are linearised once per step), h = 1e-3 s, T = 2 s;
      * one-step problem FrictionContact(2) solved by Siconos' default 2-D NSGS
        (SICONOS_FRICTION_2D_NSGS, tol 1e-4, at most 1000 sweeps), sparse-block
        Delassus storage, warm start from the previous step;
      * broad phase: Siconos' native SpaceFilter (spatial hashing, Teschner et al.
        2003) with the native 2-D bodies Disk / DiskDiskR / DiskPlanR, so the
        neighbour search costs O(N) per step, not O(N^2).
    The timed region is the time-stepping loop only (computeOneStep + nextStep and
    a few cheap counters); scene construction and the sanity sampling are not timed.

How to run (Debian's interpreter; the package is built for it)
    /usr/bin/python3 benchmarks/peers/siconos_disk_pile.py N [N ...] [--h H] [--T T]
        [--stub-graph-checks] [--progress STEPS] [--sample STEPS] [--seed S]
    e.g. /usr/bin/python3 benchmarks/peers/siconos_disk_pile.py 10 100 --T 2
         /usr/bin/python3 benchmarks/peers/siconos_disk_pile.py 1000 --T 0.4 --progress 100

Output: one line per N with
    N, steps, active contacts at the end and mean over the run (index set 1, i.e.
    the contacts in the FrictionContact problem), loop wall time [s], us/step,
    us per contact per step (= wall / steps / mean contacts), solver info (steps
    whose NSGS residual stayed above tol, mean NSGS sweeps, kernel warnings), final
    kinetic energy [J], dE+ (largest rise of KE + m g y between two samples [J];
    the contacts only dissipate, so this should stay near 0), and the sanity check:
    all disk centres inside the box at the end, max penetration [m] at the end and
    over the sampled states (every --sample steps, untimed).

Notes
    * Length unit. In Siconos 4.4 SpaceFilter takes its cell size and bounding-box
      factor as unsigned integers, so a cell of 1 m would hold ~100 disks. The scene
      is therefore built in units of one disk radius (length scale L = 1/r per
      metre; gravity g/r, inertia m*1^2/2 in those units). This is an exact rescaling
      of the same problem (the NSGS error is relative), and every reported length or
      energy is converted back to SI units.
    * BLAS threads are pinned to 1 (OPENBLAS_NUM_THREADS / OMP_NUM_THREADS, unless
      already set): spinning BLAS threads otherwise cost ~25 % at N = 100.
    * SpaceFilter (4.4) runs twice per step (Simulation::initialize and
      TimeStepping::initializeNewtonLoop) and allocates a new DiskDiskR / DiskPlanR
      per candidate pair and call; it links pairs closer than r1 + r2 (disk-disk)
      or r (disk-line) into index set 0, and the OSI activates those predicted to
      close (index set 1 = the "active contacts" counted here). With bboxfactor 2
      some contacts were missed; bboxfactor 3 (box +-3r) gives a complete set.
    * Debian builds Siconos without -DNDEBUG, so assert() is live. In particular
      SiconosGraph::remove_vertex (called whenever an interaction leaves an index
      set) runs O(V+E) whole-graph consistency checks (adjacent_vertices_ok,
      state_assert) inside assert(); this makes index-set maintenance scale
      super-linearly and dominates the step at N = 1000 (~90 % of the profile
      samples at t = 0.3 s). The default run measures the package as installed. The opt-in flag
      --stub-graph-checks compiles (with cc) a tiny LD_PRELOAD library that replaces
      those two check functions by "return true" and re-executes the script: a
      diagnostic estimate of a release build (other asserts stay on), with
      identical trajectories.
    * Kernel warnings (e.g. "Non smooth solver warning") are written by the C++ code
      to stdout; during the timed loop they are sent to a temporary file and only
      counted ("kwarn") so that the table stays readable.
"""
import os
import subprocess

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import sys
import tempfile
import time

import numpy as np
import siconos.kernel as sk
import siconos.numerics as sn
from siconos.mechanics.collision.bodies import Disk
from siconos.mechanics.collision.native import SpaceFilter

# Mangled names of the two debug-only graph checks of Siconos 4.4 (SiconosGraph.hpp,
# used only inside assert()), for the two graph types (interactions / systems).
_GRAPH_CHECKS = [
    f"_ZNK12SiconosGraphISt10shared_ptrI{a}E{b}{c}15GraphPropertiesE{fn}"
    for a, b, c in (("11InteractionES0_I15DynamicalSystem", "21InteractionProperties",
                     "25DynamicalSystemProperties"),
                    ("15DynamicalSystemES0_I11Interaction", "25DynamicalSystemProperties",
                     "21InteractionProperties"))
    for fn in ("12state_assertEv", "20adjacent_vertices_okEv")]


def reexec_with_stubbed_graph_checks():
    """Build an LD_PRELOAD library whose versions of the graph checks return true,
    then re-execute this script under it (once)."""
    if os.environ.get("DISKPILE_STUBBED") == "1":
        return
    d = tempfile.mkdtemp(prefix="diskpile_stub_")
    src, lib = os.path.join(d, "stub.c"), os.path.join(d, "stub.so")
    with open(src, "w") as f:
        for i, name in enumerate(_GRAPH_CHECKS):
            f.write(f'int stub{i}(void) __asm__("{name}");\nint stub{i}(void) {{ return 1; }}\n')
    subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", lib, src], check=True)
    env = dict(os.environ, DISKPILE_STUBBED="1",
               LD_PRELOAD=(lib + " " + os.environ.get("LD_PRELOAD", "")).strip())
    sys.stdout.flush()
    os.execve(sys.executable, [sys.executable] + sys.argv, env)


BBOX_FACTOR = 3  # SpaceFilter: a disk is hashed into every cell its +-3r box touches
CELL_SIZE = 2    # SpaceFilter: cell edge in internal units (= one diameter)


def build(N, h, T, radius=0.05, mass=1.0, g=9.81, mu=0.3, e=0.5, theta=0.5,
          tol=1e-4, maxiter=1000, seed=0):
    """Create the Siconos model; returns a dict with the simulation and handles."""
    L = 1.0 / radius                       # internal length units per metre
    r = radius * L                         # = 1
    W = max(1.0, np.sqrt(N) * 0.12) * L    # box width (internal units)

    # initial grid: pitch 2.2 r, first row one radius above the floor contact
    pitch, jit = 2.2 * r, 0.05 * r
    ncol = max(1, int((W - 2.0 * r) // pitch))
    x0 = 0.5 * (W - (ncol - 1) * pitch)
    rng = np.random.default_rng(seed)
    jitter = rng.uniform(-jit, jit, size=(N, 2))

    nsds = sk.NonSmoothDynamicalSystem(0.0, T)
    disks = []
    for i in range(N):
        col, row = i % ncol, i // ncol
        x = x0 + col * pitch + jitter[i, 0]
        y = 2.0 * r + row * pitch + jitter[i, 1]
        d = Disk(r, mass, [x, y, 0.0], [0.0, 0.0, 0.0])   # mass matrix diag(m, m, m r^2/2)
        d.setFExtPtr([0.0, -mass * g * L, 0.0])          # weight, in internal units
        nsds.insertDynamicalSystem(d)
        disks.append(d)

    # static lines A x + B y + C = 0 for SpaceFilter (columns A, B, C, xC, yC, width;
    # width 0 = infinite line): floor, left wall, right wall
    plans = np.array([[0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
                      [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                      [1.0, 0.0, -W, W, 0.0, 0.0]])
    broad = SpaceFilter(BBOX_FACTOR, CELL_SIZE, plans)
    # NewtonImpactFrictionNSL(e_normal, e_tangential, mu, contact dimension)
    broad.insertNonSmoothLaw(sk.NewtonImpactFrictionNSL(e, 0.0, mu, 2), 0, 0)

    osi = sk.MoreauJeanOSI(theta)
    fc = sk.FrictionContact(2)                 # default solver: SICONOS_FRICTION_2D_NSGS
    fc.setMStorageType(sn.NM_SPARSE_BLOCK)     # sparse-block Delassus -> fc2d_nsgs_sbm
    fc.setMaxSize(2 * 6 * N)
    fc.setKeepLambdaAndYState(True)            # warm start
    so = fc.numericsSolverOptions()
    so.iparam[sn.SICONOS_IPARAM_MAX_ITER] = maxiter
    so.dparam[sn.SICONOS_DPARAM_TOL] = tol

    sim = sk.TimeStepping(nsds, sk.TimeDiscretisation(0.0, h), osi, fc)
    sim.insertInteractionManager(broad)
    sim.setNewtonMaxIteration(1)
    return dict(sim=sim, fc=fc, so=so, disks=disks, nsds=nsds, broad=broad,
                L=L, r=r, W=W, mass=mass, g=g, tol=tol)


def state(m):
    """Positions (internal units) and velocities of all disks."""
    q = np.array([d.q() for d in m["disks"]])
    v = np.array([d.velocity() for d in m["disks"]])
    return q, v


def penetration(q, m):
    """Max penetration [internal units] of disk-disk and disk-wall/floor pairs, and
    whether every disk centre is inside the box. O(N) cell grid."""
    r, W = m["r"], m["W"]
    x, y = q[:, 0], q[:, 1]
    pen = max(0.0, float(np.max(r - y)), float(np.max(r - x)), float(np.max(x + r - W)))
    inside = bool(np.all((x > 0.0) & (x < W) & (y > 0.0)))
    cell = 2.0 * r
    keys = np.floor(q[:, :2] / cell).astype(np.int64)
    grid = {}
    for i, k in enumerate(map(tuple, keys)):
        grid.setdefault(k, []).append(i)
    grid = {k: np.array(v) for k, v in grid.items()}
    for (ci, cj), idx in grid.items():
        for di, dj in ((0, 0), (1, 0), (0, 1), (1, 1), (1, -1)):
            jdx = grid.get((ci + di, cj + dj))
            if jdx is None:
                continue
            dx = q[idx, 0][:, None] - q[jdx, 0][None, :]
            dy = q[idx, 1][:, None] - q[jdx, 1][None, :]
            gap = np.hypot(dx, dy) - 2.0 * r
            if di == 0 and dj == 0:
                gap = gap[np.triu_indices(len(idx), 1)]
            if gap.size:
                pen = max(pen, float(-gap.min()))
    return pen, inside


def kinetic(v, m):
    """Kinetic energy [J] (velocities in internal units / s)."""
    L, mass, r = m["L"], m["mass"], m["r"]
    I = 0.5 * mass * r * r
    return float(0.5 * mass * np.sum(v[:, :2] ** 2) + 0.5 * I * np.sum(v[:, 2] ** 2)) / L ** 2


def run(N, h, T, sample=100, progress=0, **kw):
    m = build(N, h, T, **kw)
    sim, fc, so, L = m["sim"], m["fc"], m["so"], m["L"]
    tol = m["tol"]
    IT, RES = sn.SICONOS_IPARAM_ITER_DONE, sn.SICONOS_DPARAM_RESIDU

    steps, nc_sum, nc, n_unconv, it_sum, n_solved = 0, 0, 0, 0, 0, 0
    pen_max, e_prev, e_rise = 0.0, None, 0.0
    wall = 0.0

    # C++ kernel messages go to fd 1: park them in a temporary file during the loop
    sys.stdout.flush()
    log = tempfile.TemporaryFile(mode="w+")
    saved_fd = os.dup(1)
    os.dup2(log.fileno(), 1)
    try:
        while sim.hasNextEvent():
            t0 = time.perf_counter()
            sim.computeOneStep()
            if fc.hasInteractions():          # index set 1 not empty: a problem was solved
                nc = fc.getSizeOutput() // 2
                n_solved += 1
                it_sum += so.iparam[IT]
                if so.dparam[RES] > tol:
                    n_unconv += 1
            else:
                nc = 0
            sim.nextStep()
            wall += time.perf_counter() - t0
            steps += 1
            nc_sum += nc
            if progress and steps % progress == 0:
                print(f"  N={N} step {steps} t={steps * h:.3f} s  contacts {nc}  "
                      f"loop wall {wall:.1f} s", file=sys.stderr, flush=True)
            if steps % sample == 0:               # untimed sanity sampling
                q, v = state(m)
                pen_max = max(pen_max, penetration(q, m)[0])
                E = kinetic(v, m) + m["mass"] * m["g"] * float(np.sum(q[:, 1])) / L
                if e_prev is not None:
                    e_rise = max(e_rise, E - e_prev)
                e_prev = E
    finally:
        sys.stdout.flush()
        os.dup2(saved_fd, 1)
        os.close(saved_fd)
    log.seek(0)
    kwarn = sum(1 for line in log if "warning" in line.lower())
    log.close()

    q, v = state(m)
    pen_end, inside = penetration(q, m)
    pen_max = max(pen_max, pen_end)
    return dict(N=N, steps=steps, nc_end=nc, nc_mean=nc_sum / max(steps, 1), wall=wall,
                us_step=1e6 * wall / max(steps, 1),
                us_contact=1e6 * wall / max(nc_sum, 1),
                unconv=n_unconv, it_mean=it_sum / max(n_solved, 1), kwarn=kwarn,
                ke_end=kinetic(v, m), e_rise=e_rise, inside=inside,
                pen_end=pen_end / L, pen_max=pen_max / L)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("N", type=int, nargs="+", help="numbers of disks")
    ap.add_argument("--h", type=float, default=1e-3, help="time step [s]")
    ap.add_argument("--T", type=float, default=2.0, help="simulated time [s]")
    ap.add_argument("--sample", type=int, default=100,
                    help="steps between (untimed) penetration / energy samples")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--stub-graph-checks", action="store_true",
                    help="diagnostic: stub out SiconosGraph's O(V+E) debug checks "
                         "(LD_PRELOAD, needs cc); default measures the package as installed")
    ap.add_argument("--progress", type=int, default=0,
                    help="print a progress line to stderr every this many steps (0: off)")
    a = ap.parse_args()
    if a.stub_graph_checks:
        reexec_with_stubbed_graph_checks()
    checks = "stubbed" if os.environ.get("DISKPILE_STUBBED") == "1" else "as installed"

    print(f"# Siconos disk pile: h={a.h} T={a.T} mu=0.3 e=0.5 theta=0.5 "
          f"FrictionContact(2)/NSGS tol=1e-4 maxit=1000, SpaceFilter broad phase, "
          f"graph debug checks {checks}")
    print(f"{'N':>6} {'steps':>6} {'nc_end':>6} {'nc_mean':>8} {'wall_s':>8} "
          f"{'us/step':>10} {'us/c/step':>9} {'unconv':>6} {'it_mean':>7} {'kwarn':>5} "
          f"{'KE_end_J':>9} {'dE+_J':>8} {'inside':>6} {'pen_end_m':>9} {'pen_max_m':>9}",
          flush=True)
    for N in a.N:
        s = run(N, a.h, a.T, sample=a.sample, progress=a.progress, seed=a.seed)
        print(f"{s['N']:>6} {s['steps']:>6} {s['nc_end']:>6} {s['nc_mean']:>8.1f} "
              f"{s['wall']:>8.2f} {s['us_step']:>10.0f} {s['us_contact']:>9.1f} "
              f"{s['unconv']:>6} {s['it_mean']:>7.1f} {s['kwarn']:>5} {s['ke_end']:>9.2e} "
              f"{s['e_rise']:>8.1e} {str(s['inside']):>6} {s['pen_end']:>9.2e} "
              f"{s['pen_max']:>9.2e}",
              flush=True)


if __name__ == "__main__":
    main()
