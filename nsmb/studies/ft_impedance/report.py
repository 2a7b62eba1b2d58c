"""Table 2.1 metrics and thesis-style figures for the FT-HIC scenes (Sec. 2.7)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from nsmb.studies.ft_impedance.result import ArmRun

__all__ = ["metrics", "write_metrics", "save_figures", "THESIS_TABLE_2_1", "ROWS"]

#: Table 2.1 of the thesis (study 2, with uncertainty): (linear, finite-time).
THESIS_TABLE_2_1 = {
    "max_quat": (0.1462, 0.0077),
    "iae_quat": (1.2411, 0.0586),
    "ise_quat": (0.1255, 2.9197e-4),
    "max_pos": (0.0727, 0.0010),
    "iae_pos": (0.7994, 0.0108),
    "ise_pos": (0.0489, 8.4690e-6),
    "max_force": (2.9914, 1.7613),
    "iae_force": (20.3435, 10.4002),
    "ise_force": (37.9485, 11.4069),
    "max_tau": (48.8722, 51.3070),
    "rms_tau": (38.3976, 41.3312),
}

#: (key, label) in the layout of Table 2.1.
ROWS = [
    ("max_quat", "Max quaternion difference abs(eta_d − eta_e)"),
    ("iae_quat", "IAE quaternion difference"),
    ("ise_quat", "ISE quaternion difference"),
    ("max_pos", "Max position error [m]"),
    ("iae_pos", "IAE position error [m s]"),
    ("ise_pos", "ISE position error [m^2 s]"),
    ("max_force", "Max force error [N]"),
    ("iae_force", "IAE force error [N s]"),
    ("ise_force", "ISE force error [N^2 s]"),
    ("max_tau", "Max ‖τ‖ [Nm]"),
    ("rms_tau", "RMS ‖τ‖ [Nm]"),
]


def _trapz(y: np.ndarray, t: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def metrics(res: ArmRun, t_from: float = 0.0) -> dict[str, float]:
    """Table 2.1 quantities of a run (from ``t_from`` on).

    Errors: quaternion difference ``η_d − η_e`` (``q_e`` on its continuous sign branch),
    tangential position error ``‖r_d,t − r_e,t‖``, normal force error ``|f_d,n − f_r,n|``;
    ``IAE = ∫|e| dt``, ``ISE = ∫ e² dt`` (trapezoid); max and RMS of ``‖τ‖`` (applied).
    Extra keys: ``iae_*_per_T``, ``max_eps`` (``max ‖ε_de‖``), ``final_*`` (last sample),
    ``saturated_fraction``, ``guard_count``.
    """
    k = np.searchsorted(res.t, t_from)
    t = res.t[k:]
    eq = np.abs(res.q_d[k:, 0] - res.q_e[k:, 0])
    ep = np.linalg.norm(res.r_d[k:, 1:] - res.r_e[k:, 1:], axis=1)
    ef = np.abs(res.f_d[k:] - res.f_n[k:])
    nt = np.linalg.norm(res.tau[k:], axis=1)
    T = float(t[-1] - t[0])
    out = {}
    for name, e in (("quat", eq), ("pos", ep), ("force", ef)):
        out[f"max_{name}"] = float(e.max())
        out[f"iae_{name}"] = _trapz(e, t)
        out[f"ise_{name}"] = _trapz(e**2, t)
        out[f"iae_{name}_per_T"] = out[f"iae_{name}"] / T
        out[f"final_{name}"] = float(e[-1])
    out["max_tau"] = float(nt.max())
    out["rms_tau"] = float(np.sqrt(np.mean(nt**2)))
    out["max_eps"] = float(np.linalg.norm(res.q_de[k:, 1:], axis=1).max())
    out["saturated_fraction"] = float(res.saturated[k:].mean())
    out["guard_count"] = float(res.guard_count)
    return out


def _fmt(x: float) -> str:
    return f"{x:.4g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.4e}"


def write_metrics(table: dict[str, dict[str, float]], stem: Path, *,
                  thesis: bool = False) -> tuple[Path, Path]:
    """Write ``stem.csv`` and ``stem.md``: one column per run (e.g. ``linear``, ``finite-time``).

    With ``thesis=True`` the thesis's Table 2.1 columns are added next to ours.
    """
    stem = Path(stem)
    cols = list(table)
    header = ["quantity", *cols]
    if thesis:
        header += ["thesis linear", "thesis finite-time"]
    rows = []
    for key, label in ROWS:
        row = [label, *(_fmt(table[c][key]) for c in cols)]
        if thesis:
            row += [_fmt(v) for v in THESIS_TABLE_2_1[key]]
        rows.append(row)
    csv_path = stem.with_suffix(".csv")
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["key", *header])
        for (key, _), row in zip(ROWS, rows, strict=True):
            w.writerow([key, *row])
    md = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    md += ["| " + " | ".join(r) + " |" for r in rows]
    md_path = stem.with_suffix(".md")
    md_path.write_text("\n".join(md) + "\n")
    return csv_path, md_path


def save_figures(res: ArmRun, out: Path, title: str = "") -> list[Path]:
    """Thesis-style figures (Figs 2.2–2.9, B.1–B.4): quaternion error, tangential position
    vs reference, normal force vs reference, joint torques. Returns the PNG paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    t = res.t
    paths = []

    fig, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    labels = ["$\\eta_{de}$", "$\\epsilon_{de,1}$", "$\\epsilon_{de,2}$", "$\\epsilon_{de,3}$"]
    for i in range(4):
        ax[0].plot(t, res.q_de[:, i], label=labels[i])
    ax[0].set_ylabel("$q_{de}$ (base frame)")
    ax[0].legend(ncol=4, fontsize=8)
    ax[1].semilogy(t, np.maximum(np.linalg.norm(res.q_de[:, 1:], axis=1), 1e-18))
    ax[1].set_ylabel("$\\|\\epsilon_{de}\\|$")
    ax[1].set_xlabel("t [s]")
    fig.suptitle(f"Orientation error — {title}")
    paths.append(_save(fig, out / "quaternion_error.png"))

    fig, ax = plt.subplots(2, 2, figsize=(9, 5), sharex=True)
    for j, name in enumerate(("x", "z")):
        ax[0, j].plot(t, res.r_d[:, 1 + j], "--", label="$r_{d,t}$")
        ax[0, j].plot(t, res.r_e[:, 1 + j], label="$r_{e,t}$")
        ax[0, j].set_ylabel(f"$p_{name}$ [m]")
        ax[0, j].legend(fontsize=8)
        ax[1, j].plot(t, res.r_d[:, 1 + j] - res.r_e[:, 1 + j])
        ax[1, j].set_ylabel(f"$e_{name}$ [m]")
        ax[1, j].set_xlabel("t [s]")
    fig.suptitle(f"Tangential position — {title}")
    paths.append(_save(fig, out / "tangential_position.png"))

    fig, ax = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax[0].plot(t, res.f_d, "--", label="$f_{d,n}$")
    ax[0].plot(t, res.f_n, label="$f_{r,n}$")
    ax[0].set_ylabel("normal force [N]")
    ax[0].legend(fontsize=8)
    ax[1].plot(t, res.f_d - res.f_n)
    ax[1].set_ylabel("$f_{d,n} - f_{r,n}$ [N]")
    ax[1].set_xlabel("t [s]")
    fig.suptitle(f"Normal force — {title}")
    paths.append(_save(fig, out / "normal_force.png"))

    fig, ax = plt.subplots(3, 2, figsize=(9, 7), sharex=True)
    lim = res.meta.get("tau_max")
    for i in range(res.tau.shape[1]):
        a = ax[i // 2, i % 2]
        a.plot(t, res.tau[:, i], lw=0.8)
        if lim is not None:
            a.axhline(lim[i], color="k", ls=":", lw=0.6)
            a.axhline(-lim[i], color="k", ls=":", lw=0.6)
        a.set_ylabel(f"$\\tau_{i + 1}$ [Nm]")
    for a in ax[-1]:
        a.set_xlabel("t [s]")
    fig.suptitle(f"Joint torques — {title}")
    paths.append(_save(fig, out / "joint_torques.png"))
    return paths


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
