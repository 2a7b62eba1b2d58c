"""Problem ``teleop-robots``: IMPACT on the identified CFT robot axes (Sec. 4.5), Figs. 4.13–4.25.

Parts (``--set part=...``):

* ``ramp`` — Fig. 4.13: identified plants (4.54)/(4.55) with the 50 % perturbed nominal models
  of Table 4.2, q_ref = 0.1 h(t) (4.56), unit-slope ramp output disturbance from 30 s [P],
  ε = 0.045, A0 = 1, n = 3, T0 = 2, T_d = 0.25 s, L = 0.3125 s (25 % delay uncertainty);
  IMPACT vs Smith-only.
* ``robustness`` — Figs. 4.14/4.15: ε = 0.03, T0 = 0.15 with n ∈ {15, 8, 3}; n = 3 with
  T0 ∈ {10, 5, 0.15}.
* ``compare`` — Figs. 4.17/4.18, Table 4.2: IMPACT (ε = 0.0165, n = 2, T0 = 0.65, T_d = 0.2,
  L = 0.25) vs the wave-variable baseline on the App. G reference (Δ = 0.1 m [P]).
* ``experiment`` — Figs. 4.20–4.25 on the linear identified plants with Coulomb friction
  under-compensated by 20 % (τ_c = 1.2 τ̂_c, a project choice) and the tanh compensation
  (4.52)–(4.53), Ts = 2 ms, App. G reference.

Overrides ``Td``, ``L``, ``eps``, ``n``, ``T0`` (default None = the thesis value of each
configuration) apply to every IMPACT run of the selected parts; ``Td`` also to the delayed
no-IMPACT run (Fig. 4.21) and the scattering channel.
"""

from __future__ import annotations

import numpy as np

from nsmb.studies.teleop.delay import ProblemResult
from nsmb.teleop.cases import (
    ALPHA,
    MASTER_IDENTIFIED,
    MASTER_NOMINAL_50,
    SLAVE_IDENTIFIED,
    SLAVE_NOMINAL_50,
    TAU_C_HAT_MASTER,
    TAU_C_HAT_SLAVE,
)
from nsmb.teleop.models import FrictionCompensation, Plant1DOF
from nsmb.teleop.plots import comparison_figure, control_figure, teleop_figure
from nsmb.teleop.problem import problem_main
from nsmb.teleop.reference import APPG, appg_period, appg_repetitive
from nsmb.teleop.robustness import (
    additive_uncertainty,
    beta,
    default_grid,
    robustness_figure,
    robustness_margin,
)
from nsmb.teleop.scattering import ScatteringConfig, simulate_scattering
from nsmb.teleop.simulate import TeleopConfig, simulate_teleop

NAME = "teleop-robots"

DEFAULTS: dict = {
    "part": "all",  # ramp | robustness | compare | experiment | all
    "Td": None,
    "L": None,
    "eps": None,
    "n": None,
    "T0": None,
    # auto (ramp/compare/robustness: perturbed 50 %, experiment: identified),
    # identified or perturbed
    "nominal": "auto",
    "friction": True,  # experiment: Coulomb friction in the virtual robots
    "tau_c_factor": 1.2,  # true/compensated Coulomb level
    "stroke": APPG["stroke"],
    "cycles": 5,  # App. G cycles for compare/experiment
    "Ts_experiment": 2e-3,
    "Ts": 1e-3,
}

#: Figs. 4.20–4.25 configurations: mode, ε, T_d, n, T0, L (None = T_d).
EXPERIMENTS = {
    "fig4_20": dict(mode="plain", eps=0.045, Td=0.0),
    "fig4_21": dict(mode="plain", eps=0.09, Td=0.25),
    "fig4_22": dict(mode="impact", eps=0.045, Td=0.25, n=3, T0=2.0),
    "fig4_23": dict(mode="impact", eps=0.0535, Td=0.5, n=3, T0=3.0),
    "fig4_24": dict(mode="impact", eps=0.05, Td=0.25, n=2, T0=2.0, ramp_onset=85.0),
    "fig4_25": dict(mode="impact", eps=0.0675, Td=0.25, n=4, T0=6.0, L=0.275),
}


def _over(p: dict, case: dict, key: str):
    if case.get("mode", "impact") == "impact" and p.get(key) is not None:
        return p[key]
    return case.get(key)


def _nominals(p: dict, default: str) -> tuple[Plant1DOF, Plant1DOF]:
    kind = default if p["nominal"] == "auto" else p["nominal"]
    if kind == "identified":
        return MASTER_IDENTIFIED, SLAVE_IDENTIFIED
    if kind == "perturbed":
        return MASTER_NOMINAL_50, SLAVE_NOMINAL_50
    raise ValueError(f"nominal must be auto, identified or perturbed, got {p['nominal']!r}")


def _ramp(p: dict, res: ProblemResult) -> None:
    Mn, Sn = _nominals(p, "perturbed")
    Td = 0.25 if p["Td"] is None else p["Td"]
    L = 1.25 * Td if p["L"] is None else p["L"]
    eps = 0.045 if p["eps"] is None else p["eps"]
    n = 3 if p["n"] is None else int(p["n"])
    T0 = 2.0 if p["T0"] is None else p["T0"]
    t = np.arange(int(round(100.0 / p["Ts"])) + 1) * p["Ts"]
    d = np.where(t > 30.0, t - 30.0, 0.0)
    runs = {}
    for mode in ("impact", "smith"):
        cfg = TeleopConfig(MASTER_IDENTIFIED, SLAVE_IDENTIFIED, Mn, Sn, eps=eps, Ts=p["Ts"],
                           T1=Td, T2=Td, L=L, mode=mode, A0=(1.0,), n=n, T0=T0)
        runs[mode] = simulate_teleop(cfg, 0.1 * np.ones_like(t), d)
    res.runs["ramp"] = runs
    res.figures["fig4_13"] = teleop_figure(
        runs["impact"], f"Fig. 4.13: ramp disturbance, IMPACT eps={eps}, n={n}, T0={T0}, "
        f"Td={Td}, L={L}", unit="m")
    res.figures["fig4_13_compare"] = comparison_figure(
        {"IMPACT": runs["impact"], "Smith only": runs["smith"]}, "Fig. 4.13 setting")
    m = runs["impact"].window(80.0, 100.0)
    res.summary["ramp"] = {
        "impact_slave_residual_80_100": float(np.max(np.abs(runs["impact"].slave_error()[m]))),
        "smith_slave_residual_80_100": float(np.max(np.abs(runs["smith"].slave_error()[m]))),
        "smith_expected_2x2eps_Bs_over_Bs_nominal": 4 * eps * SLAVE_IDENTIFIED.B / Sn.B,
        "Td": Td, "L": L, "eps": eps, "n": n, "T0": T0,
    }


def _robustness(p: dict, res: ProblemResult) -> None:
    _, Sn = _nominals(p, "perturbed")
    Td = 0.25 if p["Td"] is None else p["Td"]
    L = 1.25 * Td if p["L"] is None else p["L"]
    eps = 0.03 if p["eps"] is None else p["eps"]
    w = default_grid(1e-3, 1e3, 2000)
    la = additive_uncertainty(w, SLAVE_IDENTIFIED, Sn, eps, Td, L)
    summ = {}
    for fig, sweep in (("fig4_14", [(15, 0.15), (8, 0.15), (3, 0.15)]),
                       ("fig4_15", [(3, 10.0), (3, 5.0), (3, 0.15)])):
        betas = {}
        for n, T0 in sweep:
            betas[f"beta n={n}, T0={T0:g}"] = beta(w, eps, L, n, T0, [1.0])
            mg = robustness_margin(w, SLAVE_IDENTIFIED, Sn, eps, Td, L, n, T0, [1.0])
            summ[f"{fig} n={n} T0={T0:g}"] = {"min_beta_over_la": mg.ratio, "at_omega": mg.omega,
                                              "sufficient_condition_holds": mg.holds}
        res.figures[fig] = robustness_figure(w, la, betas, f"{fig}: eps={eps}, Td={Td}, L={L}")
    res.summary["robustness"] = summ


def _appg(p: dict, Ts: float):
    horizon = p["cycles"] * appg_period(p["stroke"])
    t = np.arange(int(round(horizon / Ts)) + 1) * Ts
    q, qd, qdd, _ = appg_repetitive(t, stroke=p["stroke"])
    return t, q, qd, qdd


def _compare(p: dict, res: ProblemResult) -> None:
    Mn, Sn = _nominals(p, "perturbed")
    Ts = p["Ts"]
    t, q, qd, qdd = _appg(p, Ts)
    Td = 0.2 if p["Td"] is None else p["Td"]
    L = 0.25 if p["L"] is None else p["L"]
    eps = 0.0165 if p["eps"] is None else p["eps"]
    n = 2 if p["n"] is None else int(p["n"])
    T0 = 0.65 if p["T0"] is None else p["T0"]
    cfg = TeleopConfig(MASTER_IDENTIFIED, SLAVE_IDENTIFIED, Mn, Sn, eps=eps, Ts=Ts, T1=Td,
                       T2=Td, L=L, mode="impact", A0=(1.0,), n=n, T0=T0)
    p0 = APPG["p0"]
    imp = simulate_teleop(cfg, q, offset=p0, qref_d=qd, qref_dd=qdd)
    wav = simulate_scattering(ScatteringConfig(T1=Td, T2=Td, Ts=Ts), q, qd, offset=p0)
    res.runs["compare"] = {"impact": imp, "scattering": wav}
    res.figures["fig4_17"] = comparison_figure({"IMPACT": imp, "scattering": wav},
                                               "Fig. 4.17: IMPACT (dashed) vs scattering (solid)")
    res.figures["fig4_18"] = control_figure({"IMPACT": imp, "scattering": wav},
                                            "Fig. 4.18: control inputs")
    res.summary["compare"] = {"impact": imp.metrics(), "scattering": wav.metrics(),
                              "Td": Td, "L": L, "eps": eps, "n": n, "T0": T0,
                              "note": "Table 4.3 is not reproducible: the thesis gives neither its "
                                      "reference nor its metrics"}


def _experiment(p: dict, res: ProblemResult) -> None:
    Mn, Sn = _nominals(p, "identified")
    Ts = p["Ts_experiment"]
    t, q, qd, qdd = _appg(p, Ts)
    M, S = MASTER_IDENTIFIED, SLAVE_IDENTIFIED
    comp = {}
    if p["friction"]:
        f = p["tau_c_factor"]
        M = Plant1DOF(M.J, M.B, M.C, f * TAU_C_HAT_MASTER)
        S = Plant1DOF(S.J, S.B, S.C, f * TAU_C_HAT_SLAVE)
        comp = dict(comp_m=FrictionCompensation(TAU_C_HAT_MASTER, ALPHA),
                    comp_s=FrictionCompensation(TAU_C_HAT_SLAVE, ALPHA))
    period = appg_period(p["stroke"])
    tau = np.mod(t, period)
    half = period / 2
    # cruise phases of both strokes (constant velocity), after the first cycle
    cruise = ((tau > 0.5 * half) & (tau < 0.66 * half)) | ((tau > 1.5 * half) & (tau < 1.66 * half))
    cruise &= t > period
    summ = {}
    runs = {}
    for name, case in EXPERIMENTS.items():
        Td = case["Td"] if (p["Td"] is None or name == "fig4_20") else p["Td"]
        L = _over(p, case, "L")
        L = Td if L is None else L
        cfg = TeleopConfig(M, S, Mn, Sn, eps=_over(p, case, "eps"), Ts=Ts, T1=Td, T2=Td, L=L,
                           mode=case["mode"], A0=(1.0,), n=int(_over(p, case, "n") or 3),
                           T0=float(_over(p, case, "T0") or 2.0), **comp)
        d = np.zeros_like(t)
        if "ramp_onset" in case:  # virtual ramp at the slave output [P: 1 mm/s]
            d = np.where(t > case["ramp_onset"], 1e-3 * (t - case["ramp_onset"]), 0.0)
        r = simulate_teleop(cfg, q, d, offset=APPG["p0"], qref_d=qd, qref_dd=qdd)
        runs[name] = r
        e_s, e_m = r.slave_error(), r.master_error()
        # the part of the error caused by friction (and the virtual ramp): run without both
        lin = cfg.with_(master=MASTER_IDENTIFIED, slave=SLAVE_IDENTIFIED,
                        comp_m=FrictionCompensation(), comp_s=FrictionCompensation())
        r0 = simulate_teleop(lin, q, offset=APPG["p0"], qref_d=qd, qref_dd=qdd)
        offset = e_s - r0.slave_error()
        after = t > period
        summ[name] = {
            "mode": case["mode"], "eps": cfg.eps, "Td": Td, "L": L, "n": cfg.n, "T0": cfg.T0,
            "slave_max_abs_error_m": float(np.max(np.abs(e_s[after]))),
            "master_max_abs_error_m": float(np.max(np.abs(e_m[after]))),
            "slave_max_error_pct_stroke": float(100 * np.max(np.abs(e_s[after])) / p["stroke"]),
            "master_max_error_pct_stroke": float(100 * np.max(np.abs(e_m[after])) / p["stroke"]),
            "slave_max_abs_error_linear_m": float(np.max(np.abs(r0.slave_error()[after]))),
            "slave_offset_cruise_m": float(np.mean(np.abs(offset[cruise]))),
            "stable": bool(np.all(np.isfinite(r.qs)) and np.max(np.abs(e_s)) < 10 * p["stroke"]),
        }
        res.figures[name] = teleop_figure(r, f"{name}: {case['mode']}, eps={cfg.eps}, Td={Td}, "
                                          f"L={L}", d_scale=1.0, unit="m")
    res.runs["experiment"] = runs
    res.summary["experiment"] = summ


PARTS = {"ramp": _ramp, "robustness": _robustness, "compare": _compare, "experiment": _experiment}


def run(params: dict | None = None) -> ProblemResult:
    """Run the selected parts of ``teleop-robots`` with ``params`` over :data:`DEFAULTS`."""
    p = dict(DEFAULTS)
    p.update(params or {})
    unknown = set(p) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown parameters {sorted(unknown)}")
    parts = list(PARTS) if p["part"] == "all" else [p["part"]]
    if "experiment" in parts and not p["cycles"] >= 2:
        # the experiment's error figures are taken after the first App. G cycle
        raise ValueError(f"cycles must be >= 2 for part='experiment' (its errors are measured "
                         f"after the first cycle), got cycles={p['cycles']!r}")
    res = ProblemResult()
    for part in parts:
        if part not in PARTS:
            raise ValueError(f"part must be one of {sorted(PARTS)} or all, got {part!r}")
        PARTS[part](p, res)
    res.summary["params"] = p
    return res


def main(argv: list[str] | None = None) -> int:
    """``problems/teleop_robots.py --out DIR --set key=value ...``."""
    return problem_main(NAME, __doc__.splitlines()[0], DEFAULTS, run, argv)


def _cli_run(params: dict, *, h: float | None = None, t_final: float | None = None,
             solver: str = "prox", progress: bool = False):
    """``nsmb run teleop-robots``: trajectory of the first time-domain run plus the figures,
    ``summary.json`` and ``teleop_runs.npz`` (``--h``/``--t-final`` do not apply)."""
    from nsmb.studies.teleop.trajectory import normalize, study_trajectory

    res = run(normalize(params, DEFAULTS))
    r = next((r for modes in res.runs.values() for r in modes.values()), None)
    tr = study_trajectory(res, r)
    if r is not None:  # which run q is, and its delays, for `nsmb replay` (nsmb/viz/teleop.py)
        from nsmb.studies.teleop.trajectory import replay_run_info

        key = next(f"{c}/{m}" for c, modes in res.runs.items() for m in modes)
        tr.metadata["replay_run"] = replay_run_info(key, r, "linear")
    return tr


def _scene():
    from nsmb.studies.base import Scene

    return Scene(NAME, "IMPACT on the identified robot axes, Sec. 4.5 (Figs. 4.13-4.25)",
                 DEFAULTS, run=_cli_run, h=1e-3, t_final=100.0, options=())


SCENE = _scene()
