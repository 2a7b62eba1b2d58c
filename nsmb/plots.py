"""Plot helpers: functions taking a :class:`~nsmb.trajectory.Trajectory`, returning a Figure.

Figures use matplotlib's object API on the Agg canvas (no display needed). Contact impulses are
plotted per step (N·s), as the thesis's Figs. 3.11/F.4 do (spec §11 #11).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def _fig(rows: int, title: str) -> tuple[Figure, list]:
    fig = Figure(figsize=(7.0, 2.2 * rows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(rows, 1, i + 1) for i in range(rows)]
    fig.suptitle(title)
    return fig, axes


def _coordinate_axes(traj, n: int) -> tuple[list[str], list[str]]:
    """Names and units of the ``n`` coordinates: the model's, the metadata's
    (``coordinate_names``, ``coordinate_units``) or ``q[i]`` without a unit."""
    model = getattr(traj, "model", None)
    meta = getattr(traj, "metadata", {}) or {}
    names = getattr(model, "coordinate_names", None) or meta.get("coordinate_names")
    units = getattr(model, "coordinate_units", None) or meta.get("coordinate_units")
    if not names or len(names) != n:
        names = [f"q[{i}]" for i in range(n)]
    if not units or len(units) != n:
        units = [""] * n
    return list(names), list(units)


def _unit_label(quantity: str, units: list[str], rate: bool) -> str:
    """``"position (m, rad)"`` from the units plotted on one axis."""
    distinct = [u for u in dict.fromkeys(units) if u]
    if not distinct:
        return quantity
    return f"{quantity} ({', '.join(u + '/s' if rate else u for u in distinct)})"


def plot_coordinates(traj, indices=None, labels=None) -> Figure:
    """Generalized coordinates ``q_i(t)`` and velocities ``u_i(t)``, named and with units
    from the model (:attr:`nsmb.model.Model.coordinate_names`)."""
    n = traj.q.shape[1]
    idx = list(range(n)) if indices is None else list(indices)
    names, units = _coordinate_axes(traj, n)
    fig, (a1, a2) = _fig(2, traj.metadata.get("problem", "trajectory"))
    for j, i in enumerate(idx):
        lab = labels[j] if labels else f"{names[i]}" + (f" ({units[i]})" if units[i] else "")
        a1.plot(traj.t, traj.q[:, i], label=lab)
        a2.plot(traj.t, traj.u[:, i], label=lab)
    for name, curve in (getattr(traj, "analytic", None) or {}).items():
        if name in names and names.index(name) in idx:
            a1.plot(traj.t, curve, "k--", lw=1.0, label=f"{name} analytic")
    shown = [units[i] for i in idx]
    a1.set_ylabel(_unit_label("coordinate q", shown, rate=False))
    a2.set_ylabel(_unit_label("velocity u", shown, rate=True))
    a2.set_xlabel("t (s)")
    a1.legend(fontsize="small", ncol=min(len(idx), 4))
    return fig


def plot_contacts(traj, contacts=None) -> Figure:
    """Per contact: gap, normal/tangential velocities and impulses (Figs. 3.10–3.11 style)."""
    nc = traj.lambda_n.shape[1]
    cs = list(range(nc)) if contacts is None else list(contacts)
    fig, axes = _fig(3, "contacts")
    tm = 0.5 * (traj.t[:-1] + traj.t[1:])
    for c in cs:
        lab = traj.contact_labels[c] if traj.contact_labels else str(c)
        axes[0].plot(tm, traj.gap[:, c], label=lab)
        axes[1].plot(tm, traj.gamma_n[:, c], label=f"γN {lab}")
        axes[1].plot(tm, traj.gamma_t[:, c], "--", label=f"γT {lab}")
        axes[2].plot(tm, traj.lambda_n[:, c], label=f"ΛN {lab}")
        axes[2].plot(tm, traj.lambda_t[:, c], "--", label=f"ΛT {lab}")
    axes[0].set_ylabel("gap g_N (m)")
    axes[1].set_ylabel("velocity (m/s)")
    axes[2].set_ylabel("impulse (N s)")
    axes[2].set_xlabel("t (s)")
    for a in axes:
        if cs:
            a.legend(fontsize="x-small", ncol=2)
    return fig


def plot_solver(traj) -> Figure:
    """Per-step iterations and natural-map residual; unconverged steps marked in red."""
    fig, (a1, a2) = _fig(2, "per-step solver")
    k = np.arange(traj.n_steps)
    a1.plot(traj.t[:-1], traj.iterations, lw=0.8)
    a1.set_ylabel("iterations")
    res = np.where(traj.residual > 0, traj.residual, np.nan)
    a2.semilogy(traj.t[:-1], res, lw=0.8)
    bad = k[traj.status != 0]
    if bad.size:
        a2.plot(traj.t[bad], np.maximum(traj.residual[bad], 1e-300), "r.", label="flagged")
        a2.legend()
    a2.set_ylabel("residual")
    a2.set_xlabel("t (s)")
    return fig


def plot_energy(traj, model=None) -> Figure:
    """Kinetic, potential and total energy."""
    from nsmb.energy import kinetic_energy, potential_energy

    m = model or traj.model
    fig, (ax,) = _fig(1, "energy")
    T = kinetic_energy(m, traj.q, traj.u)
    V = potential_energy(m, traj.q)
    ax.plot(traj.t, T, label="kinetic")
    ax.plot(traj.t, V, label="potential")
    ax.plot(traj.t, T + V, label="total")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("J")
    ax.legend()
    return fig


def save_standard_figures(traj, out: str | Path) -> list[Path]:
    """Write coordinates/contacts/solver (and energy if the model is known) PNGs to ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figs = {"coordinates": plot_coordinates(traj)}
    if traj.residual is not None and traj.iterations is not None and traj.status is not None:
        figs["solver"] = plot_solver(traj)  # a scene without a per-step solver has no record
    if traj.lambda_n.shape[1]:
        figs["contacts"] = plot_contacts(traj)
    if traj.model is not None:
        figs["energy"] = plot_energy(traj)
    paths = []
    for name, fig in figs.items():
        p = out / f"{name}.png"
        fig.savefig(p, dpi=110)
        paths.append(p)
    return paths
