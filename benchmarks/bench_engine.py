"""µs/step of the engine on the bouncing ball, beside Siconos and MuJoCo from the same run.

Ball r = 0.1 m, m = 1 kg, dropped with gap 1 m, e = 0.8, h = 1e-4, 10 s (100 000 steps) —
the set-up of ``benchmarks/peers/siconos_bouncing_ball.py`` and ``mujoco_bouncing_ball.py``.
nsmb is timed on the stepping loop only (compilation / cache loading reported apart), best of
``--repeat`` runs; the peers are run as subprocesses and their own printed figures parsed:

* Siconos (Debian ``python3-siconos``, run with ``/usr/bin/python3``), Moreau–Jean θ = 1/2 + Lemke;
* MuJoCo (``pip install mujoco``), its C loop ``mj_step(nstep=N)``, soft contact calibrated
  to the first apex (the script's ``[calibrated] h=0.0001`` case).

Also printed: nsmb with a (no-op) Python controller called every step, i.e. the cost of the
``numba.objmode`` hop, and the first-six-apex error and penetration of each code.

Usage: ``python benchmarks/bench_engine.py [--repeat 3] [--no-peers]``.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.peers import PEERS, have, siconos_python, skipped  # noqa: E402
from nsmb.studies import run_scene  # noqa: E402

H, T, E, H0, R = 1e-4, 10.0, 0.8, 1.0, 0.1


def apex_errors(y: np.ndarray, n: int = 6) -> np.ndarray:
    i = np.nonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]) & (y[1:-1] > 1e-6))[0] + 1
    a = y[i[:n]]
    ref = H0 * E ** (2 * np.arange(1, a.size + 1))
    return np.abs(a - ref) / ref


class NoOp:
    """A controller that returns zero actuation (measures the per-step Python hop)."""

    def reset(self) -> None:
        pass

    def __call__(self, t, q, u, sensors):
        return np.zeros(3)


def bench_nsmb(repeat: int, controller: bool = False) -> dict:
    from nsmb.simulate import simulate
    from nsmb.studies import get_scene

    t0 = time.perf_counter()
    best = None
    compile_s = 0.0
    for _ in range(repeat):
        if controller:
            sc = get_scene("bouncing-ball")
            s = sc.build(sc.params())
            tr = simulate(s.model, s.state0, h=H, t_final=T, controller=NoOp())
        else:
            tr = run_scene("bouncing-ball", h=H, t_final=T)
        compile_s = max(compile_s, tr.metadata["compile_s"])
        if best is None or tr.metadata["us_per_step"] < best.metadata["us_per_step"]:
            best = tr
    y = best.q[:, 1] - R
    return {"us": best.metadata["us_per_step"], "apex": apex_errors(y).max(),
            "pen": -y.min(), "compile_s": compile_s,
            "total_s": time.perf_counter() - t0, "unconverged": best.n_unconverged}


def bench_siconos() -> dict | None:
    python = siconos_python()
    if python is None:
        print(skipped("Siconos", "Debian's python3-siconos for /usr/bin/python3"))
        return None
    try:
        r = subprocess.run([python, str(PEERS / "siconos_bouncing_ball.py"), str(H)],
                           capture_output=True,
                           text=True, timeout=600)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if r.returncode != 0:
        return {"error": r.stderr.strip().splitlines()[-1] if r.stderr else "failed"}
    m = re.search(r"\(([\d.]+) us/step\)", r.stdout)
    errs = [float(x) for x in re.findall(r"rel\.err ([\d.eE+-]+)", r.stdout)]
    pen = re.search(r"min gap \(penetration\) ([\d.eE+-]+)", r.stdout)
    return {"us": float(m.group(1)) if m else float("nan"),
            "apex": max(errs[:6]) if errs else float("nan"),
            "pen": -float(pen.group(1)) if pen else float("nan")}


def bench_mujoco() -> dict | None:
    script = PEERS / "mujoco_bouncing_ball.py"
    if not have("mujoco"):
        print(skipped("MuJoCo", "pip install mujoco"))
        return None
    try:
        r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                           timeout=1200)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if r.returncode != 0:
        return {"error": r.stderr.strip().splitlines()[-1] if r.stderr else "failed"}
    block = r.stdout.split("[calibrated] h=0.0001")[-1]
    m = re.search(r"mj_step\(nstep=N\) in C: [\d.]+ s \(([\d.]+) us/step\)", block)
    errs = [float(x) for x in re.findall(r"rel\.err ([\d.eE+-]+)", block)]
    pen = re.search(r"max penetration ([\d.eE+-]+)", block)
    return {"us": float(m.group(1)) if m else float("nan"),
            "apex": max(errs[:6]) if errs else float("nan"),
            "pen": float(pen.group(1)) if pen else float("nan")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-peers", action="store_true")
    args = ap.parse_args(argv)
    rows = [("nsmb (compiled loop, prox)", bench_nsmb(args.repeat)),
            ("nsmb + Python controller/step", bench_nsmb(1, controller=True))]
    if not args.no_peers:
        rows.append(("Siconos MoreauJeanOSI(0.5)+LCP", bench_siconos()))
        rows.append(("MuJoCo mj_step(nstep) calibrated", bench_mujoco()))
    print(f"bouncing ball, h = {H:g}, T = {T:g} s ({int(T / H)} steps), one run, "
          f"load avg {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'code':36s} {'us/step':>9s} {'max apex err (6)':>17s} {'max penetr. m':>14s}")
    for name, r in rows:
        if r is None:
            print(f"{name:36s} {'not installed':>9s}")
        elif "error" in r:
            print(f"{name:36s} error: {r['error']}")
        else:
            print(f"{name:36s} {r['us']:9.2f} {r['apex']:17.2e} {r['pen']:14.2e}")
    nb = rows[0][1]
    print(f"nsmb compile or cache load (first run) {nb['compile_s']:.2f} s, not in us/step; "
          f"unconverged steps {nb['unconverged']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
