"""µs per step of the non-fixed grasp S1 (target: ≤ 25 µs/step, 1 s = 25,000 steps
in < 0.65 s of loop time), with a breakdown of where the time goes.

    python benchmarks/bench_grasp.py [--repeat 3] [--t-final 1.0]

Reported (best of ``--repeat`` runs, warm numba cache; compile time separately):

- ``full``: S1 as shipped — the engine's compiled loop evaluating the controller's compiled
  law (3.136) itself (:mod:`nsmb.actuation`, ``stats.json``'s ``us_per_step``);
- ``full, Python call``: the same run with ``compiled_controller=False`` — the loop calling
  the Python controller once per step through ``numba.objmode`` (the same trajectory, bit
  for bit; checked here);
- ``table``: the same run with a trivial Python controller that returns the torques of
  the ``full`` run by step index — the loop plus the per-step callback cost alone;
- ``controller``: the PD + gravity controller alone, called from Python (its cost inside
  the callback), and the same kernel (:func:`nsmb.control.pd.pd_gravity_kernel`) called
  from a compiled loop — what it would cost if the engine called it without objmode;
- ``solve``: the warm-started prox kernel in a compiled loop over the run's two-contact
  step problems (rebuilt from the saved states), i.e. the solver's share of a step;
- ``no-controller``: the engine loop without any controller (arms fall, contacts open —
  a different contact history, so only a floor for assembly + update).

The machine has 2 shared cores: compare figures within one run only.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from contact.kernels import prox_planar  # noqa: E402
from nsmb.control.pd import pd_gravity_kernel  # noqa: E402
from nsmb.studies.nonfixed_grasp.control import grasp_controller  # noqa: E402
from nsmb.studies.nonfixed_grasp.fixtures import step_problem  # noqa: E402
from nsmb.studies.nonfixed_grasp.scene import scenario_params, simulate_grasp  # noqa: E402


class TableController:
    """Returns precomputed torques by step (the callback's cost without the control law)."""

    def __init__(self, taus: np.ndarray, h: float) -> None:
        self.taus = taus
        self.h = h

    def reset(self) -> None:
        pass

    def __call__(self, t, q, u, sensors):
        return self.taus[min(int(t / self.h), self.taus.shape[0] - 1)]


@njit(cache=True)
def _solve_loop(Gs, cs, mu, tol, lam, xi, iters):
    """Warm-started prox on a sequence of step problems, as the engine does."""
    for k in range(Gs.shape[0]):
        it, _ = prox_planar(Gs[k], cs[k], mu, 0, lam, xi, tol, 10_000)
        iters[k] = it


@njit(cache=True)
def _kernel_loop(n, t, q, u, fp, ip, out):
    s = 0.0
    for _ in range(n):
        pd_gravity_kernel(t, q, u, fp, ip, out)
        s += out[0]
    return s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="non-fixed grasp S1 µs/step")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--t-final", type=float, default=1.0)
    args = ap.parse_args(argv)
    p = scenario_params("S1", t_final=args.t_final)

    best = {}
    compile_s = None
    for _ in range(args.repeat):
        tr = simulate_grasp(p)
        compile_s = tr.metadata["compile_s"] if compile_s is None else compile_s
        best["full"] = min(best.get("full", np.inf), tr.metadata["us_per_step"])
        tp = simulate_grasp(p, compiled_controller=False)
        best["full, Python call"] = min(best.get("full, Python call", np.inf),
                                        tp.metadata["us_per_step"])
    same = all(np.array_equal(getattr(tr, k), getattr(tp, k)) for k in ("q", "u", "lambda_n",
                                                                      "lambda_t"))
    n = tr.lambda_n.shape[0]
    ctrl = grasp_controller(p)
    h = p.h
    qM = tr.q[:-1] + 0.5 * h * tr.u[:-1]
    tM = tr.t[:-1] + 0.5 * h
    taus = np.array([ctrl(tM[k], qM[k], tr.u[k], None) for k in range(n)])
    for _ in range(args.repeat):
        tb = simulate_grasp(p, controller=TableController(taus, h))
        best["table"] = min(best.get("table", np.inf), tb.metadata["us_per_step"])
    drift = float(np.max(np.abs(tb.q - tr.q)))
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        for k in range(n):
            ctrl(tM[k], qM[k], tr.u[k], None)
        best["controller (Python call)"] = min(best.get("controller (Python call)", np.inf),
                                               1e6 * (time.perf_counter() - t0) / n)
    fp, ip, out = ctrl.kernel_args()
    _kernel_loop(1, 0.1, qM[0], tr.u[0], fp, ip, out)
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        _kernel_loop(n, 0.1, qM[0], tr.u[0], fp, ip, out)
        best["controller (compiled call)"] = min(best.get("controller (compiled call)", np.inf),
                                                 1e6 * (time.perf_counter() - t0) / n)
    probs = [step_problem(p, tr, k, controller=ctrl) for k in range(n)]
    four = [sp for sp in probs if sp.c.size == 4]
    Gs = np.array([sp.G for sp in four])
    cs = np.array([sp.c for sp in four])
    iters = np.zeros(len(four), dtype=np.int64)
    lam, xi = np.zeros(4), np.zeros(4)
    _solve_loop(Gs[:2], cs[:2], four[0].mu, p.tol, lam, xi, iters[:2])
    for _ in range(args.repeat):
        lam[:] = 0.0
        t0 = time.perf_counter()
        _solve_loop(Gs, cs, four[0].mu, p.tol, lam, xi, iters)
        best["solve (prox, warm, compiled)"] = min(
            best.get("solve (prox, warm, compiled)", np.inf),
            1e6 * (time.perf_counter() - t0) / len(four))
    sweeps = iters
    for _ in range(args.repeat):
        tn = simulate_grasp(p, controller=None)
        best["no-controller"] = min(best.get("no-controller", np.inf),
                                    tn.metadata["us_per_step"])

    print(f"non-fixed grasp S1, {n} steps (h = {h:g} s), best of {args.repeat}; "
          f"numba compile/cache load {compile_s:.2f} s (not timed)")
    for k, v in best.items():
        print(f"  {k:32s} {v:8.2f} µs/step")
    print(f"  loop time of 1 s of S1: {best['full'] * 25_000 / 1e6:.3f} s (target < 0.65 s)")
    print(f"  compiled law vs Python call: trajectories bit-identical: {same}")
    print(f"  callback overhead (table - no-controller floor) ≈ "
          f"{best['table'] - best['no-controller']:.2f} µs; control law in the callback ≈ "
          f"{best['full, Python call'] - best['table']:.2f} µs")
    print(f"  prox sweeps per solve (warm, both contacts active): mean {np.mean(sweeps):.2f}, "
          f"max {max(sweeps)}; table-run drift from full run {drift:.1e} (same torques)")
    projected = best["no-controller"] + best["controller (compiled call)"]
    print(f"  no-controller floor + compiled kernel: ≈ {projected:.1f} µs/step (compare 'full')")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
