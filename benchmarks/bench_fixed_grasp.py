"""µs/step of the fixed-grasp loops (thesis §3.4.1 scene), measured back to back.

Usage::

    python benchmarks/bench_fixed_grasp.py [--t-final 0.2] [--h 1e-4] [--repeat 3]

Rows (warm: every path runs once for 10 steps first, so numba's compile / cache load is
excluded; the best of ``--repeat`` runs is reported, the machine is shared):

* ``engine, compiled controller (cholesky)`` — the default ``nsmb run fixed-grasp``: spatial
  Moreau step (12 weld rows, the Kelvin–Voigt surface as a force) with the cascade controller
  as a compiled law inside the engine's loop (:func:`nsmb.control.cascade_law.cascade_law`),
  every step problem solved directly (``--solver cholesky``);
* ``engine, compiled, --solver prox`` — the same step problems solved by prox_spatial;
* ``engine, Python controller`` — the same step with the ``CascadeController`` object;
* ``engine alone (τ = 0)`` — the step without any controller (arms fall; cost floor);
* ``engine + no-op Python controller`` — the same, with a Python controller that returns the
  same zero torques: the difference to the previous row is the per-step interpreter hop
  (``numba.objmode`` + the call) that the compiled law does not pay;
* ``engine alone, environment as a compliant row`` — the floor with
  ``contact=kelvin-voigt-coulomb`` (μ = 0.3; the arms fall, the object never touches: the
  rows' cost only shows in the scene rows of docs/fixed-grasp.md).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from nsmb.spatial import simulate as spatial_simulate  # noqa: E402
from nsmb.studies.fixed_grasp.engine_closure import spatial_model  # noqa: E402
from nsmb.studies.fixed_grasp.scene import build, simulate  # noqa: E402


def _engine_alone(h: float, t_final: float, noop: bool = False, **model_kw) -> float:
    system, _, _, _ = build()
    m, s0 = spatial_model(system, **model_kw)
    ctrl = None
    if noop:
        zero = np.zeros(m.n_u)

        def ctrl(t, q, u, sensors):
            return zero
    return spatial_simulate(m, s0, h=h, t_final=t_final, controller=ctrl).us_per_step


def _scene(h: float, t_final: float, **kw) -> float:
    t0 = time.perf_counter()
    res, _ = simulate(h=h, t_final=t_final, record_every=10, **kw)
    wall = time.perf_counter() - t0
    if kw.get("closure", "engine") == "engine":
        return res.meta["engine"]["us_per_step"]
    return 1e6 * min(res.loop_wall_s, wall) / max(res.steps, 1)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-final", type=float, default=0.2)
    ap.add_argument("--h", type=float, default=1e-4)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    rows = {
        "engine, compiled controller (cholesky)": lambda T: _scene(a.h, T),
        "engine, compiled, --solver prox": lambda T: _scene(a.h, T, solver="prox"),
        "engine, Python controller": lambda T: _scene(a.h, T, compiled=False),
        "engine alone (tau = 0)": lambda T: _engine_alone(a.h, min(T, 0.02)),
        "engine + no-op Python controller": lambda T: _engine_alone(a.h, min(T, 0.02), True),
        "engine alone, env. compliant row": lambda T: _engine_alone(
            a.h, min(T, 0.02), contact="kelvin-voigt-coulomb"),
    }
    out = {}
    for name, f in rows.items():
        f(10 * a.h)  # warm-up: compile / load the caches
        out[name] = min(f(a.t_final) for _ in range(a.repeat))
        print(f"{name:38s} {out[name]:9.1f} µs/step", flush=True)
    print(json.dumps({"h": a.h, "t_final": a.t_final, "us_per_step": out}, ensure_ascii=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
