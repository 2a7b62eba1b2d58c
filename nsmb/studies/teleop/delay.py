"""Problem ``teleop-delay``: IMPACT on the Sec. 4.4 devices (Table 4.1), Figs. 4.8–4.11.

* Fig. 4.8: parabolic output disturbance, ``A0 = (n T0 + 2L) s + 1`` (4.34), n = 3, T0 = 2.
* Fig. 4.9: the two-sinusoid disturbance (4.49), Φ of (4.50), N = 4, n = 5, T0 = 3, A0 (4.51).
* Figs. 4.10/4.11: |l_a| and β for n ∈ {9, 6, 3} (T0 = 1) and T0 ∈ {10, 5, 1} (n = 3), ε = 0.1;
  plus the Nyquist plot of the uncertainty loop for the n = 3, T0 = 1 case.

Each time-domain case also runs Smith-only and plain PERR for comparison. Values the thesis
leaves open (project choices): disturbance onset 50 s, horizons 300 s / 500 s, unit step reference.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nsmb.teleop.cases import TABLE41_L, TABLE41_NOMINAL, TABLE41_REAL, TABLE41_TD, TABLE41_TS
from nsmb.teleop.design import a0_polynomial, sinusoid_phi
from nsmb.teleop.plots import comparison_figure, teleop_figure
from nsmb.teleop.problem import problem_main
from nsmb.teleop.robustness import (
    additive_uncertainty,
    beta,
    default_grid,
    nyquist_figure,
    nyquist_loop,
    robustness_figure,
    robustness_margin,
)
from nsmb.teleop.simulate import TeleopConfig, simulate_teleop

NAME = "teleop-delay"

#: ``--set`` parameters; None = the thesis value of each case.
DEFAULTS: dict = {
    "case": "all",  # fig4.8 | fig4.9 | robustness | all
    "Td": TABLE41_TD,  # actual one-way delay (s), both directions
    "L": TABLE41_L,  # nominal one-way delay of the IMPACT model (s)
    "eps": 0.25,  # ε of W for the time-domain cases
    "n": None,  # estimator order (None: 3 for Fig. 4.8, 5 for Fig. 4.9)
    "T0": None,  # estimator time constant (None: 2 for Fig. 4.8, 3 for Fig. 4.9)
    "a0": "printed",  # Fig. 4.9 A0: printed (4.51) | diophantine | interpolate
    "Ts": TABLE41_TS,
    "model": "tustin",  # discrete nominal loop: tustin | exact
    "onset": 50.0,
    "horizon": None,  # None: 300 s (Fig. 4.8), 500 s (Fig. 4.9)
    "eps_robust": 0.1,  # ε of Figs. 4.10/4.11
}

PRINTED_451 = (383.9, 41.2, 16.1, 0.2)


@dataclass
class ProblemResult:
    """Runs, figures and the numbers reported by a problem."""

    runs: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)


def _config(p: dict, mode: str, A0, n: int, T0: float) -> TeleopConfig:
    return TeleopConfig(
        TABLE41_REAL, TABLE41_REAL, TABLE41_NOMINAL, TABLE41_NOMINAL, eps=p["eps"], Ts=p["Ts"],
        T1=p["Td"], T2=p["Td"], L=p["L"], mode=mode, A0=tuple(np.asarray(A0, float)), n=n,
        T0=T0, model=p["model"],
    )


def _time_case(p: dict, name: str, res: ProblemResult) -> None:
    if name == "fig4.8":
        n = 3 if p["n"] is None else int(p["n"])
        T0 = 2.0 if p["T0"] is None else float(p["T0"])
        A0 = a0_polynomial("parabola", n=n, T0=T0, L=p["L"])
        horizon = 300.0 if p["horizon"] is None else p["horizon"]
        dist = lambda t: np.where(t > p["onset"], 0.5 * (t - p["onset"]) ** 2, 0.0)  # noqa: E731
        window = (horizon - 100.0, horizon)
    else:
        n = 5 if p["n"] is None else int(p["n"])
        T0 = 3.0 if p["T0"] is None else float(p["T0"])
        if p["a0"] == "printed":
            A0 = np.array(PRINTED_451)
        elif p["a0"] in ("diophantine", "interpolate"):
            A0 = a0_polynomial(p["a0"], n=n, T0=T0, L=p["L"], phi=sinusoid_phi([0.1, 0.25]))
        else:
            raise ValueError(f"a0 must be printed, diophantine or interpolate, got {p['a0']!r}")
        horizon = 500.0 if p["horizon"] is None else p["horizon"]
        on = p["onset"]
        dist = lambda t: np.where(  # noqa: E731
            t > on, np.sin(0.1 * (t - on)) + 0.5 * np.sin(0.25 * (t - on)), 0.0)
        window = (horizon - 100.0, horizon)
    t = np.arange(int(round(horizon / p["Ts"])) + 1) * p["Ts"]
    d = dist(t)
    runs = {}
    for mode in ("impact", "smith", "plain"):
        runs[mode] = simulate_teleop(_config(p, mode, A0, n, T0), np.ones_like(t), d)
    res.runs[name] = runs
    tag = name.replace(".", "_")
    res.figures[tag] = teleop_figure(runs["impact"], f"{name}: IMPACT, Td={p['Td']} s, "
                                     f"L={p['L']} s, eps={p['eps']}, n={n}, T0={T0}")
    res.figures[f"{tag}_compare"] = comparison_figure(
        {"IMPACT": runs["impact"], "Smith only": runs["smith"], "plain PERR": runs["plain"]},
        f"{name}: IMPACT vs Smith predictor vs plain PERR", unit="rad")
    summ = {"A0": list(map(float, A0)), "n": n, "T0": T0, "window": list(window),
            "disturbance_peak": float(np.max(np.abs(d)))}
    for mode, r in runs.items():
        e = r.slave_error()
        m = r.window(*window)
        summ[f"{mode}_slave_residual"] = float(np.max(np.abs(e[m]))) if np.all(
            np.isfinite(e)) else float("inf")
        summ[f"{mode}_master_residual"] = float(np.max(np.abs(r.master_error()[m])))
    res.summary[name] = summ


def _robustness(p: dict, res: ProblemResult) -> None:
    eps, Td, L = p["eps_robust"], p["Td"], p["L"]
    w = default_grid(1e-3, 1e3, 2000)
    la = additive_uncertainty(w, TABLE41_REAL, TABLE41_NOMINAL, eps, Td, L)
    summ = {}
    for fig, sweep in (("fig4_10", [(9, 1.0), (6, 1.0), (3, 1.0)]),
                       ("fig4_11", [(3, 10.0), (3, 5.0), (3, 1.0)])):
        betas = {}
        for n, T0 in sweep:
            A0 = a0_polynomial("parabola", n=n, T0=T0, L=L)
            betas[f"beta n={n}, T0={T0:g}"] = beta(w, eps, L, n, T0, A0)
            m = robustness_margin(w, TABLE41_REAL, TABLE41_NOMINAL, eps, Td, L, n, T0, A0)
            summ[f"{fig} n={n} T0={T0:g}"] = {"min_beta_over_la": m.ratio, "at_omega": m.omega,
                                              "sufficient_condition_holds": m.holds}
        res.figures[fig] = robustness_figure(w, la, betas, f"{fig}: eps={eps}, Td={Td}, L={L}")
    A0 = a0_polynomial("parabola", n=3, T0=1.0, L=L)
    wl = np.linspace(1e-5, 100.0, 100001)
    res.figures["nyquist_n3_T0_1"] = nyquist_figure(
        nyquist_loop(wl, TABLE41_REAL, TABLE41_NOMINAL, eps, Td, L, 3, 1.0, A0),
        "uncertainty loop, n=3, T0=1")
    res.summary["robustness"] = summ


def run(params: dict | None = None) -> ProblemResult:
    """Run the selected cases of ``teleop-delay`` with ``params`` over :data:`DEFAULTS`."""
    p = dict(DEFAULTS)
    p.update(params or {})
    unknown = set(p) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown parameters {sorted(unknown)}")
    cases = {"all": ("fig4.8", "fig4.9", "robustness")}.get(p["case"], (p["case"],))
    res = ProblemResult()
    for c in cases:
        if c in ("fig4.8", "fig4.9"):
            _time_case(p, c, res)
        elif c == "robustness":
            _robustness(p, res)
        else:
            raise ValueError(f"case must be fig4.8, fig4.9, robustness or all, got {c!r}")
    res.summary["params"] = p
    return res


def main(argv: list[str] | None = None) -> int:
    """``problems/teleop_delay.py --out DIR --set key=value ...``."""
    return problem_main(NAME, __doc__.splitlines()[0], DEFAULTS, run, argv)


def _cli_run(params: dict, *, h: float | None = None, t_final: float | None = None,
             solver: str = "prox", progress: bool = False):
    """``nsmb run teleop-delay``: the study as a trajectory (q = (q_m, q_s) of the first
    IMPACT run) that also writes the figures, ``summary.json`` and ``teleop_runs.npz``.
    ``--h``/``--t-final`` do not apply (use ``--set Ts=…``, ``--set horizon=…``)."""
    from nsmb.studies.teleop.trajectory import normalize, study_trajectory

    res = run(normalize(params, DEFAULTS))
    r = next(iter(res.runs.values()))["impact"] if res.runs else None
    tr = study_trajectory(res, r)
    if r is not None:  # which run q is, and its delays, for `nsmb replay` (nsmb/viz/teleop.py)
        from nsmb.studies.teleop.trajectory import replay_run_info

        tr.metadata["replay_run"] = replay_run_info(f"{next(iter(res.runs))}/impact", r,
                                                    "rotary")
    return tr


def _scene():
    from nsmb.studies.base import Scene

    return Scene(NAME, "IMPACT delay compensation, Sec. 4.4 (Figs. 4.8-4.11, Table 4.1)",
                 DEFAULTS, run=_cli_run, h=TABLE41_TS, t_final=300.0, options=())


SCENE = _scene()
