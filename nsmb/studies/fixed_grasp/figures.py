"""Figures of the ``fixed-grasp`` scene in the layout of thesis figs. 3.6 and 3.7."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from nsmb.studies.fixed_grasp.system import FixedGraspResult  # noqa: E402

T_CONTACT = 0.5
_XYZ = ("x", "y", "z")
_ANG = ("φ", "ϑ", "ψ")


def _vline(ax) -> None:
    ax.axvline(T_CONTACT, color="k", lw=1.2)
    ax.grid(alpha=0.3)


def fig_3_6(res: FixedGraspResult) -> Figure:
    """Fig. 3.6: commanded orientation and position (top two), motion errors (bottom two)."""
    from nsmb.studies.fixed_grasp.scene import errors

    e = errors(res)
    t = res.t
    fig, ax = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    for j in range(3):
        ax[0].plot(t, np.rad2deg(res.x_oc[:, 3 + j]), label=f"{_ANG[j]}_oc")
        ax[1].plot(t, res.x_oc[:, j], label=f"χ_oc,{_XYZ[j]}")
        ax[2].plot(t, e["dphi"][:, j], label=f"Δ{_ANG[j]}_oc,a")
        ax[3].plot(t, e["dchi"][:, j], label=f"Δχ_oc,a,{_XYZ[j]}")
    ax[0].set_ylabel("φ_oc [deg]")
    ax[1].set_ylabel("χ_oc [m]")
    ax[2].set_ylabel("Δφ_oc,a [rad]")
    ax[3].set_ylabel("Δχ_oc,a [m]")
    ax[3].set_xlabel("t [s]")
    for a in ax:
        _vline(a)
        a.legend(fontsize=7, loc="best")
    fig.suptitle("Object position and orientation (cf. thesis Fig. 3.6)")
    fig.tight_layout()
    return fig


def fig_3_7(res: FixedGraspResult, f_contact: float = 5.0) -> Figure:
    """Fig. 3.7: desired internal and external forces (top two), internal force/moment errors."""
    from nsmb.studies.fixed_grasp.scene import errors

    e = errors(res)
    t = res.t
    fig, ax = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    for j in range(3):
        ax[0].plot(t, res.h_Iid[:, j], label=f"f_I1d,{_XYZ[j]}")
        ax[0].plot(t, res.h_Iid[:, 6 + j], "--", label=f"f_I2d,{_XYZ[j]}")
        ax[2].plot(t, e["df_I"][:, j], label=f"Δf_I1,{_XYZ[j]}")
        ax[2].plot(t, e["df_I"][:, 3 + j], "--", label=f"Δf_I2,{_XYZ[j]}")
        ax[3].plot(t, e["dmu_I"][:, j], label=f"Δμ_I1,{_XYZ[j]}")
        ax[3].plot(t, e["dmu_I"][:, 3 + j], "--", label=f"Δμ_I2,{_XYZ[j]}")
    ax[1].plot(t, -res.h_ext_c[:, 2], label="commanded |h_ext,c,z| (3.120)")
    ax[1].plot(t, -res.h_ext[:, 2], label="actual |h_ext,z| (3.119)")
    ax[1].axhline(f_contact, color="gray", ls=":", lw=1)
    ax[0].set_ylabel("f_Id [N]")
    ax[1].set_ylabel("contact force [N]")
    ax[2].set_ylabel("Δf_I [N]")
    ax[3].set_ylabel("Δμ_I [N m]")
    ax[3].set_xlabel("t [s]")
    for a in ax:
        _vline(a)
        a.legend(fontsize=6, loc="best", ncol=2)
    fig.suptitle("Object internal and external forces (cf. thesis Fig. 3.7)")
    fig.tight_layout()
    return fig
