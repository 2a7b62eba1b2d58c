"""One scene, each contact model: the non-fixed grasp (thesis §3.4.2, S1) run with rigid
Signorini–Coulomb contacts, with Kelvin–Voigt compliant rows with Coulomb friction
(``contact=kelvin-voigt-coulomb``) and with the explicit Kelvin–Voigt force
(``contact=kelvin-voigt``, frictionless, so compared with the rigid grasp at μ = 0), over a
range of stiffnesses and two time steps.

Usage::

    python problems/compare_contact_models.py --out results/contact-models \
        [--set t_final=0.5 k=1e4,1e5,1e6,1e7 h=4e-5,4e-4]

For every (model, k, h): max and final deviation of ``q`` from the rigid run at the same h
and μ, max penetration, steps not solved, non-finite stop, µs/step. Writes
``contact_models.md``/``.csv``/``.json`` and ``fig_contact_models.png`` (deviation vs k).
The damping follows the grasp's rule ``b = 0.63 √k`` (≈ 0.7 of critical for the ≈ 0.2 kg
effective contact mass).
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

import numpy as np  # noqa: E402

from nsmb.studies.nonfixed_grasp.kinematics import contact_kinematics_batch  # noqa: E402
from nsmb.studies.nonfixed_grasp.scene import scenario_params, simulate_grasp  # noqa: E402

MODELS = (("kelvin-voigt-coulomb", 0.3), ("kelvin-voigt", 0.0))
COLUMNS = ("model", "mu", "k", "h", "max_dev", "final_dev", "max_penetration", "unsolved",
           "finite", "us_per_step")


def _run(h: float, t_final: float, **over):
    t0 = time.perf_counter()
    tr = simulate_grasp(scenario_params("S1", h=h, t_final=t_final, **over))
    return tr, time.perf_counter() - t0


def compare(ks: tuple[float, ...], hs: tuple[float, ...], t_final: float) -> list[dict]:
    """Rows of the comparison (see the module docstring)."""
    rows = []
    for h in hs:
        for model, mu in MODELS:
            rigid, _ = _run(h, t_final, mu=mu)
            for k in ks:
                tr, wall = _run(h, t_final, mu=mu, contact=model, k=k, b=0.63 * np.sqrt(k))
                n = min(len(tr.q), len(rigid.q))
                finite = bool(len(tr.q) == len(rigid.q) and np.all(np.isfinite(tr.q)))
                dev = np.abs(tr.q[:n] - rigid.q[:n])
                gaps = tr.gap if tr.gap.size else np.zeros(1)
                if model == "kelvin-voigt":  # explicit force: no rows, penetration from q
                    gaps = contact_kinematics_batch(scenario_params("S1"), tr.q[:n])[0]
                rows.append({
                    "model": model, "mu": mu, "k": k, "h": h,
                    "max_dev": float(np.nanmax(dev)) if finite else float("inf"),
                    "final_dev": float(np.max(dev[-1])) if finite else float("inf"),
                    "max_penetration": float(max(0.0, -np.nanmin(gaps))) if finite
                    else float("inf"),
                    "unsolved": int(np.sum(tr.status != 0)),
                    "finite": finite,
                    "us_per_step": 1e6 * wall / max(1, len(tr.t) - 1),
                })
    return rows


def table_markdown(rows: list[dict]) -> str:
    head = ("| model | μ | k (N/m) | h (s) | max dev. | final dev. | max pen. (m) | unsolved "
            "| finite | µs/step |")
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        lines.append(f"| {r['model']} | {r['mu']} | {r['k']:.0e} | {r['h']:.0e} | "
                     f"{r['max_dev']:.2e} | {r['final_dev']:.2e} | {r['max_penetration']:.2e} | "
                     f"{r['unsolved']} | {'yes' if r['finite'] else 'NO'} | "
                     f"{r['us_per_step']:.1f} |")
    return "\n".join(lines)


def write_outputs(rows: list[dict], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    (out / "contact_models.md").write_text(table_markdown(rows) + "\n")
    (out / "contact_models.json").write_text(json.dumps(rows, indent=1))
    with open(out / "contact_models.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    fig, ax = plt.subplots(figsize=(6, 4))
    for (model, mu) in MODELS:
        for h in sorted({r["h"] for r in rows}):
            sel = [r for r in rows if r["model"] == model and r["h"] == h and r["finite"]]
            if sel:
                ax.loglog([r["k"] for r in sel], [r["max_dev"] for r in sel], "o-",
                          label=f"{model} (μ = {mu}), h = {h:g} s")
    ax.set_xlabel("stiffness k (N/m)")
    ax.set_ylabel("max |q − q_rigid|")
    ax.set_title("non-fixed grasp S1: compliant vs rigid contact")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fig_contact_models.png", dpi=120)
    plt.close(fig)
    return [out / n for n in ("contact_models.md", "contact_models.csv", "contact_models.json",
                              "fig_contact_models.png")]


def main(argv: list[str] | None = None) -> int:
    """Run every case of the ``--set`` lists; write and print the results."""
    a = _cli.parser(__doc__, "results/contact-models").parse_args(argv)
    path, v = a.out, _cli.number_lists(a.set, {"t_final": "0.5", "k": "1e4,1e5,1e6,1e7",
                                        "h": "4e-5,4e-4"})
    out, t_final, ks, hs = Path(path), v["t_final"][0], v["k"], v["h"]
    rows = compare(ks, hs, t_final)
    write_outputs(rows, out)
    print(table_markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
