"""Disk pile in pymunk (Chipmunk2D, ``pip install pymunk``): a 2-D game-physics peer of
nsmb's ``disk-pile``.

N disks (radius 0.05 m, 1 kg) fall under gravity 9.81 m/s² into a box (floor y = 0, two walls,
width max(1, sqrt(N) · 0.12) m), friction 0.3, elasticity 0.5, fixed step h for T seconds, from
a jittered grid with zero velocities (seed 1, the same draws as
:func:`nsmb.studies.disk_pile.scene.initial_positions`). Chipmunk solves contacts with iterated
sequential impulses and soft position correction (not exact Coulomb/Newton): a speed reference,
not an accuracy one. Chipmunk's pair friction and elasticity are the products of the two shapes'
values, so each shape is given ``sqrt(0.3)`` and ``sqrt(0.5)``: every pair then has the scene's
μ = 0.3 and e = 0.5. Prints, for each N: steps, contacts at the end, loop wall time, µs/step,
µs per contact per step, whether all disks are inside the box, and the largest penetration at
the end.

With ``--trace DT`` it also samples the state every ``DT`` seconds (outside the timed steps)
and prints the mechanical energy ``E = sum(m |v|^2 / 2 + I w^2 / 2 + m g y)``, the kinetic
energy and the largest penetration of the stored positions (:func:`penetration`, the function
nsmb's benchmark applies to its own states), and the contacts pymunk holds at those samples.
Chipmunk's defaults are kept (``collision_slop`` 0.1 m, two radii: overlaps below it are not
pushed apart, so at these sizes its penetration is set by the impulses alone, as in nsmb).

Usage: ``python benchmarks/peers/pymunk_disk_pile.py N [N ...] [--h H] [--T T]
[--iterations K] [--trace DT]``; prints a skip line and exits 0 when pymunk is not installed.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

R, M, MU, E, G = 0.05, 1.0, 0.3, 0.5, 9.81
# Chipmunk gives a colliding pair the product of its shapes' friction and elasticity: every
# shape gets the square roots, so every pair (disk-disk and disk-wall) has MU and E
SHAPE_MU, SHAPE_E = math.sqrt(MU), math.sqrt(E)


def penetration(x: np.ndarray, y: np.ndarray, r: float, half_w: float) -> float:
    """Largest penetration (m) of disks of radius ``r`` at centres ``(x, y)`` in the box
    ``|x| <= half_w``, ``y >= 0``: max over the floor, the walls and every overlapping pair of
    ``max(0, -gap)`` (0 if nothing overlaps)."""
    from scipy.spatial import cKDTree

    pen = max(0.0, float(np.max(r - y)), float(np.max(np.abs(x) - (half_w - r))))
    xy = np.column_stack([x, y])
    pairs = cKDTree(xy).query_pairs(2.0 * r, output_type="ndarray")
    if len(pairs):
        d = np.linalg.norm(xy[pairs[:, 0]] - xy[pairs[:, 1]], axis=1)
        pen = max(pen, float(np.max(2.0 * r - d)))
    return pen


def energy(x, y, vx, vy, w) -> tuple[float, float]:
    """``(E, kinetic)`` (J) of equal disks: ``E = kinetic + sum(m g y)``."""
    kin = float(0.5 * M * np.sum(vx ** 2 + vy ** 2) + 0.25 * M * R * R * np.sum(w ** 2))
    return kin + float(M * G * np.sum(y)), kin


def run(n: int, h: float, t_final: float, iterations: int, trace: float = 0.0) -> dict:
    """One pile of ``n`` disks: ``{steps, nc_end, wall_s, inside, pen_end, trace}``.

    ``trace > 0``: every ``trace`` seconds (outside the timed steps) a row ``(t, E, kinetic,
    max penetration, contacts)`` in ``trace``; otherwise ``trace`` is empty.
    """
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
        s.friction, s.elasticity = SHAPE_MU, SHAPE_E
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
        c.friction, c.elasticity = SHAPE_MU, SHAPE_E
        space.add(b, c)
        bodies.append(b)
    steps = int(round(t_final / h))
    every = int(round(trace / h)) if trace > 0 else steps
    rows = [_sample(0.0, bodies, width)] if trace > 0 else []
    wall = 0.0
    done = 0
    while done < steps:
        k = min(every, steps - done)
        t0 = time.perf_counter()
        for _ in range(k):
            space.step(h)
        wall += time.perf_counter() - t0
        done += k
        if trace > 0:
            rows.append(_sample(done * h, bodies, width))
    pos = np.array([b.position for b in bodies])
    inside = bool(np.all(np.abs(pos[:, 0]) <= width / 2) and np.all(pos[:, 1] >= 0))
    return {"steps": steps, "nc_end": _contacts(bodies), "wall_s": wall, "inside": inside,
            "pen_end": float(max(0.0, R - pos[:, 1].min())), "trace": rows}


def _contacts(bodies) -> int:
    """Contact points of the arbiters pymunk holds now (each pair once)."""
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
    return sum(pairs.values())


def _sample(t: float, bodies, width: float) -> tuple[float, float, float, float, int]:
    """``(t, E, kinetic, max penetration, contacts)`` of the current state."""
    pos = np.array([b.position for b in bodies])
    vel = np.array([b.velocity for b in bodies])
    w = np.array([b.angular_velocity for b in bodies])
    e_tot, kin = energy(pos[:, 0], pos[:, 1], vel[:, 0], vel[:, 1], w)
    return (t, e_tot, kin, penetration(pos[:, 0], pos[:, 1], R, width / 2),
            _contacts(bodies))


def print_trace(label: str, rows, lines: int = 9) -> None:
    """The trace of one run: the largest penetration over all samples and its time, then
    about ``lines`` evenly spaced rows (the first and the last included) as a table."""
    k = max(range(len(rows)), key=lambda i: rows[i][3])
    rise = max((b[1] - a[1], b[0]) for a, b in zip(rows[:-1], rows[1:], strict=True))
    print(f"# {label}: largest penetration of the {len(rows)} samples {rows[k][3]:.2e} m at "
          f"t = {rows[k][0]:.3f} s; largest rise of E between samples {rise[0]:.3g} J "
          f"(to t = {rise[1]:.3f} s)")
    print(f"# {label}: t_s E_J kinetic_J max_pen_m contacts")
    stride = max(1, (len(rows) - 1) // max(lines - 1, 1))
    for i, (t, e_tot, kin, pen, nc) in enumerate(rows):
        if i % stride == 0 or i == len(rows) - 1:
            print(f"{t:6.3f} {e_tot:12.4f} {kin:11.4e} {pen:9.2e} {nc:6d}")


def main(argv: list[str] | None = None) -> int:
    """Print one line per N (or a skip line without pymunk)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("N", type=int, nargs="+")
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("--T", type=float, default=2.0)
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--trace", type=float, default=0.0,
                    help="sample energy and penetration every TRACE seconds")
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
    traces = []
    for n in a.N:
        r = run(n, a.h, a.T, a.iterations, a.trace)
        us = 1e6 * r["wall_s"] / r["steps"]
        print(f"{n:>6} {r['steps']:>6} {r['nc_end']:>6} {r['wall_s']:>8.2f} {us:>9.1f} "
              f"{us / max(r['nc_end'], 1):>9.2f} {r['inside']!s:>6} {r['pen_end']:.2e}",
              flush=True)
        traces.append((n, r["trace"]))
    for n, rows in traces:
        if rows:
            print_trace(f"pymunk N={n} iterations={a.iterations}", rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
