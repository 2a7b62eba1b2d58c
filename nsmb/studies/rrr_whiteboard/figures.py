"""Thesis-style figures of the whiteboard run (after Figs. 2.11–2.17 of §2.8.2).

* ``whiteboard_joints.png`` — joint references (2.110) and errors during the joint-space
  phases (Fig. 2.11);
* ``whiteboard_torques.png`` — joint torques and the limits (Fig. 2.12);
* ``whiteboard_forces.png`` — filtered F/T force of the probe on the board, ``f_x, f_y, f_z``,
  with the raw (unfiltered) reading behind it and the normal set-point (tangential: Fig.
  2.13, normal: Fig. 2.14);
* ``whiteboard_tangential.png`` — ``p_x``, ``p_z`` against the half-circle reference and the
  errors (Fig. 2.15);
* ``whiteboard_normal_position.png`` — ``r_e,n = p_y + a4`` and the probe radius at which it
  touches (Fig. 2.16);
* ``whiteboard_circle.png`` — the drawn path in the ``(p_x, p_z)`` plane while touching,
  against the reference half circle (Fig. 2.17).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nsmb.studies.rrr_whiteboard import arm as _arm
from nsmb.studies.rrr_whiteboard.study import WhiteboardRun

__all__ = ["save_figures"]


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def save_figures(r: WhiteboardRun, out: str | Path) -> list[Path]:
    """Write the figures of a :class:`~nsmb.studies.rrr_whiteboard.study.WhiteboardRun`
    into ``out``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    lg, tl = r.log, r.config.timeline
    t = lg["t"][:, 0]
    paths = []
    events = (tl.t_hic, tl.t_force, tl.t_circle, tl.t_circle + tl.d_circle, tl.t_push,
              tl.t_back)

    def marks(ax) -> None:
        for te in events:
            ax.axvline(te, color="0.8", lw=0.6, zorder=0)

    fig, ax = plt.subplots(2, 3, figsize=(11, 5), sharex=True)
    joint = ~np.isnan(lg["q_d"][:, 0])
    for i in range(3):
        ax[0, i].plot(t, lg["q_d"][:, i], "--", label=r"$\theta_d$")
        ax[0, i].plot(t, lg["q"][:, i], lw=0.8, label=r"$\theta$")
        ax[0, i].set_ylabel(rf"$\theta_{i + 1}$ [rad]")
        e = np.where(joint, lg["q_d"][:, i] - lg["q"][:, i], np.nan)
        ax[1, i].plot(t, e, lw=0.8)
        ax[1, i].set_ylabel(rf"$e_{i + 1}$ [rad]")
        ax[1, i].set_xlabel("t [s]")
        marks(ax[0, i])
        marks(ax[1, i])
    ax[0, 0].legend(fontsize=8)
    fig.suptitle("Joint references (2.110) and errors (joint-space phases)")
    paths.append(_save(fig, out / "whiteboard_joints.png"))

    fig, ax = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    for i in range(3):
        ax[i].plot(t, lg["tau"][:, i], lw=0.7)
        lim = _arm.TORQUE_LIMITS[i]
        ax[i].axhline(lim, color="r", lw=0.6, ls=":")
        ax[i].axhline(-lim, color="r", lw=0.6, ls=":")
        ax[i].set_ylabel(rf"$\tau_{i + 1}$ [N m]")
        marks(ax[i])
    ax[-1].set_xlabel("t [s]")
    fig.suptitle("Joint torques (saturated at the motor limits)")
    paths.append(_save(fig, out / "whiteboard_torques.png"))

    fig, ax = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    for i, nm in enumerate("xyz"):
        ax[i].plot(t, lg["F_raw"][:, i], color="0.75", lw=0.5, label="raw")
        ax[i].plot(t, lg["F"][:, i], lw=0.8, label="50 Hz Butterworth")
        ax[i].set_ylabel(rf"$f_{nm}$ [N]")
        marks(ax[i])
        if i != 1:  # the raw impact spike would hide the filtered force
            lo, hi = np.nanmin(lg["F"][:, i]), np.nanmax(lg["F"][:, i])
            pad = 0.2 * max(hi - lo, 1.0)
            ax[i].set_ylim(lo - pad, hi + pad)
    ax[1].plot(t, lg["f_d"][:, 0], "k--", lw=0.7, label=r"$f_{d,n}$")
    ax[1].set_ylim(-20, 15)
    ax[0].legend(fontsize=8, ncol=2)
    ax[1].legend(fontsize=8)
    ax[-1].set_xlabel("t [s]")
    fig.suptitle("Force of the probe on the whiteboard (base frame)")
    paths.append(_save(fig, out / "whiteboard_forces.png"))

    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, lg["r_e"][:, 0], label=r"$r_{e,n} = p_y + a_4$")
    ax.plot(t, lg["r_d"][:, 0], "--", label=r"$r_{d,n}$ (used while $k_{d,n} > 0$)")
    ax.axhline(_arm.PROBE_RADIUS, color="k", lw=0.6, ls=":", label="contact")
    marks(ax)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("normal position [m]")
    ax.legend(fontsize=8)
    fig.suptitle("Normal position")
    paths.append(_save(fig, out / "whiteboard_normal_position.png"))

    fig, ax = plt.subplots(2, 2, figsize=(10, 5), sharex=True)
    for j, nm in enumerate("xz"):
        ax[0, j].plot(t, lg["r_d"][:, 1 + j], "--", label="reference")
        ax[0, j].plot(t, lg["r_e"][:, 1 + j], lw=0.8, label="probe")
        ax[0, j].set_ylabel(rf"$p_{nm}$ [m]")
        ax[1, j].plot(t, lg["r_d"][:, 1 + j] - lg["r_e"][:, 1 + j], lw=0.7)
        ax[1, j].set_ylabel(rf"$e_{nm}$ [m]")
        ax[1, j].set_xlabel("t [s]")
        win = (t >= tl.t_hic) & (t <= tl.t_back)
        for a, ys in ((ax[0, j], (lg["r_d"][win, 1 + j], lg["r_e"][win, 1 + j])),
                      (ax[1, j], (lg["r_d"][win, 1 + j] - lg["r_e"][win, 1 + j],))):
            a.set_xlim(tl.t_hic, tl.t_back)
            y = np.concatenate(ys)
            if y.size:
                lo, hi = float(np.nanmin(y)), float(np.nanmax(y))
                pad = 0.1 * max(hi - lo, 1e-4)
                a.set_ylim(lo - pad, hi + pad)
            marks(a)
    ax[0, 0].legend(fontsize=8)
    fig.suptitle("Tangential tracking (FT-HIC phases)")
    paths.append(_save(fig, out / "whiteboard_tangential.png"))

    fig, ax = plt.subplots(figsize=(5, 6))
    k_step = np.minimum(np.round(t / r.config.h).astype(int), r.res.steps - 1)
    touch = r.res.lambda_n[k_step, 0] > 0
    on = touch & (t >= tl.t_circle) & (t < tl.t_circle + tl.d_circle)
    ax.plot(lg["r_d"][on, 1], lg["r_d"][on, 2], "k--", lw=1.0, label="reference")
    ax.plot(lg["r_e"][on, 1], lg["r_e"][on, 2], lw=0.8, label="drawn (in contact)")
    ax.set_aspect("equal")
    ax.set_xlabel(r"$p_x$ [m]")
    ax.set_ylabel(r"$p_z$ [m]")
    ax.legend(fontsize=8)
    fig.suptitle("Drawn half circle")
    paths.append(_save(fig, out / "whiteboard_circle.png"))
    return paths
