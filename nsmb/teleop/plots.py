"""Thesis-style figures for the teleoperation studies (Agg backend, no display needed).

Layout of Figs. 4.8, 4.9, 4.13, 4.20–4.25: 2×2 panels — upper left q_ref (dashed)
and q_m (solid), upper right the master error; lower left q_ref(t − T_d) (dashed), q_s (solid)
and, where present, 0.01·d (dash-dot); lower right the slave error.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure


def _dec(n: int, max_points: int = 20000) -> slice:
    """Plot every k-th sample so a figure has at most ``max_points`` per line."""
    return slice(None, None, max(1, n // max_points))


def new_figure(rows: int, cols: int, size: tuple[float, float]) -> Figure:
    """A Figure not attached to pyplot (thread-safe, Agg canvas on save)."""
    fig = Figure(figsize=size, layout="constrained")
    fig.subplots(rows, cols)
    return fig


def teleop_figure(res, title: str = "", d_scale: float = 0.01, unit: str = "rad") -> Figure:
    """2×2 thesis-style figure from a :class:`nsmb.teleop.simulate.TeleopResult`."""
    fig = new_figure(2, 2, (9.0, 6.0))
    (a, b), (c, e) = fig.axes[0:2], fig.axes[2:4]
    k = _dec(len(res.t))
    t = res.t[k]
    a.plot(t, res.qref[k], "k--", lw=1.0, label=r"$q_{ref}$")
    a.plot(t, res.qm[k], "b-", lw=1.0, label=r"$q_m$")
    a.set_ylabel(f"master [{unit}]")
    a.legend(loc="best", fontsize=8)
    b.plot(t, (res.qref - res.qm)[k], "b-", lw=1.0)
    b.set_ylabel(r"$q_{ref}-q_m$" + f" [{unit}]")
    c.plot(t, res.qref_delayed[k], "k--", lw=1.0, label=r"$q_{ref}(t-T_1)$")
    c.plot(t, res.qs[k], "r-", lw=1.0, label=r"$q_s$")
    if np.any(res.d != 0.0):
        c.plot(t, d_scale * res.d[k], "g-.", lw=1.0, label=f"{d_scale:g}" + r"$\,d$")
    if np.any(res.dhat != 0.0):
        c.plot(t, d_scale * res.dhat[k], "m:", lw=1.2, label=f"{d_scale:g}" + r"$\,\hat d$")
    c.set_ylabel(f"slave [{unit}]")
    c.legend(loc="best", fontsize=8)
    e.plot(t, (res.qref_delayed - res.qs)[k], "r-", lw=1.0)
    e.set_ylabel(r"$q_{ref}(t-T_1)-q_s$" + f" [{unit}]")
    for ax in fig.axes:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    return fig


def comparison_figure(results: dict, title: str = "", unit: str = "m") -> Figure:
    """Fig. 4.17 layout: several runs (label → result) overlaid in the 2×2 panels."""
    fig = new_figure(2, 2, (9.0, 6.0))
    (a, b), (c, e) = fig.axes[0:2], fig.axes[2:4]
    styles = ["--", "-", "-.", ":"]
    first = next(iter(results.values()))
    k = _dec(len(first.t))
    a.plot(first.t[k], first.qref[k], "k:", lw=0.8, label=r"$q_{ref}$")
    c.plot(first.t[k], first.qref_delayed[k], "k:", lw=0.8, label=r"$q_{ref}(t-T_1)$")
    for st, (label, r) in zip(styles, results.items(), strict=False):
        k = _dec(len(r.t))
        a.plot(r.t[k], r.qm[k], st, lw=1.0, label=label)
        b.plot(r.t[k], (r.qref - r.qm)[k], st, lw=1.0, label=label)
        c.plot(r.t[k], r.qs[k], st, lw=1.0, label=label)
        e.plot(r.t[k], (r.qref_delayed - r.qs)[k], st, lw=1.0, label=label)
    a.set_ylabel(f"master [{unit}]")
    b.set_ylabel(f"master error [{unit}]")
    c.set_ylabel(f"slave [{unit}]")
    e.set_ylabel(f"slave error [{unit}]")
    for ax in fig.axes:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    fig.suptitle(title)
    return fig


def control_figure(results: dict, title: str = "") -> Figure:
    """Fig. 4.18 layout: master (top) and slave (bottom) control inputs."""
    fig = new_figure(2, 1, (8.0, 5.0))
    for st, (label, r) in zip(["--", "-", "-.", ":"], results.items(), strict=False):
        k = _dec(len(r.t))
        fig.axes[0].plot(r.t[k], r.tau_m[k], st, lw=1.0, label=label)
        fig.axes[1].plot(r.t[k], r.tau_s[k], st, lw=1.0, label=label)
    fig.axes[0].set_ylabel(r"$\tau_m$")
    fig.axes[1].set_ylabel(r"$\tau_s$")
    for ax in fig.axes:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    return fig


def contact_figure(runs: dict, wall: float, title: str = "") -> Figure:
    """Teleoperation in contact: positions, contact force and estimate d̂ per run.

    ``runs`` maps a label to the per-sample log of
    :class:`nsmb.teleop.arm.TeleopArmController` (``t, qref, qm, qs, v, dhat, f_e``).
    """
    fig = new_figure(3, 1, (8.0, 8.0))
    a, b, c = fig.axes
    styles = ["-", "--", "-.", ":"]
    first = next(iter(runs.values()))
    a.plot(first["t"], first["qref"], "k:", lw=0.8, label=r"$q_{ref}$")
    a.axhline(wall, color="0.5", lw=2.0, alpha=0.5, label="wall")
    for st, (label, r) in zip(styles, runs.items(), strict=False):
        k = _dec(len(r["t"]))
        a.plot(r["t"][k], r["qs"][k], st, lw=1.0, label=f"$q_s$ {label}")
        a.plot(r["t"][k], r["v"][k], st, lw=0.6, alpha=0.6, label=f"$v$ {label}")
        b.plot(r["t"][k], r["f_e"][k], st, lw=1.0, label=label)
        c.plot(r["t"][k], r["dhat"][k], st, lw=1.0, label=label)
    a.set_ylabel("position [m]")
    # rigid impacts show as impulse/h spikes; scale the axis to the sustained forces
    allf = np.concatenate([np.asarray(r["f_e"]) for r in runs.values()])
    if allf.size and np.percentile(allf, 99.5) > 0:
        b.set_ylim(-0.05 * np.percentile(allf, 99.5), 1.6 * np.percentile(allf, 99.5))
    b.set_ylabel(r"contact force $f_e$ [N] (impact spikes clipped)")
    c.set_ylabel(r"estimate $\hat d$ [m]")
    for ax in fig.axes:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(title)
    return fig
