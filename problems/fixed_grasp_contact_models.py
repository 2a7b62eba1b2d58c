"""One scene, each environment contact model: the fixed grasp (thesis §3.4.1) pressing its
sphere on the plane of (3.119) modelled as

* ``kelvin-voigt`` — the thesis's explicit linear spring–damper force (frictionless; the damper
  may pull) — the scene's default and the reference of the deviation columns;
* ``kelvin-voigt`` with ``clamp_env`` — the same force, never pulling;
* ``kelvin-voigt-coulomb`` — the same ``s_env``, ``b_env`` as an implicit compliant row of the
  step problem (``max(0, s δ + b δ̇)`` at the step's end), μ = 0 and μ = 0.3;
* ``rigid`` — Signorini–Coulomb, ``e_N = 0``, μ = 0.3.

Usage::

    python problems/fixed_grasp_contact_models.py --out results/fixed-grasp-contact-models \
        [--set t_final=1.0 h=1e-4,4e-4 s_env=1e4,1e6]

For every (h, s_env, model): status, |h_ext,z| at the end (target 5 N), the time from which it
stays within 1 %, the post-contact internal-force transient max |Δf_I|, max penetration, max
friction force and max ‖Λ_T‖/(μΛ_N), the max deviation of the object position and of h_ext,z
from the explicit Kelvin–Voigt run at the same (h, s_env), unsolved steps, max natural-map
residual, mean prox sweeps, µs/step. Writes ``fixed_grasp_contact_models.md``/``.json``.
The controller's environment model (3.120) keeps ``s_env`` in every run.
"""

from __future__ import annotations

import json
from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

import numpy as np  # noqa: E402

from nsmb.studies.fixed_grasp.scene import simulate, summarize  # noqa: E402

#: (label, scene overrides)
MODELS = (
    ("kelvin-voigt (explicit)", {"contact": "kelvin-voigt"}),
    ("kelvin-voigt (explicit, clamped)", {"contact": "kelvin-voigt", "clamp_env": True}),
    ("kelvin-voigt-coulomb μ=0", {"contact": "kelvin-voigt-coulomb", "mu_env": 0.0}),
    ("kelvin-voigt-coulomb μ=0.3", {"contact": "kelvin-voigt-coulomb", "mu_env": 0.3}),
    ("rigid μ=0.3", {"contact": "rigid", "mu_env": 0.3}),
)


def _run(h: float, s_env: float, t_final: float, over: dict):
    # prox on every model (the table compares its sweeps and residuals across the models)
    res, p = simulate(h=h, s_env=s_env, t_final=t_final, record_every=max(1, round(1e-3 / h)),
                      **{"solver": "prox", **over})
    return res, summarize(res, f_contact=p["f_contact"], b_env=p["b_env"])


def compare(hs, s_envs, t_final: float) -> list[dict]:
    """Rows of the comparison (module docstring)."""
    rows = []
    for h in hs:
        for s_env in s_envs:
            ref = None
            for label, over in MODELS:
                res, s = _run(h, s_env, t_final, over)
                env, eng = s.get("environment", {}), s["engine"]
                row = {"model": label, "h": h, "s_env": s_env, "status": s["status"],
                       "end_h_ext_z": abs(s["end_h_ext_z"]),
                       "settled_1pct_t": s.get("contact_force_1pct_settled_t"),
                       "contact_max_df_I": s.get("contact_max_df_I"),
                       "max_penetration": env.get("max_penetration"),
                       "max_friction_force": env.get("max_friction_force"),
                       "max_friction_ratio": env.get("max_friction_ratio"),
                       "unsolved": eng["unconverged_steps"], "max_residual": eng["max_residual"],
                       "mean_sweeps": eng["mean_iterations"], "us_per_step": s["us_per_step"]}
                if ref is None:
                    ref = res
                n = min(len(ref.t), len(res.t))
                # no deviation from a reference that stopped (diverged) or from a cut-off run
                finite = (ref.status == "ok" and n == len(ref.t)
                          and bool(np.all(np.isfinite(res.chi_o))))
                row["dev_chi"] = float(np.abs(res.chi_o[:n] - ref.chi_o[:n]).max()) \
                    if finite else None
                row["dev_h_ext_z"] = float(np.abs(res.h_ext[:n, 2] - ref.h_ext[:n, 2]).max()) \
                    if finite else None
                rows.append(row)
                print(json.dumps(row, ensure_ascii=False), flush=True)
    return rows


def _f(v, fmt: str) -> str:
    return "—" if v is None else format(v, fmt)


def table_markdown(rows: list[dict]) -> str:
    head = ("| h (s) | s_env (N/m) | model | status | \\|h_ext,z\\| end (N) | within 1 % from (s) "
            "| max \\|Δf_I\\| after contact (N) | max pen. (m) | max friction (N) | "
            "max ‖Λ_T‖/μΛ_N | max \\|Δχ_o\\| vs explicit (m) | max \\|Δh_ext,z\\| vs explicit (N) "
            "| unsolved | max residual | sweeps | µs/step |")
    lines = [head, "|" + "---|" * 16]
    for r in rows:
        st = r["status"].split(" (")[0].replace("|", "\\|")  # "diverged at t=…"
        lines.append(
            f"| {r['h']:.0e} | {r['s_env']:.0e} | {r['model']} | {st} | "
            f"{r['end_h_ext_z']:.4f} | {_f(r['settled_1pct_t'], '.3f')} | "
            f"{_f(r['contact_max_df_I'], '.3g')} | {_f(r['max_penetration'], '.3e')} | "
            f"{_f(r['max_friction_force'], '.3g')} | {_f(r['max_friction_ratio'], '.2f')} | "
            f"{_f(r['dev_chi'], '.2e')} | {_f(r['dev_h_ext_z'], '.3g')} | {r['unsolved']} | "
            f"{r['max_residual']:.1e} | {r['mean_sweeps']:.0f} | {r['us_per_step']:.0f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run every case of the ``--set`` lists; write and print the results."""
    a = _cli.parser(__doc__, "results/fixed-grasp-contact-models").parse_args(argv)
    path, v = a.out, _cli.number_lists(a.set, {"t_final": "1.0", "h": "1e-4,4e-4",
                                        "s_env": "1e4,1e6"})
    out, t_final, hs, s_envs = Path(path), v["t_final"][0], v["h"], v["s_env"]
    rows = compare(hs, s_envs, t_final)
    out.mkdir(parents=True, exist_ok=True)
    (out / "fixed_grasp_contact_models.md").write_text(table_markdown(rows) + "\n")
    (out / "fixed_grasp_contact_models.json").write_text(json.dumps(rows, indent=1))
    print(table_markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
