"""Thesis-style figures of the non-fixed grasp (Figs. 3.8–3.11 and F.1–F.5), PNG via Agg.

Every function takes a trajectory-like object exposing the engine's arrays (attributes or
mapping keys): ``t`` (n+1), ``q`` (n+1 × 7), and per step and contact ``lambda_n``,
``lambda_t``, ``gamma_n``, ``gamma_t`` (n × 2). Per-step quantities are drawn at the
step midpoints ``t_M``. Impulses are the per-step totals Λ (N·s) the thesis plots
(thesis Figs. 3.11, F.4), with the friction bounds ±μΛ_N drawn so rolling (|Λ_T| < μΛ_N)
and sliding (|Λ_T| = μΛ_N) can be read off. Figures are built with :func:`nsmb.plots.new_figure`
and their lines drawn through :func:`nsmb.plots.thin` (same pixels, fewer points).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from nsmb.figpool import FigureJob, save_figures
from nsmb.plots import DPI, line, new_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

#: the joint reference of the figures: ``reference(t)`` → (len t, 4) rad
Reference = Callable[[NDArray[np.float64]], NDArray[np.float64]]

_JOINT_LABELS = (r"$\theta_{11}$", r"$\theta_{12}$", r"$\theta_{31}$", r"$\theta_{32}$")
_JOINTS = (0, 1, 5, 6)


def _get(traj: object, name: str) -> NDArray[np.float64]:
    if isinstance(traj, dict):
        return np.asarray(traj[name])
    try:
        return np.asarray(traj[name])  # npz files and mappings
    except (TypeError, KeyError, IndexError):
        return np.asarray(getattr(traj, name))


def _midpoints(t: NDArray[np.float64]) -> NDArray[np.float64]:
    return 0.5 * (t[:-1] + t[1:])


def joints_figure(traj: object, reference: Reference | NDArray[np.float64]) -> Figure:
    """Reference and actual joint angles (Figs. 3.8, F.1); ``reference(t)`` → (len t, 4), or
    that array itself."""
    t, q = _get(traj, "t"), _get(traj, "q")
    qref = np.asarray(reference(t) if callable(reference) else reference)
    fig, axes = new_figure((9, 5.5), 2, 2, sharex=True)
    for a, (ax, j, lab) in enumerate(zip(axes.flat, _JOINTS, _JOINT_LABELS, strict=True)):
        line(ax, t, q[:, j], label="actual")
        line(ax, t, qref[:, a], "--", label="reference")
        ax.set_ylabel(lab + " (rad)")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    fig.suptitle("Reference and actual robot motions")
    return fig


def object_figure(traj: object) -> Figure:
    """Object position and orientation x, y, φ (Figs. 3.9, F.2)."""
    t, q = _get(traj, "t"), _get(traj, "q")
    fig, axes = new_figure((7, 6.5), 3, 1, sharex=True)
    for ax, j, lab in zip(axes, (2, 3, 4), ("x (m)", "y (m)", r"$\phi$ (rad)"), strict=True):
        line(ax, t, q[:, j])
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("Object position and orientation")
    return fig


def velocities_figure(traj: object, window: tuple[float, float] | None = None) -> Figure:
    """Normal and tangential contact velocities γ_N, γ_T (Figs. 3.10, F.3; zoomed F.5)."""
    t = _midpoints(_get(traj, "t"))
    gN, gT = _get(traj, "gamma_n"), _get(traj, "gamma_t")
    sel = slice(None)
    if window is not None:
        sel = (t >= window[0]) & (t <= window[1])
    fig, axes = new_figure((9, 5.5), 2, 2, sharex=True, titled=True)
    for k in (0, 1):
        line(axes[0, k], t[sel], gN[sel, k], lw=0.8)
        axes[0, k].set_ylabel(rf"$\gamma_{{N_{k + 1}}}$ (m/s)")
        line(axes[1, k], t[sel], gT[sel, k], lw=0.8, color="C1")
        axes[1, k].set_ylabel(rf"$\gamma_{{T_{k + 1}}}$ (m/s)")
        axes[1, k].set_xlabel("t (s)")
        axes[0, k].set_title(f"contact {k + 1}")
        for ax in axes[:, k]:
            ax.grid(alpha=0.3)
    title = "Normal and tangential contact velocities"
    fig.suptitle(title + (" (zoomed)" if window is not None else ""))
    return fig


def impulses_figure(traj: object, mu: float) -> Figure:
    """Normal and tangential contact impulses Λ_N, Λ_T with ±μΛ_N (Figs. 3.11, F.4)."""
    t = _midpoints(_get(traj, "t"))
    LN, LT = _get(traj, "lambda_n"), _get(traj, "lambda_t")
    fig, axes = new_figure((9, 5.5), 2, 2, sharex=True, titled=True)
    for k in (0, 1):
        line(axes[0, k], t, LN[:, k], lw=0.8)
        axes[0, k].set_ylabel(rf"$\Lambda_{{N_{k + 1}}}$ (N s)")
        axes[0, k].set_title(f"contact {k + 1}")
        line(axes[1, k], t, LT[:, k], lw=0.8, color="C1", label=r"$\Lambda_T$")
        line(axes[1, k], t, mu * LN[:, k], "k--", lw=0.6, label=r"$\pm\mu\Lambda_N$")
        line(axes[1, k], t, -mu * LN[:, k], "k--", lw=0.6)
        axes[1, k].set_ylabel(rf"$\Lambda_{{T_{k + 1}}}$ (N s)")
        axes[1, k].set_xlabel("t (s)")
        for ax in axes[:, k]:
            ax.grid(alpha=0.3)
    axes[1, 0].legend(loc="best", fontsize=8)
    fig.suptitle("Normal and tangential contact impulses")
    return fig


def bounce_window(traj: object, margin: float = 0.01) -> tuple[float, float] | None:
    """Time window from the first closing to the last opening of any contact, or None.

    Openings/closings are read from ``lambda_n`` switching between zero and positive.
    """
    t = _midpoints(_get(traj, "t"))
    LN = _get(traj, "lambda_n")
    active = LN > 0.0
    switches = np.flatnonzero(np.any(active[1:] != active[:-1], axis=1))
    if switches.size == 0:
        return None
    first = t[switches[0]]
    last_open = [s for s in switches if np.any(active[s] & ~active[s + 1])]
    last = t[last_open[-1] + 1] if last_open else t[switches[-1]]
    return (max(t[0], first - margin), min(t[-1], last + margin))


#: the arrays the figures read (what a worker process receives)
FIGURE_ARRAYS = ("t", "q", "gamma_n", "gamma_t", "lambda_n", "lambda_t")


def grasp_figure_jobs(traj: object, reference: Reference, mu: float, out_dir: str | Path,
                      zoom: bool = False) -> list[FigureJob]:
    """The scene's figures as :class:`nsmb.figpool.FigureJob` (``joints.png``, ``object.png``,
    ``contact_velocities.png``, ``contact_impulses.png`` and, with ``zoom=True`` and a bounce
    in the run, ``contact_velocities_zoom.png`` of Fig. F.5), drawing from the arrays
    :data:`FIGURE_ARRAYS` of ``traj`` and the joint reference ``reference(t)`` tabulated here
    (so a worker process needs numpy and matplotlib only)."""
    out = Path(out_dir)
    view = {name: _get(traj, name) for name in FIGURE_ARRAYS}
    qref = np.asarray(reference(view["t"]), dtype=float)
    jobs = [
        FigureJob(out / "joints.png", joints_figure, (view, qref), dpi=DPI, weight=4),
        FigureJob(out / "object.png", object_figure, (view,), dpi=DPI, weight=3),
        FigureJob(out / "contact_velocities.png", velocities_figure, (view,), dpi=DPI,
                  weight=4),
        FigureJob(out / "contact_impulses.png", impulses_figure, (view, mu), dpi=DPI,
                  weight=4),
    ]
    if zoom:
        window = bounce_window(view)
        if window is not None:
            jobs.append(FigureJob(out / "contact_velocities_zoom.png", velocities_figure,
                                  (view, window), dpi=DPI, weight=4))
    return jobs


def save_grasp_figures(traj: object, reference: Reference, mu: float, out_dir: str | Path,
                       zoom: bool = False) -> list[Path]:
    """Write the scene's figures (:func:`grasp_figure_jobs`) as PNG into ``out_dir``; returns
    the paths. Inside :func:`nsmb.figpool.started` they are drawn by its worker processes."""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    return save_figures(grasp_figure_jobs(traj, reference, mu, out_dir, zoom))
