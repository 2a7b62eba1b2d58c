"""Plot helpers: functions taking a :class:`~nsmb.trajectory.Trajectory`, returning a Figure.

Figures use matplotlib's object API on the Agg canvas (no display, no ``pyplot``: importing
it costs more than drawing a figure). Contact impulses are plotted per step (N·s), as the
thesis's Figs. 3.11/F.4 do. Long signals are drawn through :func:`thin`, which keeps per
pixel column the first, last, smallest and largest sample, so the drawn curve covers exactly
the same pixels as the full one (every spike and one-step event stays visible) while a
25 000-step run draws ~4 000 points per line.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

#: columns of :func:`thin`: more than the pixel width of any axis drawn at the figures' dpi
THIN_BINS = 1024
#: resolution of the PNG files
DPI = 110


def new_figure(figsize: tuple[float, float], rows: int = 1, cols: int = 1, *,
               sharex: bool = False, titled: bool = False):
    """A Figure on the Agg canvas and its ``rows × cols`` axes (squeezed like
    ``pyplot.subplots``), without importing ``pyplot``.

    The margins are fixed in inches (room for tick labels, axis labels, a suptitle and, with
    ``titled``, axes titles) instead of a layout engine, which would lay out every text twice
    and doubles the cost of a figure.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    w, h = figsize
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=True)
    gap_h = 0.45 + (0.3 if titled else 0.0) + (0.0 if sharex else 0.35)
    fig.subplots_adjust(left=0.95 / w, right=1.0 - 0.25 / w, bottom=0.6 / h,
                        top=1.0 - (0.75 if titled else 0.5) / h,
                        wspace=1.2 / (w / cols), hspace=gap_h / (h / rows))
    return fig, axes


def thin(x: Any, y: Any, bins: int = THIN_BINS) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` reduced to the first, last, minimum and maximum sample of each of ``bins``
    equal index ranges, in their original order.

    Drawn as a line, the result covers the same pixels as the full signal when ``bins`` is at
    least the axis width in pixels. Signals shorter than ``4 bins`` or with a non-finite
    value are returned unchanged (as arrays).
    """
    x, y = np.asarray(x), np.asarray(y)
    n = y.shape[0]
    if n <= 4 * bins or x.shape != y.shape or not np.all(np.isfinite(y)):
        return x, y
    per = -(-n // bins)
    rows = -(-n // per)
    pad = np.concatenate([y, np.full(rows * per - n, y[-1])]).reshape(rows, per)
    start = np.arange(rows) * per
    idx = np.concatenate([start, np.minimum(start + per - 1, n - 1),
                          start + pad.argmin(axis=1), start + pad.argmax(axis=1)])
    idx = np.unique(np.minimum(idx, n - 1))
    return x[idx], y[idx]


def line(ax, x: Any, y: Any, *args: Any, **kwargs: Any):
    """``ax.plot`` of :func:`thin` ``(x, y)``."""
    return ax.plot(*thin(x, y), *args, **kwargs)


def _fig(rows: int, title: str) -> tuple[Figure, list]:
    fig, axes = new_figure((7.0, 2.2 * rows + 0.6), rows, 1)
    fig.suptitle(title)
    return fig, list(np.atleast_1d(axes))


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
        line(a1, traj.t, traj.q[:, i], label=lab)
        line(a2, traj.t, traj.u[:, i], label=lab)
    for name, curve in (getattr(traj, "analytic", None) or {}).items():
        if name in names and names.index(name) in idx:
            line(a1, traj.t, curve, "k--", lw=1.0, label=f"{name} analytic")
    shown = [units[i] for i in idx]
    a1.set_ylabel(_unit_label("coordinate q", shown, rate=False))
    a2.set_ylabel(_unit_label("velocity u", shown, rate=True))
    a2.set_xlabel("t (s)")
    a1.legend(fontsize="small", ncol=min(len(idx), 4))
    return fig


def plot_contacts(traj, contacts=None) -> Figure:
    """Per contact: gap, normal/tangential velocities and impulses (Figs. 3.10–3.11 style).

    A vertex–edge row while its corner faces no edge (gap :data:`nsmb.model.INACTIVE_GAP`)
    is left out of the gap panel.
    """
    from nsmb.model import INACTIVE_GAP

    nc = traj.lambda_n.shape[1]
    cs = list(range(nc)) if contacts is None else list(contacts)
    fig, axes = _fig(3, "contacts")
    tm = 0.5 * (traj.t[:-1] + traj.t[1:])
    for c in cs:
        lab = traj.contact_labels[c] if traj.contact_labels else str(c)
        gap = np.asarray(traj.gap[:, c], dtype=float)
        line(axes[0], tm, np.where(gap >= INACTIVE_GAP, np.nan, gap), label=lab)
        line(axes[1], tm, traj.gamma_n[:, c], label=f"γN {lab}")
        line(axes[1], tm, traj.gamma_t[:, c], "--", label=f"γT {lab}")
        line(axes[2], tm, traj.lambda_n[:, c], label=f"ΛN {lab}")
        line(axes[2], tm, traj.lambda_t[:, c], "--", label=f"ΛT {lab}")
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
    line(a1, traj.t[:-1], traj.iterations, lw=0.8)
    a1.set_ylabel("iterations")
    res = np.where(traj.residual > 0, traj.residual, np.nan)
    a2.set_yscale("log")
    line(a2, traj.t[:-1], res, lw=0.8)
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
    line(ax, traj.t, T, label="kinetic")
    line(ax, traj.t, V, label="potential")
    line(ax, traj.t, T + V, label="total")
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
        fig.savefig(p, dpi=DPI)
        paths.append(p)
    return paths
