"""Thesis Table 2.1, its max force error row: what sets it, study 2 under modelling and
numerical variants.

Each variant runs study 2 (tracking, 50 % uncertainty, thesis §2.7) for both controllers over
``seeds`` perturbation draws and reports the linear/FT ratio of the max force error (median, range,
seeds where FT is smaller), the time of the maxima and the same ratio with the metric
started at 1 s and 2 s. Writes ``OUT/max_force_variants.md`` and ``.json``.

Usage::

    python problems/ft_impedance_max_force.py --out results/max-force [--set seeds=10 \
        variants=base,double force_term=double]

``force_term`` is the linear baseline's force term in every variant: ``single`` (default,
``K_f e_f`` of (2.47)) or ``double`` (``2 K_f e_f``, (2.56) at α = 1).
Variants: ``base`` (the studies' default: the engine's midpoint step, h = 0.5 ms, ZOH
controller, set-valued friction); ``double`` (linear baseline ``2 K_f e_f``); ``h1e-4``;
``no-saturation``; ``no-friction``; ``smooth`` (``tanh(1000 θ̇)`` friction); ``smooth-h1e-4``
(the same friction at h = 0.1 ms; 3 seeds).
"""

from __future__ import annotations

import json
from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

import numpy as np  # noqa: E402

from nsmb.robots import JointFriction  # noqa: E402
from nsmb.studies.ft_impedance.engine import simulate_arm_engine  # noqa: E402
from nsmb.studies.ft_impedance.report import metrics  # noqa: E402
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, build  # noqa: E402

#: name -> (settings for both controllers, settings for the linear one only, smoothing, seeds cap)
VARIANTS = {
    "base": ({}, {}, 0.0, None),
    "double": ({}, {"force_term": "double"}, 0.0, None),
    "h1e-4": ({"h": 1e-4}, {}, 0.0, None),
    "no-saturation": ({"saturation": "off"}, {}, 0.0, None),
    "no-friction": ({"friction": "off"}, {}, 0.0, None),
    "smooth": ({}, {}, 1000.0, None),
    "smooth-h1e-4": ({"h": 1e-4}, {}, 1000.0, 3),
}


def _one(ctl: str, seed: int, common: dict, lin_only: dict, smoothing: float) -> dict:
    kw = dict(common) | (lin_only if ctl == "linear" else {})
    cfg = FTImpedanceConfig(study="tracking", controller=ctl, uncertainty=0.5, seed=seed, **kw)
    plant, wall, ctrl, q0 = build(cfg)
    if smoothing > 0 and plant.friction is not None:
        f = plant.friction
        plant = plant.replace(friction=JointFriction(f.viscous, f.coulomb, f.offset,
                                                     smoothing=smoothing))
    r = simulate_arm_engine(plant, wall, ctrl, q0, t_final=cfg.duration, h=cfg.h)
    m = metrics(r)
    ef = np.abs(r.f_d - r.f_n)
    out = {"max_force": m["max_force"], "iae_force": m["iae_force"],
           "t_max_force": float(r.t[int(np.argmax(ef))]),
           "max_xi_n": float(np.abs(r.xi_vec[:, 0]).max())}
    for t0 in (1.0, 2.0):
        out[f"max_force_from_{t0:g}s"] = metrics(r, t_from=t0)["max_force"]
    return out


def study(name: str, seeds: int, force_term: str = "single") -> dict:
    common, lin_only, smoothing, cap = VARIANTS[name]
    lin_only = {"force_term": force_term} | lin_only
    n = seeds if cap is None else min(seeds, cap)
    rows = []
    for seed in range(n):
        row = {ctl: _one(ctl, seed, common, lin_only, smoothing)
               for ctl in ("linear", "finite-time")}
        rows.append(row)
        print(f"{name} seed {seed}: max force lin {row['linear']['max_force']:.3f} FT "
              f"{row['finite-time']['max_force']:.3f}", flush=True)
    return {"seeds": n, "rows": rows}


def _ratio(rows: list[dict], key: str) -> np.ndarray:
    return np.array([r["linear"][key] / r["finite-time"][key] for r in rows])


def table(results: dict) -> str:
    lines = ["| variant | seeds | max-force ratio lin/FT: median [min, max] | FT smaller in | "
             "from 1 s | from 2 s | median max abs(Ξ_n) lin / FT [m/s²] |",
             "|---|---|---|---|---|---|---|"]
    for name, res in results.items():
        r = _ratio(res["rows"], "max_force")
        r1 = _ratio(res["rows"], "max_force_from_1s")
        r2 = _ratio(res["rows"], "max_force_from_2s")
        xl = np.median([row["linear"]["max_xi_n"] for row in res["rows"]])
        xf = np.median([row["finite-time"]["max_xi_n"] for row in res["rows"]])
        lines.append(f"| {name} | {res['seeds']} | {np.median(r):.3g} [{r.min():.3g}, "
                     f"{r.max():.3g}] | {int(np.count_nonzero(r > 1))}/{len(r)} | "
                     f"{np.median(r1):.3g} | {np.median(r2):.3g} | {xl:.2f} / {xf:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Every variant over the seeds; writes and prints the table."""
    a = _cli.parser(__doc__, "results/max-force").parse_args(argv)
    sets = _cli.assignments(a.set, {"seeds": 10, "variants": ",".join(VARIANTS),
                                    "force_term": "single"})
    seeds = int(sets.get("seeds", 10))
    names = [v.strip() for v in sets.get("variants", ",".join(VARIANTS)).split(",") if v.strip()]
    bad = [v for v in names if v not in VARIANTS]
    if bad or seeds < 1:
        raise SystemExit(f"unknown variants {bad} or seeds < 1 (known: {sorted(VARIANTS)})")
    force_term = sets.get("force_term", "single")
    if force_term not in ("single", "double"):
        raise SystemExit(f"force_term must be 'single' or 'double', got {force_term!r}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    results = {name: study(name, seeds, force_term) for name in names}
    (out / "max_force_variants.json").write_text(json.dumps(results, indent=1))
    md = table(results)
    (out / "max_force_variants.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
