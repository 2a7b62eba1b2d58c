"""Disk pile in pymunk (Chipmunk2D, ``pip install pymunk``): a 2-D game-physics peer of
nsmb's ``disk-pile``.

N disks (radius 0.05 m, 1 kg) fall under gravity 9.81 m/s² into a box (floor y = 0, two walls,
width max(1, sqrt(N) · 0.12) m), friction 0.3, elasticity 0.5, fixed step h for T seconds, from
a jittered grid with zero velocities (seed 1, the same draws as
:func:`nsmb.scenes.disk_pile.initial_positions`). Chipmunk solves contacts with iterated
sequential impulses and soft position correction (not exact Coulomb/Newton): a speed reference,
not an accuracy one. Prints, for each N: steps, contacts at the end, loop wall time, µs/step,
µs per contact per step, whether all disks are inside the box, and the largest penetration at
the end.

Usage: ``python benchmarks/peers/pymunk_disk_pile.py N [N ...] [--h H] [--T T]
[--iterations K]``; prints a skip line and exits 0 when pymunk is not installed.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

R, M, MU, E, G = 0.05, 1.0, 0.3, 0.5, 9.81


def run(n: int, h: float, t_final: float, iterations: int) -> dict:
    """One pile of ``n`` disks: ``{steps, nc_end, wall_s, inside, pen_end}``."""
    import pymunk

    rng = np.random.default_rng(1)
    width = max(1.0, math.sqrt(n) * 0.12)
    space = pymunk.Space()
    space.gravity = (0.0, -G)
    space.iterations = iterations
    walls = [((-width / 2, 0), (width / 2, 0)), ((-width / 2, 0), (-width / 2, 100)),
             ((width / 2, 0), (width / 2, 100))]
    for a, b in walls:
        s = pymunk.Segment(space.static_body, a, b, 0.0)
        s.friction, s.elasticity = MU, E
        space.add(s)
    per_row = max(1, int(width / (2.4 * R)))
    bodies = []
    for i in range(n):
        row, col = divmod(i, per_row)
        x = -width / 2 + 1.2 * R + col * 2.4 * R + rng.uniform(-0.1, 0.1) * R
        y = 2 * R + row * 2.4 * R + 0.2
        b = pymunk.Body(M, pymunk.moment_for_circle(M, 0, R))
        b.position = (x, y)
        c = pymunk.Circle(b, R)
        c.friction, c.elasticity = MU, E
        space.add(b, c)
        bodies.append(b)
    steps = int(round(t_final / h))
    t0 = time.perf_counter()
    for _ in range(steps):
        space.step(h)
    wall = time.perf_counter() - t0
    pairs: dict[frozenset, int] = {}

    def count(arb, pairs=pairs) -> None:
        sa, sb = arb.shapes
        pairs[frozenset((id(sa), id(sb)))] = len(arb.contact_point_set.points)

    for b in bodies:
        if hasattr(b, "each_arbiter"):  # pymunk < 7
            b.each_arbiter(count)
        else:
            for arb in b.arbiters:
                count(arb)
    pos = np.array([b.position for b in bodies])
    inside = bool(np.all(np.abs(pos[:, 0]) <= width / 2) and np.all(pos[:, 1] >= 0))
    return {"steps": steps, "nc_end": sum(pairs.values()), "wall_s": wall, "inside": inside,
            "pen_end": float(max(0.0, R - pos[:, 1].min()))}


def main(argv: list[str] | None = None) -> int:
    """Print one line per N (or a skip line without pymunk)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("N", type=int, nargs="+")
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("--T", type=float, default=2.0)
    ap.add_argument("--iterations", type=int, default=10)
    a = ap.parse_args(argv)
    try:
        import pymunk
    except ImportError:
        print("# pymunk peer skipped: pymunk is not installed (pip install pymunk)")
        return 0
    print(f"# pymunk {pymunk.version}: h={a.h} T={a.T} iterations={a.iterations} "
          f"mu={MU} e={E}")
    print(f"{'N':>6} {'steps':>6} {'nc_end':>6} {'wall_s':>8} {'us/step':>9} "
          f"{'us/c/step':>9} inside pen_end_m")
    for n in a.N:
        r = run(n, a.h, a.T, a.iterations)
        us = 1e6 * r["wall_s"] / r["steps"]
        print(f"{n:>6} {r['steps']:>6} {r['nc_end']:>6} {r['wall_s']:>8.2f} {us:>9.1f} "
              f"{us / max(r['nc_end'], 1):>9.2f} {r['inside']!s:>6} {r['pen_end']:.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
