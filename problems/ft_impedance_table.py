"""Table 2.1 and the U checks over a seed ensemble (thesis §2.7, spec §9 U).

Runs study 2 (tracking, 50 % uncertainty) for both controllers over ``--seeds`` perturbation
draws and writes, into ``--out``:

* ``table_2_1.md`` / ``.csv`` — our Table 2.1 (seed 0 and the ensemble median) next to the
  thesis's, with the linear/FT ratios (median, min–max over seeds);
* ``study1_uncertain.md`` — study 1 (contact transition) summary over the same seeds;
* ``nominal.md`` — App. B.1 (exact model): settling times in the accurate mode;
* thesis-style figures of seed 0 (``tracking-<controller>-*.png``, ``setpoint-*.png``).

    python problems/ft_impedance_table.py --out runs/table --seeds 10
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nsmb.scenes.ft_impedance import FTImpedanceConfig, run  # noqa: E402
from nsmb.scenes.ft_impedance_report import (  # noqa: E402
    ROWS,
    THESIS_TABLE_2_1,
    _fmt,
    metrics,
    save_figures,
)

CTLS = ("linear", "finite-time")


def _ensemble(study: str, seeds: range) -> list[dict]:
    out = []
    for seed in seeds:
        row = {}
        for ctl in CTLS:
            r = run(FTImpedanceConfig(study=study, controller=ctl, uncertainty=0.5, seed=seed))
            m = metrics(r)
            m["peak_force"] = -float(r.f_n.min())
            m["contact_onsets"] = int(np.count_nonzero((r.f_n[1:] < 0) & (r.f_n[:-1] >= 0)))
            m["friction_unconverged"] = r.friction_unconverged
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
    res = {c: run(FTImpedanceConfig(controller=c, scheme="rk4", h=5e-5, t_final=3.5, every=4))
           for c in CTLS}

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
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = range(args.seeds)
    print(table_2_1(_ensemble("tracking", seeds), out))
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
