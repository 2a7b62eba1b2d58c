"""A parallel-jaw grasp in 3D: two fingers squeeze a box on the floor and lift it.

Run it, replay it and sweep it like a built-in problem::

    nsmb run examples/grasp_3d.py --out results/grasp3d
    nsmb run examples/grasp_3d.py --out results/grasp3d-slip --set squeeze=2.0
    nsmb replay results/grasp3d --html
    nsmb sweep examples/grasp_3d.py --grid mu=0.2,0.5,0.8 --grid squeeze=2,4,8 --out results/g3

The system (the 3D counterpart of the non-fixed grasp): a box (mass ``m_box``, half side
``half``) on the floor, and two fingers, free rigid bodies (mass ``m_finger``, the inertia
of a uniform 4 × 2 × 12 cm link) each ending in a flat pad facing the box. Every contact is
rigid and frictional (Signorini–Coulomb, ``e_N = 0``): the box's eight corners against the
floor (``mu_floor``), and each pad's eight corners against the box face it presses (``mu``,
:func:`nsmb.spatial.plane_contacts` with the plane on the box, bounded to the face), so a
pad pressed on a face is a four-point patch, the pad's rectangle. Each finger is driven
through the controller contract (:class:`Fingers`, evaluated once per step at the
midpoint): along the grasp axis ``y`` a constant squeeze force ``squeeze`` towards the
box (force control) with a little damping; along ``x`` and ``z`` a PD to its path (rest,
then from ``t_lift`` a smooth rise of ``lift`` over ``t_rise``) plus its own weight; a PD
holding its orientation.

What a run shows, so it can be checked: the grasp holds when the friction the pads can
carry exceeds the box's weight plus its inertia, ``2 μ F ≥ m (g + a)`` (the lift's peak
acceleration ``a``); the box then rises with the fingers. Otherwise the box stays on the
floor while the pads slide up its faces. ``summary.json`` says which (``held``), with the
box's rise, the pads' slip and the largest residual of the step problems.
"""

from __future__ import annotations

import math

import numpy as np

from nsmb.control.base import Controller
from nsmb.spatial import (
    Box,
    Frame,
    FreeBody,
    SpatialModel,
    plane_contacts,
    simulate,
)
from nsmb.studies.base import Scene
from nsmb.trajectory import from_spatial

#: every parameter with its default; ``--set key=value`` is parsed by the default's type
DEFAULTS = {"m_box": 0.3, "half": 0.03, "mu": 0.5, "mu_floor": 0.5, "squeeze": 5.0,
            "m_finger": 0.2, "lift": 0.1, "t_lift": 0.3, "t_rise": 0.6, "g": 9.81}

PAD = (0.02, 0.005, 0.02)  # the pads' half extents (x, y, z), m
FINGER = (0.02, 0.01, 0.06)  # the half extents of the link whose inertia a finger has, m
GAP0 = 1e-3  # each pad's initial distance from its box face, m


def _check(p: dict) -> None:
    for key in ("m_box", "half", "squeeze", "m_finger", "t_rise", "g"):
        if not float(p[key]) > 0.0:
            raise ValueError(f"{key} must be > 0, got {p[key]!r}")
    for key in ("mu", "mu_floor", "lift", "t_lift"):
        if not float(p[key]) >= 0.0:
            raise ValueError(f"{key} must be >= 0, got {p[key]!r}")
    if not PAD[2] < float(p["half"]):
        raise ValueError(f"half must exceed the pad's half height {PAD[2]} (the pads must "
                         f"clear the floor), got {p['half']!r}")


def lift_path(p: dict, t: float) -> tuple[float, float, float]:
    """Height offset, velocity and acceleration of the fingers' path at ``t``: zero until
    ``t_lift``, then ``lift · s(τ)`` with the quintic ``s = 10τ³ − 15τ⁴ + 6τ⁵``,
    ``τ = (t − t_lift)/t_rise``."""
    T = float(p["t_rise"])
    tau = min(max((t - float(p["t_lift"])) / T, 0.0), 1.0)
    L = float(p["lift"])
    s = tau ** 3 * (10 - 15 * tau + 6 * tau * tau)
    ds = 30 * tau * tau * (1 - tau) ** 2 / T
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau) / (T * T)
    return L * s, L * ds, L * dds


def peak_lift_acceleration(p: dict) -> float:
    """``max a`` of :func:`lift_path`: ``10/√3 · lift / t_rise²``."""
    return 10.0 / math.sqrt(3.0) * float(p["lift"]) / float(p["t_rise"]) ** 2


class Fingers(Controller):
    """Force control along the grasp axis, PD on the rest (see the module docstring).

    Body ``1`` is the finger at ``-y`` (squeezing along ``+y``), body ``2`` the one at
    ``+y``. Forces are world-frame, torques body-frame (the free bodies' velocity layout
    ``(v, Ω)``).
    """

    KP, KD = 2000.0, 60.0  # N/m, N s/m: stiff compared with the finger (ω ≈ 100 rad/s)
    KR, DR = 2.0, 0.02  # N m/rad, N m s/rad: ω ≈ 90 rad/s, ζ ≈ 0.45 on the finger's inertia
    DY = 2.0  # N s/m damping along the grasp axis

    def __init__(self, p: dict, start: np.ndarray) -> None:
        self.p = dict(p)
        self.start = np.array(start, dtype=float)  # (2, 3) finger centres at t = 0

    def reset(self) -> None:
        return None

    def __call__(self, t, q, u, sensors=None) -> np.ndarray:
        p = self.p
        z, vz, az = lift_path(p, float(t))
        tau = np.zeros(18)
        m = float(p["m_finger"])
        for k, sign in ((0, 1.0), (1, -1.0)):
            qo, uo = 7 * (k + 1), 6 * (k + 1)
            x, v = q[qo:qo + 3], u[uo:uo + 3]
            target = self.start[k] + np.array([0.0, 0.0, z])
            f = self.KP * (target - x) + self.KD * (np.array([0.0, 0.0, vz]) - v)
            f[2] += m * (float(p["g"]) + az)
            f[1] = sign * float(p["squeeze"]) - self.DY * v[1]
            w, xyz = q[qo + 3], q[qo + 4:qo + 7]  # quaternion error: about 2·xyz·sign(w)
            tau[uo:uo + 3] = f
            tau[uo + 3:uo + 6] = -self.KR * 2.0 * math.copysign(1.0, w) * xyz \
                - self.DR * u[uo + 3:uo + 6]
        return tau


def model_and_state(p: dict):
    """The model (box, two fingers, floor) and the state at ``t = 0``."""
    _check(p)
    a = float(p["half"])
    box = Box(Frame.body(0), (a, a, a))
    inertia = Box(Frame.body(1), FINGER).body(p["m_finger"]).inertia
    pad_body = FreeBody(p["m_finger"], inertia, "finger")
    contacts = plane_contacts(box, (0, 0, 0), (0, 0, 1), mu=p["mu_floor"], name="floor")
    # each pad's corners against the box face it presses (the pad is smaller than the face,
    # so the patch is the pad's rectangle); the face is bounded to the box's side, so a
    # pad corner that slides past the box's edge lets go
    face = (a, math.inf, a)
    for k, side, y in ((1, "left", -a), (2, "right", a)):
        pad = Box(Frame.body(k), PAD)
        contacts += plane_contacts(pad, (0, y, 0), (0, math.copysign(1.0, y), 0), mu=p["mu"],
                                   name=side, plane_frame=Frame.body(0), face=face)
    model = SpatialModel(bodies=(box.body(p["m_box"], "box"), pad_body,
                                 FreeBody(pad_body.mass, pad_body.inertia, "finger")),
                         contacts=contacts, gravity=(0.0, 0.0, -float(p["g"])),
                         name="grasp-3d")
    yc = a + PAD[1] + GAP0
    start = np.array([[0.0, -yc, a], [0.0, yc, a]])
    return model, model.state(body_x=[(0, 0, a), start[0], start[1]]), start


def run(params: dict, *, h: float, t_final: float, solver: str = "prox",
        progress: bool = False):
    """Simulate and return the engine trajectory (``nsmb run``'s ``run``)."""
    model, s0, start = model_and_state(params)
    res = simulate(model, s0, h=h, t_final=t_final, controller=Fingers(params, start),
                   solver=solver)
    traj = from_spatial(res, model, {"problem": "grasp-3d"})
    traj.visual = visual
    return traj


def summarize(traj, params: dict) -> dict:
    """``held``: the box rose with the fingers (by more than 90 % of the lift);
    ``box_rise_m``, ``finger_rise_m`` and ``pad_slip_m`` (their difference) at the end;
    ``friction_capacity_ratio``: ``2 μ F / (m (g + a_max))``, above 1 where the grasp should
    hold; ``max_residual`` over the step problems."""
    q = np.asarray(traj.q)
    box_rise = float(q[-1, 2] - q[0, 2])
    finger_rise = float(0.5 * (q[-1, 9] + q[-1, 16] - q[0, 9] - q[0, 16]))
    need = float(params["m_box"]) * (float(params["g"]) + peak_lift_acceleration(params))
    return {"held": bool(box_rise > 0.9 * float(params["lift"])), "box_rise_m": box_rise,
            "finger_rise_m": finger_rise, "pad_slip_m": finger_rise - box_rise,
            "friction_capacity_ratio": 2 * float(params["mu"]) * float(params["squeeze"]) / need,
            "max_residual": float(np.max(traj.residual)) if len(traj.residual) else 0.0}


def visual(traj):
    """The replay geometry: the box and the two pads as spatial boxes, the floor."""
    from nsmb.viz import scene as sc
    from nsmb.viz import shapes as sh
    from nsmb.viz.from_model import spatial_contacts

    p = {**DEFAULTS, **(traj.metadata.get("parameters") or {})}
    a = float(p["half"])
    bodies = [sc.VisualBody("box", (sc.Visual(sh.Box((2 * a, 2 * a, 2 * a)),
                                              0xC0803A),), sc.SpatialPose((0, 1, 2), (3, 4, 5, 6)))]
    for k, name in ((1, "left finger"), (2, "right finger")):
        qo = 7 * k
        bodies.append(sc.VisualBody(name, (sc.Visual(
            sh.Box((2 * PAD[0], 2 * PAD[1], 2 * PAD[2])), 0x5577AA),),
            sc.SpatialPose((qo, qo + 1, qo + 2), (qo + 3, qo + 4, qo + 5, qo + 6))))
    bodies.append(sc.VisualBody("floor", (sc.Visual(sh.Ground(0.4, 0.4, 0.01, spatial=True),
                                                    0x999999, opacity=0.6),),
                                sc.FixedPose(np.eye(4)), frame_camera=False))
    model = model_and_state(p)[0]
    contacts = spatial_contacts(model, {("body", 0): "box", ("body", 1): "left finger",
                                        ("body", 2): "right finger"})
    return sc.VisualScene("grasp-3d", tuple(bodies), contacts, planar=False,
                          contact_names=tuple(c.name.replace("/", "|") for c in model.contacts),
                          camera_dir=(1.0, 1.4, 0.8))


SCENE = Scene("grasp-3d", "two fingers squeeze a box and lift it (3D, Coulomb patches)",
              DEFAULTS, run=run, h=1e-3, t_final=1.2)


def plot(traj, params: dict, path: str) -> None:
    """The figure of a run: the box's and the fingers' rise (top), and the floor's and the
    pads' normal forces against the box's weight (bottom; mean force of each step, ``Λ/h``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, q = np.asarray(traj.t), np.asarray(traj.q)
    h = float(t[1] - t[0])
    LN = np.asarray(traj.lambda_n) / h
    labels = list(traj.contact_labels)

    def total(prefix: str) -> np.ndarray:
        return LN[:, [i for i, c in enumerate(labels) if c.startswith(prefix + "[")]].sum(axis=1)

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax.plot(t, 1e3 * (q[:, 2] - q[0, 2]), label="box")
    ax.plot(t, 1e3 * 0.5 * (q[:, 9] + q[:, 16] - q[0, 9] - q[0, 16]), "--", label="fingers")
    ax.set_ylabel("rise (mm)")
    ax.legend(fontsize=8)
    ax2.plot(t[1:], total("floor"), label="floor, normal")
    ax2.plot(t[1:], total("left"), label="left pad, normal")
    ax2.plot(t[1:], total("right"), ":", label="right pad, normal")
    ax2.axhline(float(params["m_box"]) * float(params["g"]), color="k", lw=0.8, ls="--",
                label="m g")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("force (N)")
    ax2.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    import sys

    from nsmb.trajectory import Trajectory

    if len(sys.argv) != 3:
        raise SystemExit("usage: python examples/grasp_3d.py RUN_DIR FIGURE.png")
    tr = Trajectory.load(f"{sys.argv[1]}/trajectory.npz")
    plot(tr, {**DEFAULTS, **(tr.metadata.get("parameters") or {})}, sys.argv[2])
