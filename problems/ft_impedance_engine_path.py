"""The Puma studies on the engine against the semi-implicit oracle loop, set-valued friction.

Runs study 1 (set-point, 5 s) and study 2 (tracking, 20 s) of thesis §2.7 with 50 %
uncertainty (seed 0; the plant with the thesis-form joint friction, set-valued Coulomb
terms, and torque saturation) for both controllers, on the tests' oracle loop
(``tests/ft/oracle_plant.py``, :func:`simulate_arm` with ``scheme="semi-implicit"``: a plain
Python loop, semi-implicit Euler, viscous and Coulomb friction implicit, Coulomb by
projected Gauss–Seidel) and on the engine
(:func:`nsmb.studies.ft_impedance.engine.simulate_arm_engine`: the spatial midpoint Moreau
step with the compiled FT-HIC law, Coulomb friction as box rows, viscous friction explicit),
at ``h`` and ``h/2``. Reports the Table 2.1 metrics of both, their differences, the
trajectories' largest differences (the engine's row ``k`` at ``(t_k + h/2, q_M,k, u_A,k)``
against the oracle's row ``k`` at ``(t_k, q_k, u_k)``: the same discrete variables) and the
µs per step of both. Writes ``OUT/engine_path.md`` and ``.json``.

Usage::

    python problems/ft_impedance_engine_path.py --out results/engine-path \
        [--set studies=setpoint,tracking controllers=finite-time,linear h=5e-4 seed=0]
"""

from __future__ import annotations

import json
from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

import numpy as np  # noqa: E402

from nsmb.studies.ft_impedance.engine import simulate_arm_engine  # noqa: E402
from nsmb.studies.ft_impedance.report import metrics  # noqa: E402
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, build  # noqa: E402
from tests.ft.oracle_plant import simulate_arm  # noqa: E402 (the checkout is on sys.path)

#: the metrics compared (Table 2.1 rows)
KEYS = ("max_quat", "iae_quat", "max_pos", "iae_pos", "max_force", "iae_force", "max_tau",
        "rms_tau")


def pair(study: str, controller: str, h: float = 5e-4, seed: int = 0,
         t_final: float = 0.0) -> dict:
    """The oracle and the engine on one configuration: their metrics, the differences,
    timings.

    ``t_final = 0``: the study's own duration (5 s, 20 s).
    """
    cfg = FTImpedanceConfig(study=study, controller=controller, uncertainty=0.5, seed=seed,
                            h=h, t_final=t_final)
    runs = {}
    for name, sim in (("oracle", simulate_arm), ("engine", simulate_arm_engine)):
        plant, wall, ctrl, q0 = build(cfg)
        runs[name] = sim(plant, wall, ctrl, q0, t_final=cfg.duration, h=cfg.h)
    a, b = runs["oracle"], runs["engine"]
    n = len(b.t)
    ma, mb = metrics(a), metrics(b)
    steps = int(round(cfg.duration / h))
    return {
        "study": study, "controller": controller, "h": h, "seed": seed,
        "duration": cfg.duration,
        "oracle": {k: ma[k] for k in KEYS}, "engine": {k: mb[k] for k in KEYS},
        "diff": {k: mb[k] - ma[k] for k in KEYS},
        "max_dq": float(np.abs(b.q - a.q[:n]).max()),
        "max_du": float(np.abs(b.u - a.u[:n]).max()),
        "max_dfn": float(np.abs(b.f_n - a.f_n[:n]).max()),
        "max_dtau": float(np.abs(b.tau - a.tau[:n]).max()),
        "max_fn": float(np.abs(a.f_n).max()), "max_fn_engine": float(np.abs(b.f_n).max()),
        "unconverged": {"oracle": int(a.friction_unconverged),
                        "engine": int(b.friction_unconverged)},
        "engine_max_residual": float(b.meta["max_residual"]),
        "stick_fraction": float(np.mean(np.abs(b.meta["lambda_f"])
                                        < h * np.asarray(b.meta["joint_coulomb"][0])
                                        * (1 - 1e-9))),
        "us_per_step": {"oracle": 1e6 * a.wall_s / steps, "engine": 1e6 * b.wall_s / steps},
    }


def table(rows: list[dict]) -> str:
    """Markdown: one block per configuration."""
    lines = []
    for r in rows:
        lines += [f"### {r['study']}, {r['controller']}, h = {r['h']:g} s, seed {r['seed']}",
                  "", "| metric | oracle | engine | difference |", "|---|---|---|---|"]
        for k in KEYS:
            lines.append(f"| {k} | {r['oracle'][k]:.6g} | {r['engine'][k]:.6g} | "
                         f"{r['diff'][k]:+.3g} |")
        lines += ["", f"max |Δq| {r['max_dq']:.3g} rad, max |Δu| {r['max_du']:.3g} rad/s, "
                  f"max |Δf_n| {r['max_dfn']:.3g} N, max |Δτ| {r['max_dtau']:.3g} N m; "
                  f"max |f_n| {r['max_fn']:.4g} N (engine {r['max_fn_engine']:.4g} N); "
                  f"joint rows sticking {100 * r['stick_fraction']:.0f} %; unconverged steps "
                  f"{r['unconverged']['oracle']} / {r['unconverged']['engine']}; µs/step "
                  f"{r['us_per_step']['oracle']:.1f} / {r['us_per_step']['engine']:.1f}", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Every configuration at h and h/2; writes and prints the table."""
    a = _cli.parser(__doc__, "results/engine-path").parse_args(argv)
    sets = _cli.assignments(a.set, {"studies": "", "controllers": "", "h": "", "seed": ""})
    studies = sets.get("studies", "setpoint,tracking").split(",")
    ctls = sets.get("controllers", "finite-time,linear").split(",")
    h = float(sets.get("h", 5e-4))
    seed = int(sets.get("seed", 0))
    rows = []
    for st in studies:
        for c in ctls:
            for hh in (h, h / 2):
                rows.append(pair(st.strip(), c.strip(), hh, seed))
                print(table(rows[-1:]), flush=True)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "engine_path.json").write_text(json.dumps(rows, indent=1))
    (out / "engine_path.md").write_text(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
