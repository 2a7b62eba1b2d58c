"""µs per contact solve, per method, at 1, 2, 4, 8, 64 and 256 planar contacts.

Run from the repository root::

    python benchmarks/bench_contact.py            # full table (a few minutes on 2 cores)
    python benchmarks/bench_contact.py --quick    # 1, 2, 4, 8 contacts only
    python benchmarks/bench_contact.py --robustness 3000   # failure counts on random problems
    python benchmarks/bench_contact.py --hyperstatic       # prox on the saved hard steps (~1 min)
    python benchmarks/bench_contact.py --spatial-robustness 2000 --seed 0  # prox_spatial, random
    python benchmarks/bench_contact.py --box-grid 20       # prox_spatial, box on n x n contacts

Problems are grasp-like: for 2 contacts the Delassus matrix of the non-fixed grasp at S1's
``q(0)`` (order N1, N2, T1, T2) with a free term for which both
contacts slip, ``c = (-0.5, -0.4, 0.3, -0.2)``; for 1 contact its (N1, T1) block; for
``n_c >= 4`` ``n_c / 2`` copies of that grasp, coupled by a random positive semidefinite term
(bodies shared between grasps), with the slip free term plus a small seeded perturbation.
``μ = 0.3`` everywhere.

Reported: the numba kernels called from Python with preallocated arrays (what the engine's
hot loop does; prox both cold-started and warm-started from the previous solution), and
``contact.solve()`` for every method (validation-free call on an already-built problem; the
difference to the kernel is the wrapper overhead). Numba figures are warm (compiled code);
compile time with an empty cache and load time from the on-disk cache are measured
separately in fresh subprocesses. Figures on this shared 2-core machine move by 10–50 %
between runs: compare inside one run.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from contact import METHODS, ContactProblem, solve  # noqa: E402
from contact.fixtures.handmade import G_GRASP  # noqa: E402
from contact.kernels import lemke_planar, prox_planar, prox_spatial  # noqa: E402

C_SLIP = np.array([-0.5, -0.4, 0.3, -0.2])
MU = 0.3


def grasp_like(n_c: int, seed: int = 0) -> ContactProblem:
    """The benchmark problem with ``n_c`` contacts (see module docstring)."""
    if n_c == 1:
        idx = [0, 2]
        return ContactProblem.planar(G_GRASP[np.ix_(idx, idx)], C_SLIP[idx], MU)
    if n_c == 2:
        return ContactProblem.planar(G_GRASP, C_SLIP, MU)
    if n_c % 2:
        raise ValueError(f"n_c must be 1 or even; got {n_c}")
    rng = np.random.default_rng(seed)
    n_g = n_c // 2
    m = 2 * n_c
    G = np.zeros((m, m))
    c = np.zeros(m)
    for g in range(n_g):
        # grasp g owns normals (2g, 2g+1) and tangents (n_c+2g, n_c+2g+1)
        idx = [2 * g, 2 * g + 1, n_c + 2 * g, n_c + 2 * g + 1]
        G[np.ix_(idx, idx)] += G_GRASP
        c[idx] = C_SLIP + 0.05 * rng.normal(size=4)
    B = rng.normal(size=(m, max(1, m // 4))) / np.sqrt(m)
    G += B @ B.T
    return ContactProblem.planar(0.5 * (G + G.T), c, MU)


def _time(fn, min_total: float = 0.2, max_reps: int = 200_000, min_reps: int = 3) -> float:
    """Seconds per call: the best batch mean (robust to load from other processes)."""
    fn()
    t0 = time.perf_counter()
    fn()
    one = max(time.perf_counter() - t0, 1e-7)
    batch = max(1, min(max_reps, int(0.05 / one)))
    samples = []
    start = time.perf_counter()
    while len(samples) < min_reps or (
        time.perf_counter() - start < min_total and len(samples) < 20
    ):
        t0 = time.perf_counter()
        for _ in range(batch):
            fn()
        samples.append((time.perf_counter() - t0) / batch)
        if one > 1.0:
            break
    return min(samples)


def kernel_rows(p: ContactProblem, tol: float) -> dict[str, float]:
    G = np.ascontiguousarray(p.G.copy())
    c = p.c.copy()
    mu = p.mu.copy()
    lam = np.zeros(p.size)
    xi = np.zeros(p.size)
    budget = max(100, 200 * p.n_contacts)

    def prox_cold():
        lam[:] = 0.0
        prox_planar(G, c, mu, 0, lam, xi, tol, 10_000)

    def prox_warm():  # lam keeps the previous solution: a persistent-contact step
        prox_planar(G, c, mu, 0, lam, xi, tol, 10_000)

    def lemke():
        lemke_planar(G, c, mu, 0, lam, xi, budget)

    out = {"kernel prox (cold)": _time(prox_cold)}
    lam[:] = 0.0
    it, st = prox_planar(G, c, mu, 0, lam, xi, tol, 10_000)
    out["kernel prox (warm)"] = _time(prox_warm)
    out["_prox_sweeps"] = it
    out["_prox_status"] = st
    out["kernel lemke"] = _time(lemke)
    piv, st = lemke_planar(G, c, mu, 0, lam, xi, budget)
    out["_lemke_pivots"] = piv
    out["_lemke_status"] = st
    return out


def solve_rows(p: ContactProblem, tol: float, methods) -> dict[str, tuple[float, bool]]:
    out = {}
    for m in methods:
        s = solve(p, m, tol=tol)
        out[f"solve {m}"] = (_time(lambda m=m: solve(p, m, tol=tol), min_total=0.1), s.success)
    return out


def compile_times() -> tuple[float, float]:
    """(compile with an empty cache, load from cache) in fresh interpreters, seconds."""
    code = (
        "import time, numpy as np; t=time.perf_counter();"
        "from contact.kernels import prox_planar, lemke_planar, natural_map_residual_planar;"
        "G=np.eye(4); c=-np.ones(4); mu=np.ones(2)*0.3; l=np.zeros(4); x=np.zeros(4);"
        "prox_planar(G,c,mu,0,l,x,1e-9,100); lemke_planar(G,c,mu,0,l,x,100);"
        "natural_map_residual_planar(G,c,mu,0,l,x); print(time.perf_counter()-t)"
    )
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d, PYTHONPATH=str(ROOT))
        run = [sys.executable, "-c", code]
        cold = float(
            subprocess.run(
                run, env=env, capture_output=True, text=True, check=True, cwd=ROOT
            ).stdout
        )
        warm = float(
            subprocess.run(
                run, env=env, capture_output=True, text=True, check=True, cwd=ROOT
            ).stdout
        )
    return cold, warm


def robustness(n: int, seed: int = 0) -> None:
    """Run lemke and prox on ``n`` random physical problems (G = Wᵀ M⁻¹ W, c = Wᵀ v,
    1–16 contacts, 0–2 bilateral rows, μ ~ U[0, 1.5]), full-rank and rank-deficient, and
    print how many did not reach ``success`` (residual ≤ 1e-9)."""
    rng = np.random.default_rng(seed)
    for full in (True, False):
        fails = {"lemke": 0, "prox": 0}
        sweeps = []
        for _ in range(n):
            n_c, n_b = int(rng.integers(1, 17)), int(rng.integers(0, 3))
            m = n_b + 2 * n_c
            n_dof = m + int(rng.integers(0, 4)) if full else max(1, m - int(rng.integers(1, m)))
            W = rng.normal(size=(n_dof, m))
            G = W.T @ np.diag(rng.uniform(0.2, 5.0, n_dof)) @ W
            p = ContactProblem.planar(
                0.5 * (G + G.T),
                W.T @ rng.normal(size=n_dof),
                rng.uniform(0, 1.5, n_c),
                n_bilateral=n_b,
            )
            for method in fails:
                s = solve(p, method)
                fails[method] += not s.success
                if method == "prox" and s.success:
                    sweeps.append(s.iterations)
        kind = "full-rank G" if full else "rank-deficient G (n_dof < m)"
        q = np.percentile(sweeps, [50, 90, 99, 100]).astype(int).tolist()
        print(
            f"{kind}: {n} problems; not solved: lemke {fails['lemke']}, prox {fails['prox']}; "
            f"prox sweeps p50/p90/p99/max = {q}"
        )


def hyperstatic(max_iter: int = 200_000) -> None:
    """prox (cold start) on the saved hyperstatic steps: the two disk-pile fixtures
    (``tests/sweep/fixtures/disk_pile_hard_n{30,100}.npz``, rebuilt with numpy by
    ``tests/contact/reference.disk_pile_problem``) at tol 1e-6 (the scene's) and 1e-9, and
    every problem in ``contact/fixtures`` at 1e-9; sweeps, status and natural-map residual."""
    sys.path.insert(0, str(ROOT / "tests" / "contact"))
    from reference import disk_pile_problem

    from contact.fixtures import paths

    for n in (30, 100):
        G, c, mu = disk_pile_problem(
            ROOT / "tests" / "sweep" / "fixtures" / f"disk_pile_hard_n{n}.npz"
        )
        p = ContactProblem.planar(G, c, mu)
        for tol in (1e-6, 1e-9):
            s = solve(p, "prox", tol=tol, max_iter=max_iter)
            print(
                f"disk_pile_hard_n{n} (m = {p.size}) tol {tol:g}: {s.iterations} sweeps, "
                f"{s.status}, residual {s.residual:.1e}"
            )
    total, failed = 0, []
    for path in paths():
        s = solve(ContactProblem.load(path), "prox")
        total += s.iterations
        if not s.success:
            failed.append(path.stem)
    print(f"contact/fixtures: {len(paths())} problems, {total} sweeps in all, not solved: {failed}")


def _prox_spatial_record(G, c, mu, n_bil, max_iter=10_000) -> tuple[int, int, float]:
    """``prox_spatial`` from a cold start at tol 1e-9: status, sweeps, kernel seconds."""
    lam, xi = np.zeros(len(c)), np.empty(len(c))
    t = time.perf_counter()
    it, st = prox_spatial(G, c, mu, n_bil, lam, xi, 1e-9, max_iter)
    return int(st), int(it), time.perf_counter() - t


def spatial_robustness(n: int, seed: int = 0) -> None:
    """``prox_spatial`` on seeded random spatial problems
    (``tests/contact/reference.random_spatial_problems``: ``n`` full-rank, ``n``
    rank-deficient): how many end unconverged (10 000 sweeps), the sweeps, the kernel time
    and the unsolved ones by name (``full|rankdef_s{seed}_{index}``)."""
    sys.path.insert(0, str(ROOT / "tests" / "contact"))
    from reference import random_spatial_problems

    prox_spatial(np.eye(3), -np.ones(3), np.ones(1), 0, np.zeros(3), np.empty(3), 1e-9, 5)
    rec: dict[bool, list] = {True: [], False: []}
    for full, idx, G, c, mu, n_b in random_spatial_problems(n, seed):
        rec[full].append((idx, *_prox_spatial_record(G, c, mu, n_b)))
    for full, rows in rec.items():
        kind = "full" if full else "rankdef"
        bad = [f"{kind}_s{seed}_{i:04d}" for i, st, _, _ in rows if st != 0]
        sweeps = np.array([r[2] for r in rows])
        q = np.percentile(sweeps, [50, 99, 100]).astype(int).tolist()
        print(
            f"{kind} (seed {seed}): {len(rows)} problems, not solved {len(bad)}, sweeps "
            f"{int(sweeps.sum())} (p50/p99/max {q}), "
            f"kernel {sum(r[3] for r in rows):.3f} s; unsolved: {bad}"
        )


def box_grid(n_seeds: int) -> None:
    """``prox_spatial`` on a rigid box resting on an ``n × n`` grid of point contacts
    (``tests/contact/reference.box_grid_problem``, seeds ``1000 n + 0 … n_seeds - 1``,
    rigid and with Kelvin–Voigt normals, k = 1e5): ``G`` of rank ≤ 6 (rigid) or 6 + n²
    for ``3 n²`` unknowns. Unsolved count (10 000 sweeps), sweeps, kernel time."""
    sys.path.insert(0, str(ROOT / "tests" / "contact"))
    from reference import box_grid_problem

    prox_spatial(np.eye(3), -np.ones(3), np.ones(1), 0, np.zeros(3), np.empty(3), 1e-9, 5)
    for n in (3, 5, 7, 10):
        for k in (None, 1e5):
            rows = [
                (s, *_prox_spatial_record(*box_grid_problem(n, 1000 * n + s, k=k), 0))
                for s in range(n_seeds)
            ]
            bad = [s for s, st, _, _ in rows if st != 0]
            print(
                f"box {n}x{n} ({'rigid' if k is None else 'k = 1e5'}, m = {3 * n * n}): "
                f"{n_seeds} problems, not solved {len(bad)} (seeds {bad}), sweeps "
                f"{sum(r[2] for r in rows)} (max {max(r[2] for r in rows)}), "
                f"kernel {sum(r[3] for r in rows):.3f} s"
            )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only 1, 2, 4, 8 contacts")
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument(
        "--robustness",
        type=int,
        metavar="N",
        default=0,
        help="instead of timing, solve N random problems with lemke and prox",
    )
    ap.add_argument(
        "--hyperstatic",
        action="store_true",
        help="instead of timing, run prox on the saved disk-pile steps and contact/fixtures",
    )
    ap.add_argument(
        "--spatial-robustness",
        type=int,
        metavar="N",
        default=0,
        help="instead of timing, run prox_spatial on 2 N random spatial problems",
    )
    ap.add_argument("--seed", type=int, default=0, help="seed of --spatial-robustness")
    ap.add_argument(
        "--box-grid",
        type=int,
        metavar="SEEDS",
        default=0,
        help="instead of timing, run prox_spatial on boxes resting on n x n point contacts",
    )
    args = ap.parse_args(argv)
    if args.spatial_robustness:
        spatial_robustness(args.spatial_robustness, args.seed)
        return
    if args.box_grid:
        box_grid(args.box_grid)
        return
    if args.hyperstatic:
        hyperstatic()
        return
    if args.robustness:
        robustness(args.robustness)
        return
    sizes = [1, 2, 4, 8] if args.quick else [1, 2, 4, 8, 64, 256]
    cold, warm = compile_times()
    print(
        f"numba kernels: compile {cold:.1f} s with an empty cache, {warm:.2f} s to import "
        "and load from the cache (fresh interpreter, imports included)\n"
    )
    rows: dict[str, dict[int, str]] = {}
    notes: dict[int, str] = {}
    for n in sizes:
        p = grasp_like(n)
        k = kernel_rows(p, args.tol)
        notes[n] = (
            f"prox {k.pop('_prox_sweeps')} sweeps (status {k.pop('_prox_status')}), "
            f"lemke {k.pop('_lemke_pivots')} pivots (status {k.pop('_lemke_status')})"
        )
        for name, t in k.items():
            rows.setdefault(name, {})[n] = f"{t * 1e6:.2f}"
        for name, (t, ok) in solve_rows(p, args.tol, METHODS).items():
            rows.setdefault(name, {})[n] = f"{t * 1e6:.1f}" + ("" if ok else " ✗")
        print(f"  done n_c = {n}: {notes[n]}", file=sys.stderr)
    head = "| µs per solve | " + " | ".join(f"n_c = {n}" for n in sizes) + " |"
    print(head)
    print("|" + "---|" * (len(sizes) + 1))
    for name, vals in rows.items():
        print(f"| {name} | " + " | ".join(vals.get(n, "—") for n in sizes) + " |")
    print("\n✗ = success=False (residual above tol; e.g. the Anitescu relaxation in slip)")
    for n in sizes:
        print(f"n_c = {n}: {notes[n]}")


if __name__ == "__main__":
    main()
