"""µs/step of the engine's acceptance scenes, for one checkout or several side by side.

Each scene runs as ``python -m nsmb run NAME --json`` in a subprocess whose ``PYTHONPATH`` is
the checkout, so two commits (e.g. a worktree of the commit a change starts from and the
working tree) are timed in one run, alternating, on the same load. A first short run per
checkout and scene loads or compiles the kernels (its wall time is printed as ``warm-up s``,
which is the compile time on an empty cache); then ``--repeat`` timed runs, best kept. The
figure is the scene's own ``us_per_step`` (the loop's wall time over its steps, from
``stats.json``), so process start-up and file writing are not in it.

Scenes (the one-engine acceptance list): ``bouncing-ball``, ``nonfixed-grasp``,
``fixed-grasp``, ``ft-impedance-setpoint``, ``disk-pile`` with N = 100 and N = 1000.

Usage::

    python benchmarks/bench_scenes.py [--against PATH ...] [--repeat 3] [--quick]
        [--only NAME ...]

``--against`` adds checkouts (e.g. ``git worktree add /tmp/base main~3``) as columns beside
this one. ``--quick`` shortens every run (for a smoke check, not for figures).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: label -> (problem, extra ``nsmb run`` arguments, t_final, quick t_final)
SCENES: dict[str, tuple[str, list[str], float, float]] = {
    "bouncing-ball": ("bouncing-ball", [], 10.0, 1.0),
    "nonfixed-grasp": ("nonfixed-grasp", [], 1.0, 0.1),
    "fixed-grasp": ("fixed-grasp", [], 0.5, 0.05),
    "ft-impedance-setpoint": ("ft-impedance-setpoint", [], 2.0, 0.2),
    "disk-pile N=100": ("disk-pile", ["--set", "n=100"], 2.0, 0.2),
    "disk-pile N=1000": ("disk-pile", ["--set", "n=1000"], 0.5, 0.05),
}


def run_once(checkout: Path, problem: str, extra: list[str], t_final: float) -> dict:
    """One ``nsmb run`` of ``problem`` from ``checkout``; its summary line and wall time."""
    env = dict(os.environ, PYTHONPATH=str(checkout))
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "nsmb", "run", problem, "--out", str(Path(tmp) / "r"),
               "--t-final", repr(t_final), "--json", *extra]
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=checkout)
        wall = time.perf_counter() - t0
    if p.returncode not in (0, 3):
        tail = (p.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise RuntimeError(f"{problem} from {checkout} failed (exit {p.returncode}): {tail}")
    line = [s for s in p.stdout.splitlines() if s.startswith("{")][-1]
    out = json.loads(line)
    out["wall_s"] = wall
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--against", nargs="*", default=[], type=Path,
                    help="other checkouts to time beside this one")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", nargs="*", default=None, help="scene labels to run")
    a = ap.parse_args(argv)
    if a.repeat < 1:
        ap.error(f"--repeat must be >= 1, got {a.repeat}")
    checkouts = [ROOT, *[p.resolve() for p in a.against]]
    for c in checkouts:
        if not (c / "nsmb" / "__init__.py").is_file():
            ap.error(f"--against {c}: not an nsmb checkout (no nsmb/__init__.py)")
    labels = a.only or list(SCENES)
    unknown = [s for s in labels if s not in SCENES]
    if unknown:
        ap.error(f"--only: unknown scene(s) {unknown}; known: {list(SCENES)}")
    print(f"load average {os.getloadavg()[0]:.2f}; checkouts: "
          + ", ".join(str(c) for c in checkouts), flush=True)
    rows = []
    for label in labels:
        problem, extra, t_full, t_quick = SCENES[label]
        t_final = t_quick if a.quick else t_full
        warm = [run_once(c, problem, extra, min(t_quick, t_final))["wall_s"] for c in checkouts]
        best: list[dict | None] = [None] * len(checkouts)
        for _ in range(a.repeat):
            for i, c in enumerate(checkouts):  # alternate: both see the same load
                r = run_once(c, problem, extra, t_final)
                if best[i] is None or r["us_per_step"] < best[i]["us_per_step"]:
                    best[i] = r
        rows.append((label, t_final, warm, best))
        cells = "  ".join(f"{b['us_per_step']:9.2f} µs/step ({b['steps']} steps, "
                          f"warm-up {w:.1f} s, unconverged {b['unconverged_steps']})"
                          for w, b in zip(warm, best, strict=True))
        print(f"{label:24s} t_final {t_final:g}: {cells}", flush=True)
    print(f"\nload average {os.getloadavg()[0]:.2f}\n")
    head = " | ".join(["scene", "t_final (s)"] + [f"µs/step {c.name}" for c in checkouts])
    print(f"| {head} |")
    print("|" + "---|" * (2 + len(checkouts)))
    for label, t_final, _, best in rows:
        cells = " | ".join(f"{b['us_per_step']:.2f}" for b in best)
        print(f"| {label} | {t_final:g} | {cells} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
