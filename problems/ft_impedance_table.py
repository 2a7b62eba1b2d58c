"""Thesis Table 2.1 and the robustness checks over a seed ensemble (thesis §2.7).

Runs study 2 (tracking, 50 % uncertainty) for both controllers over ``seeds`` perturbation
draws and writes, into ``OUT``:

* ``table_2_1.md`` / ``.csv`` — our Table 2.1 (seed 0 and the ensemble median) next to the
  thesis's, with the linear/FT ratios (median, min–max over seeds);
* ``max_force.md`` — the max force error row under the two readings of the linear
  baseline's force term ((2.47), the default, and (2.56) at α = 1), with where the peaks
  occur and the peak normal disturbance ``Ξ_n`` that sets them (the force error is
  ``G⁻¹(Ξ_n)`` of the force law);
* ``robustness.md`` — thesis §2.6 on seed 0: ``max ‖Ξ̃‖`` against the bound (2.90);
* ``study1_uncertain.md`` — study 1 (contact transition) summary over the same seeds;
* ``nominal.md`` — App. B.1 (exact model): settling times at h = 50 µs;
* thesis-style figures of seed 0 (``tracking-<controller>-*.png``, ``setpoint-*.png``).

Usage::

    python problems/ft_impedance_table.py --out results/table [--set seeds=10]

``docs/ft-impedance.md`` shows the table this writes.
"""

from __future__ import annotations

import json
from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

import numpy as np  # noqa: E402

from nsmb.studies.ft_impedance.report import (
    ROWS,
    THESIS_TABLE_2_1,
    _fmt,
    metrics,
    save_figures,
)
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, run  # noqa: E402

CTLS = ("linear", "finite-time")
# the linear baseline with 2 K_f e_f, (2.56) read at α = 1 (study 2 only)
DOUBLE = "linear-double"


def _ensemble(study: str, seeds: range) -> list[dict]:
    out = []
    ctls = CTLS + ((DOUBLE,) if study == "tracking" else ())
    for seed in seeds:
        row = {}
        for ctl in ctls:
            kw = dict(controller="linear", force_term="double") if ctl == DOUBLE else \
                dict(controller=ctl)
            r = run(FTImpedanceConfig(study=study, uncertainty=0.5, seed=seed, **kw))
            m = metrics(r)
            m["peak_force"] = -float(r.f_n.min())
            m["contact_onsets"] = int(np.count_nonzero((r.f_n[1:] < 0) & (r.f_n[:-1] >= 0)))
            m["friction_unconverged"] = r.friction_unconverged
            k = int(np.argmax(np.abs(r.f_d - r.f_n)))
            m["t_max_force"] = float(r.t[k])
            m["max_xi_n"] = float(np.abs(r.xi_vec[:, 0]).max())
            m["max_xi_tilde"] = float(np.linalg.norm(r.xi_tilde, axis=1).max())
            row[ctl] = m
        out.append(row)
        print(f"{study} seed {seed}: " + ", ".join(
            f"{k} {row['linear'][k] / row['finite-time'][k]:.3g}x"
            for k in ("max_quat", "max_pos", "max_force", "iae_force")), flush=True)
    return out


def table_2_1(ens: list[dict], out: Path) -> str:
    head = ["quantity", "ours lin (seed 0)", "ours FT (seed 0)", "ours lin (median)",
            "ours FT (median)", "thesis lin", "thesis FT", "ratio lin/FT ours: median [min, max]",
            "ratio thesis"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    csv = [",".join(["key", *head])]
    for key, label in ROWS:
        lin = np.array([e["linear"][key] for e in ens])
        ft = np.array([e["finite-time"][key] for e in ens])
        ratio = lin / ft
        th = THESIS_TABLE_2_1[key]
        cells = [label, _fmt(lin[0]), _fmt(ft[0]), _fmt(np.median(lin)), _fmt(np.median(ft)),
                 _fmt(th[0]), _fmt(th[1]),
                 f"{np.median(ratio):.3g} [{ratio.min():.3g}, {ratio.max():.3g}]",
                 f"{th[0] / th[1]:.3g}"]
        lines.append("| " + " | ".join(cells) + " |")
        csv.append(",".join([key, *(c.replace(",", ";") for c in cells)]))
    md = "\n".join(lines) + "\n"
    (out / "table_2_1.md").write_text(md)
    (out / "table_2_1.csv").write_text("\n".join(csv) + "\n")
    return md


def _phase(t: float) -> str:
    """Where ``t`` falls in the study-2 references: after the last reversal of the
    tangential reference (``t1 + kπ``, ``t1 = 1`` s) and the phase of ``f_d = −10(1 + ½ sin t)``."""
    if t <= 1.0:
        return f"{t:.2f} s (quintic)"
    k = int((t - 1.0) // np.pi)
    return f"{t:.2f} s (reversal {1 + k * np.pi:.2f} s + {t - 1 - k * np.pi:.2f} s; " \
           f"sin t = {np.sin(t):+.2f})"


def max_force_table(ens: list[dict], out: Path) -> str:
    """The max force error row under both readings of the linear force term ((2.47) and
    (2.56) at α = 1)."""
    from scipy.optimize import brentq

    ft = np.array([e["finite-time"]["max_force"] for e in ens])
    lines = ["| linear baseline force term | lin max force error: median [min, max] | "
             "FT: median [min, max] | ratio lin/FT: median [min, max] | FT smaller in | "
             "thesis |", "|---|---|---|---|---|---|"]
    for ctl, label in (("linear", "K_f e_f ((2.47) at α = 1, default)"),
                       (DOUBLE, "2 K_f e_f ((2.56) at α = 1)")):
        lin = np.array([e[ctl]["max_force"] for e in ens])
        r = lin / ft
        lines.append(
            f"| {label} | {_fmt(np.median(lin))} [{_fmt(lin.min())}, {_fmt(lin.max())}] | "
            f"{_fmt(np.median(ft))} [{_fmt(ft.min())}, {_fmt(ft.max())}] | "
            f"{np.median(r):.3g} [{r.min():.3g}, {r.max():.3g}] | "
            f"{int(np.count_nonzero(r > 1))}/{len(r)} seeds | 2.991 / 1.761 = 1.70 |")
    lines += ["", "Seed by seed: time of the maximum and the peak normal disturbance "
              "max abs(Ξ_n) [m/s²]; `pred` is the force law's inverse G⁻¹(max abs(Ξ_n)) "
              "(FT: e + e^0.4, linear: e or 2e).", "",
              "| seed | lin (K_f e_f): max, t, Ξ_n | FT: max, t, Ξ_n, pred | "
              "lin (2K_f e_f): max, t, Ξ_n |", "|---|---|---|---|"]
    for seed, e in enumerate(ens):
        lin, f, sg = e["linear"], e["finite-time"], e[DOUBLE]
        pred = brentq(lambda x, c=f["max_xi_n"]: x + x**0.4 - c, 0.0, 100.0)
        lines.append(
            f"| {seed} | {lin['max_force']:.3f} N at {_phase(lin['t_max_force'])}, "
            f"{lin['max_xi_n']:.2f} | {f['max_force']:.3f} N at {_phase(f['t_max_force'])}, "
            f"{f['max_xi_n']:.2f}, pred {pred:.3f} | {sg['max_force']:.3f} N at "
            f"{_phase(sg['t_max_force'])}, {sg['max_xi_n']:.2f} |")
    lines += ["", "The three force rows of Table 2.1 under each reading (ratio lin/FT, median "
              "[min, max] over seeds):", "",
              "| row | K_f e_f (default) | 2 K_f e_f | thesis |", "|---|---|---|---|"]
    for key, label in (("max_force", "Max force error"), ("iae_force", "IAE force error"),
                       ("ise_force", "ISE force error")):
        cells = []
        for ctl in ("linear", DOUBLE):
            r = np.array([e[ctl][key] / e["finite-time"][key] for e in ens])
            cells.append(f"{np.median(r):.3g} [{r.min():.3g}, {r.max():.3g}]")
        th = THESIS_TABLE_2_1[key]
        lines.append(f"| {label} | {cells[0]} | {cells[1]} | {th[0] / th[1]:.3g} |")
    th = brentq(lambda x: x + x**0.4 - 2.9914, 0.0, 100.0)
    th2 = brentq(lambda x: x + x**0.4 - 2 * 2.9914, 0.0, 100.0)
    lines += ["", f"Thesis check: with the same peak Ξ_n for both controllers, the thesis's "
              f"linear 2.9914 N gives FT G⁻¹(2.9914) = {th:.4f} N under K_f e_f (thesis FT: "
              f"1.7613 N) and G⁻¹(2 × 2.9914) = {th2:.3f} N under 2 K_f e_f."]
    md = "\n".join(lines) + "\n"
    (out / "max_force.md").write_text(md)
    return md


def robustness_table(out: Path) -> str:
    """Spec §5 on seed 0 of both studies: ``‖Ξ̃‖`` against the bound (2.90)."""
    from nsmb.studies.ft_impedance.robust import robustness
    from nsmb.studies.ft_impedance.study import build

    lines = ["| run | samples in scope (contact, unsaturated) | max ‖Ξ̃‖ in scope [m/s²] | "
             "min ϱ [m/s²] | max ‖Ξ̃‖/ϱ in scope | violations in scope / saturated | α_M | "
             "max ‖𝔗⁻¹‖ |", "|---|---|---|---|---|---|---|---|"]
    for study in ("tracking", "setpoint"):
        for unc in (0.0, 0.5):
            for ctl in CTLS:
                cfg = FTImpedanceConfig(study=study, controller=ctl, uncertainty=unc, seed=0)
                r = run(cfg)
                plant, _, ctrl, _ = build(cfg)
                rb = robustness(r, plant, ctrl.model.chain, ctrl, cfg.k_e,
                                stride=max(1, len(r.t) // 2000))
                s, b = rb["summary"], rb["bounds"]
                lines.append(
                    f"| {study}, {ctl}, uncertainty {unc:g} | {s['samples_in_scope']}/"
                    f"{s['samples']} | {_fmt(s['max_xi_tilde_in_scope'])} | "
                    f"{_fmt(s['min_varrho'])} | {_fmt(s['max_ratio_in_scope'])} | "
                    f"{s['violations_in_scope']} / {s['violations_saturated']} | "
                    f"{_fmt(b['alpha_M'])} | {_fmt(s['max_T_inv'])} |")
    md = "\n".join(lines) + "\n"
    (out / "robustness.md").write_text(md)
    return md


def study1_summary(ens: list[dict], out: Path) -> str:
    keys = [("peak_force", "peak contact force [N]"), ("contact_onsets", "contact onsets"),
            ("final_pos", "final tangential error [m]"), ("final_quat", "final abs(eta_d − eta_e)"),
            ("final_force", "final force error [N]"), ("iae_force", "IAE force error [N s]"),
            ("max_tau", "max ‖τ‖ [Nm]"), ("saturated_fraction", "fraction of steps saturated")]
    lines = ["| quantity | linear: median [min, max] | FT: median [min, max] |", "|---|---|---|"]
    for key, label in keys:
        cells = []
        for ctl in CTLS:
            v = np.array([e[ctl][key] for e in ens], dtype=float)
            cells.append(f"{_fmt(np.median(v))} [{_fmt(v.min())}, {_fmt(v.max())}]")
        lines.append(f"| {label} | {cells[0]} | {cells[1]} |")
    md = "\n".join(lines) + "\n"
    (out / "study1_uncertain.md").write_text(md)
    return md


def nominal(out: Path) -> str:
    lines = ["| quantity | linear | FT |", "|---|---|---|"]
    res = {c: run(FTImpedanceConfig(controller=c, h=5e-5, t_final=3.5, every=4)) for c in CTLS}

    def below(r, e, tol):
        e = np.abs(e) if e.ndim == 1 else np.abs(e).max(axis=1)
        above = np.flatnonzero(e >= tol)
        return "never" if above.size and above[-1] == e.size - 1 else f"{r.t[above[-1] + 1]:.3f}"

    rows = [("peak contact force [N]", lambda r: f"{r.f_n.min():.1f}"),
            ("max ‖Ξ‖ = ‖v̇ − u‖", lambda r: f"{np.nanmax(r.xi):.1e}"),
            ("t: abs(e_f) < 1e-6 N for good [s]", lambda r: below(r, r.f_d - r.f_n, 1e-6)),
            ("t: max abs(e_t) < 1e-9 m [s]", lambda r: below(r, r.r_d[:, 1:] - r.r_e[:, 1:], 1e-9)),
            ("t: max abs(ε_de) < 1e-9 [s]", lambda r: below(r, r.q_de[:, 1:], 1e-9)),
            ("min η_de", lambda r: f"{r.q_de[:, 0].min():.5f}"),
            ("final max abs(e_t) [m]",
             lambda r: f"{np.abs(r.r_d[-1, 1:] - r.r_e[-1, 1:]).max():.1e}")]
    for label, f in rows:
        lines.append(f"| {label} | {f(res['linear'])} | {f(res['finite-time'])} |")
    md = "\n".join(lines) + "\n"
    (out / "nominal.md").write_text(md)
    for c in CTLS:
        r = run(FTImpedanceConfig(controller=c))
        for p in save_figures(r, out, title=f"App. B.1 nominal, {c}"):
            p.rename(out / f"setpoint-nominal-{c}-{p.name}")
    return md


def main(argv: list[str] | None = None) -> int:
    """The ensemble, every table and the figures of seed 0."""
    a = _cli.parser(__doc__, "results/table").parse_args(argv)
    n = int(_cli.assignments(a.set, {"seeds": 10}).get("seeds", 10))
    if n < 1:
        raise SystemExit("seeds must be >= 1")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = range(n)
    ens = _ensemble("tracking", seeds)
    (out / "ensemble_tracking.json").write_text(json.dumps(ens, indent=1))
    print(table_2_1(ens, out))
    print(max_force_table(ens, out))
    print(robustness_table(out))
    print(study1_summary(_ensemble("setpoint", seeds), out))
    print(nominal(out))
    for study in ("tracking", "setpoint"):
        for c in CTLS:
            r = run(FTImpedanceConfig(study=study, controller=c, uncertainty=0.5, seed=0))
            for p in save_figures(r, out, title=f"{study}, {c}, 50 % uncertainty, seed 0"):
                p.rename(out / f"{study}-uncertain-{c}-{p.name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
