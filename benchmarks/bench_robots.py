"""µs per evaluation of M and h = C qd + g for the Puma 560, the fixed-grasp arm, a planar RR
and (with ``example-robot-data`` installed) the UR5 and Franka Panda read from their URDF files.

Run: ``python benchmarks/bench_robots.py [--repeat N]``. Reports warm figures (numba
compile/cache-load time is reported separately) for

* the compiled kernels called directly with preallocated outputs (what an engine's hot
  loop pays), and
* the validated Python API (``crba``, ``bias``, ``mass_bias``) including argument checks;
* Pinocchio (``pip install pin``) on the same chain
  (:func:`benchmarks.peers.pinocchio_chain.build_pinocchio` for the DH arms, Pinocchio's own
  URDF parser for the URDF robots, the Panda's fingers locked): ``crba`` and
  ``nonLinearEffects`` from Python, skipped with a message when Pinocchio is absent.

Target: Puma M + h <= 50 µs.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from benchmarks.peers import have, skipped  # noqa: E402
from nsmb.robots import coop_arm, planar_rr, puma560  # noqa: E402
from nsmb.robots import dynamics as D  # noqa: E402
from nsmb.robots.kernels import serial_crba, serial_mass_bias, serial_rnea  # noqa: E402
from nsmb.robots.planar import planar_bias, planar_mass_matrix  # noqa: E402


def per_call_us(fn, repeat: int) -> float:
    """Best-of-5 mean wall time per call, µs."""
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best * 1e6


@njit(cache=True)
def _inner_loop(joints, base, links, armature, gravity, q, qd, M, b, count):
    for _ in range(count):
        serial_mass_bias(joints, base, links, armature, gravity, q, qd, M, b)


def inner_us(fn, repeat: int) -> float:
    """Best-of-5 µs per iteration of a compiled loop of ``repeat`` iterations."""
    fn(1)
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        fn(repeat)
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best * 1e6


def bench_serial(ch, repeat: int) -> dict[str, float]:
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, ch.n)
    qd = rng.normal(0, 1, ch.n)
    zero = np.zeros(ch.n)
    M = np.empty((ch.n, ch.n))
    b = np.empty(ch.n)
    args = (ch.joints, ch.base, ch.links, ch.armature)
    t0 = time.perf_counter()
    serial_mass_bias(*args, ch.gravity, q, qd, M, b)
    serial_crba(*args, q, M)
    serial_rnea(*args, ch.gravity, q, qd, zero, b)
    first = time.perf_counter() - t0
    return {
        "first call (compile or cache load), s": first,
        "kernel M (serial_crba)": per_call_us(lambda: serial_crba(*args, q, M), repeat),
        "kernel h (serial_rnea, qdd=0)": per_call_us(
            lambda: serial_rnea(*args, ch.gravity, q, qd, zero, b), repeat),
        "kernel M + h (serial_mass_bias)": per_call_us(
            lambda: serial_mass_bias(*args, ch.gravity, q, qd, M, b), repeat),
        "M + h inside a compiled loop (no dispatch)": inner_us(
            lambda k: _inner_loop(*args, ch.gravity, q, qd, M, b, k), repeat),
        "API crba(model, q)": per_call_us(lambda: D.crba(ch, q), repeat),
        "API bias(model, q, qd)": per_call_us(lambda: D.bias(ch, q, qd), repeat),
        "API mass_bias(model, q, qd)": per_call_us(lambda: D.mass_bias(ch, q, qd, M, b),
                                                   repeat),
    }


def urdf_robots() -> list[tuple[str, Path, str]]:
    """``(title, file, tip link)`` of the example-robot-data arms, ``[]`` when not installed."""
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return []
    root = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    return [("UR5 (6R, URDF)", root / "ur_description/urdf/ur5_robot.urdf", "tool0"),
            ("Franka Panda (7R, URDF, fingers merged)",
             root / "panda_description/urdf/panda.urdf", "panda_hand_tcp")]


def bench_pinocchio(ch, repeat: int, urdf: Path | None = None) -> dict[str, float]:
    """µs per Pinocchio ``crba`` / ``nonLinearEffects`` call on the chain's own model (built
    from the DH data, or by Pinocchio's parser from ``urdf`` with the other joints locked)."""
    import pinocchio as pin

    from benchmarks.peers.pinocchio_chain import build_pinocchio

    if urdf is None:
        model, _, _ = build_pinocchio(ch)
    else:
        full = pin.buildModelFromUrdf(str(urdf))
        lock = [full.getJointId(nm) for nm in full.names[1:] if nm not in ch.joint_names]
        model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    data = model.createData()
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, ch.n)
    qd = rng.normal(0, 1, ch.n)
    return {
        "Pinocchio crba": per_call_us(lambda: pin.crba(model, data, q), repeat),
        "Pinocchio nonLinearEffects": per_call_us(
            lambda: pin.nonLinearEffects(model, data, q, qd), repeat),
        "Pinocchio crba + nonLinearEffects": per_call_us(
            lambda: (pin.crba(model, data, q), pin.nonLinearEffects(model, data, q, qd)),
            repeat),
    }


def bench_planar(repeat: int) -> dict[str, float]:
    ch = planar_rr()
    q = np.array([-1.777901, 0.972123])
    u = np.array([0.3, -0.2])
    M = np.empty((2, 2))
    b = np.empty(2)
    t0 = time.perf_counter()
    planar_mass_matrix(ch.lengths, ch.com, ch.masses, ch.inertias, q, M)
    planar_bias(ch.lengths, ch.com, ch.masses, ch.inertias, ch.gravity, q, u, b)
    first = time.perf_counter() - t0

    def both():
        planar_mass_matrix(ch.lengths, ch.com, ch.masses, ch.inertias, q, M)
        planar_bias(ch.lengths, ch.com, ch.masses, ch.inertias, ch.gravity, q, u, b)

    return {
        "first call (compile or cache load), s": first,
        "kernel M (planar_mass_matrix)": per_call_us(
            lambda: planar_mass_matrix(ch.lengths, ch.com, ch.masses, ch.inertias, q, M), repeat),
        "kernel h (planar_bias)": per_call_us(
            lambda: planar_bias(ch.lengths, ch.com, ch.masses, ch.inertias, ch.gravity, q, u, b),
            repeat),
        "kernel M + h (both)": per_call_us(both, repeat),
        "API mass_matrix + bias": per_call_us(lambda: (ch.mass_matrix(q), ch.bias(q, u)),
                                              repeat),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20000)
    args = ap.parse_args()
    print(f"load average before the run: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    pin = have("pinocchio")
    if not pin:
        print(skipped("Pinocchio", "pip install pin"))
    rows = []
    for title, ch in (("Puma 560 (6R, standard DH, armature)", puma560()),
                      ("fixed-grasp arm (6R, standard DH)", coop_arm(1))):
        res = bench_serial(ch, args.repeat)
        if pin:
            res.update(bench_pinocchio(ch, args.repeat))
        rows.append((title, res))
    from nsmb.robots import load_urdf

    for title, path, tip in urdf_robots():
        ch = load_urdf(path, tip_link=tip)
        res = bench_serial(ch, args.repeat)
        if pin:
            res.update(bench_pinocchio(ch, args.repeat, urdf=path))
        rows.append((title, res))
    rows.append(("planar RR", bench_planar(args.repeat)))
    for title, res in rows:
        print(title)
        for k, v in res.items():
            unit = "" if k.startswith("first") else " µs"
            print(f"  {k:42s} {v:9.3f}{unit}")


if __name__ == "__main__":
    main()
