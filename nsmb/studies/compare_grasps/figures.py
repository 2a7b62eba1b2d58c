"""The ``compare-grasps`` figure: one amplitude in time, and the sweep."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


def compare_figure(results, shown: int) -> Figure:
    """(a) object pose, fixed vs contact; (b) fingertip normal forces; (c) trajectory
    difference vs step amplitude; (d) slip distance vs step amplitude."""
    from nsmb.studies.compare_grasps.scene import DC_TOL, DPHI_TOL, SLIP_TOL, grasp_forces
    from nsmb.studies.nonfixed_grasp.params import s1_params

    r = results[shown]
    fig, ax = plt.subplots(2, 2, figsize=(11, 7.5))
    a = ax[0, 0]
    for j, lab in ((2, "x_o"), (3, "y_o + 0.45")):
        off = 0.45 if j == 3 else 0.0
        a.plot(r.fixed.t, r.fixed.q[:, j] + off, label=f"{lab} fixed")
        a.plot(r.contact.t, r.contact.q[:, j] + off, "--", label=f"{lab} contact")
    a.set_ylabel("object centre [m]")
    a2 = a.twinx()
    a2.plot(r.fixed.t, r.fixed.q[:, 4], "k-", lw=0.8, label="φ_o fixed")
    a2.plot(r.contact.t, r.contact.q[:, 4], "k--", lw=0.8, label="φ_o contact")
    a2.set_ylabel("φ_o [rad]")
    a.legend(fontsize=7, loc="upper left")
    a2.legend(fontsize=7, loc="lower left")
    a.set_title(f"(a) object pose, step = {r.step:g} rad")
    a.set_xlabel("t [s]")
    p = s1_params(step=r.step)
    fc, _ = grasp_forces(p, r.contact, "contact")
    ff, _ = grasp_forces(p, r.fixed, "weld" if r.fixed.lambda_b.shape[1] == 6 else "pin")
    b = ax[0, 1]
    tm = r.contact.t[1:]
    for i, arm in enumerate(("1", "3")):
        b.plot(tm, ff[:, i], label=f"fingertip {arm}, fixed")
        b.plot(tm, fc[:, i], "--", label=f"fingertip {arm}, contact")
    b.set_ylabel("normal force on the disk [N]")
    b.set_title("(b) squeeze (normal) force; < 0 = the weld pulls")
    b.set_xlabel("t [s]")
    b.legend(fontsize=7)
    steps = np.array([x.step for x in results])
    c = ax[1, 0]
    c.semilogy(steps, [max(x.metrics["max_dc_m"], 1e-12) for x in results], "o-",
               label="max |Δc_o| [m]")  # fmt: skip
    c.semilogy(steps, [max(x.metrics["max_dphi_rad"], 1e-12) for x in results], "s-",
               label="max |Δφ_o| [rad]")  # fmt: skip
    c.axhline(DC_TOL, color="C0", ls=":", lw=1)
    c.axhline(DPHI_TOL, color="C1", ls=":", lw=1)
    c.set_xlabel("commanded step on link 2 of arm 1 [rad]")
    c.set_title("(c) fixed − contact object trajectory difference")
    c.legend(fontsize=7)
    d = ax[1, 1]
    for i, arm in enumerate(("1", "3")):
        d.semilogy(steps, [max(x.metrics["slip_m"][i], 1e-12) for x in results], "o-",
                   label=f"slip fingertip {arm}")  # fmt: skip
    d.axhline(SLIP_TOL, color="k", ls=":", lw=1, label="slip threshold")
    opened = [x.step for x in results if x.metrics["contact_opened"]]
    if opened:
        d.axvline(min(opened), color="r", lw=1, label="a contact opens")
    d.set_xlabel("commanded step on link 2 of arm 1 [rad]")
    d.set_ylabel("∫|γ_T| dt [m]")
    d.set_title("(d) slip of the non-fixed grasp")
    d.legend(fontsize=7)
    for x in ax.flat:
        x.grid(alpha=0.3)
    fig.suptitle("Fixed (welded) vs non-fixed (frictional contact) grasp of the disk")
    fig.tight_layout()
    return fig
