"""A URDF arm pushes a box across a table with Coulomb friction.

Run it and replay it like a built-in problem::

    nsmb run examples/urdf_push.py --out results/push
    nsmb run examples/urdf_push.py --out results/push-rough --set mu_table=0.6
    nsmb replay results/push --html

The system: the three-joint arm of ``examples/pusher.urdf`` (a yaw joint, a shoulder and an
elbow, two 0.3 m links; :func:`nsmb.robots.load_urdf`), its base ``base_height`` above a
table, a spherical tool (radius ``r_tool``) at its tip, and a box (mass ``m_box``, half
side ``half``) on the table. Every contact is rigid Signorini–Coulomb with ``e_N = 0``: the
box's eight corners on the table (``mu_table``), the tool on the face of the box it pushes
(a plane on the box bounded to that face, ``mu_tool``) and the tool on the table. The arm is
driven through the controller contract (:class:`CartesianPD`: a PD on the tool's position,
``τ = J_vᵀ (K (x_d − x) + D (ẋ_d − ẋ)) + g(q)``) along a path that holds until ``t_push``,
moves the tool along ``+x`` at ``speed`` for ``push`` metres, then holds again.

What a run shows, so it can be checked: while the tool pushes at constant speed, the box
slides at that speed without turning, and the (frictionless, ``mu_tool = 0``) tool presses
on it with the table's friction, ``Λ_N,tool = μ_table m g h`` per step on average; when the
tool stops, faster than friction stops the box (true for the defaults: the PD halts the
tool in a few ms, the table the box in ``speed / (μ_table g)`` = 34 ms), the box leaves it
and slides on by ``speed² / (2 μ_table g)``. With ``mu_tool > 0`` the tool's friction on
the face carries part of the box's weight whenever the tool slides along the face, and the
push force is lower. ``summary.json`` (the file's ``summarize``) gives the
measured push force, the glide after the stop and the box's rotation.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from nsmb.control.base import Controller
from nsmb.robots import load_urdf
from nsmb.robots.dynamics import ee_pose, gravity_torque, jacobian
from nsmb.spatial import (
    Box,
    Frame,
    PointContact,
    SpatialModel,
    plane_contacts,
    simulate,
)
from nsmb.studies.base import Scene
from nsmb.trajectory import from_spatial

URDF = Path(__file__).with_name("pusher.urdf")

#: every parameter with its default; ``--set key=value`` is parsed by the default's type
DEFAULTS = {"m_box": 1.0, "half": 0.05, "mu_table": 0.3, "mu_tool": 0.0, "r_tool": 0.02,
            "base_height": 0.3, "x_box": 0.3, "speed": 0.1, "push": 0.1, "t_push": 0.3,
            "g": 9.81}


def _check(p: dict) -> None:
    for key in ("m_box", "half", "r_tool", "base_height", "x_box", "speed", "push", "g"):
        if not float(p[key]) > 0.0:
            raise ValueError(f"{key} must be > 0, got {p[key]!r}")
    for key in ("mu_table", "mu_tool", "t_push"):
        if not float(p[key]) >= 0.0:
            raise ValueError(f"{key} must be >= 0, got {p[key]!r}")


def tool_start(p: dict) -> np.ndarray:
    """The tool centre at rest before the push: 1 cm before the box's face, at the box's
    mid height."""
    return np.array([p["x_box"] - p["half"] - p["r_tool"] - 0.01, 0.0, p["half"]])


def tool_path(p: dict, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity of the tool's path at ``t`` (world frame)."""
    x0 = tool_start(p)
    dur = float(p["push"]) / float(p["speed"])
    s = min(max(t - float(p["t_push"]), 0.0), dur)
    moving = float(p["t_push"]) < t < float(p["t_push"]) + dur
    return x0 + np.array([p["speed"] * s, 0.0, 0.0]), \
        np.array([p["speed"] if moving else 0.0, 0.0, 0.0])


def arm(p: dict):
    """The URDF chain with its base ``base_height`` above the table's origin."""
    chain = load_urdf(URDF, tip_link="tool")
    base = np.eye(4)
    base[2, 3] = float(p["base_height"])
    return chain.replace(base=base)


def ik(chain, x: np.ndarray, q0=(0.0, 0.6, 1.2)) -> np.ndarray:
    """Joint angles putting the tool at ``x`` (Newton on the position, elbow down)."""
    q = np.array(q0, dtype=float)
    for _ in range(50):
        err = x - ee_pose(chain, q)[:3, 3]
        if np.linalg.norm(err) < 1e-13:
            return q
        q += np.linalg.lstsq(jacobian(chain, q)[:3], err, rcond=None)[0]
    raise ValueError(f"the tool cannot reach {x.tolist()} from the arm's base")


class CartesianPD(Controller):
    """``τ = J_vᵀ (K (x_d − x) + D (ẋ_d − ẋ)) + g(q)`` on the arm; nothing on the box."""

    K, D = 3000.0, 80.0  # N/m, N s/m on the tool (about 1 kg effective: ω ≈ 55 rad/s)

    def __init__(self, p: dict, chain) -> None:
        self.p, self.chain = dict(p), chain

    def reset(self) -> None:
        return None

    def __call__(self, t, q, u, sensors=None) -> np.ndarray:
        qa, ua = q[:3], u[:3]
        xd, vd = tool_path(self.p, float(t))
        J = jacobian(self.chain, qa)[:3]
        x = ee_pose(self.chain, qa)[:3, 3]
        tau = np.zeros(9)
        tau[:3] = J.T @ (self.K * (xd - x) + self.D * (vd - J @ ua)) \
            + gravity_torque(self.chain, qa)
        return tau


def model_and_state(p: dict):
    """The model (arm, box, table) and the state at ``t = 0`` (all at rest)."""
    _check(p)
    chain = arm(p)
    a = float(p["half"])
    box = Box(Frame.body(0), (a, a, a))
    tool = Frame.chain(0)
    contacts = plane_contacts(box, (0, 0, 0), (0, 0, 1), mu=p["mu_table"], name="table")
    contacts += (PointContact(tool, p["r_tool"], (-a, 0, 0), (-1, 0, 0), mu=p["mu_tool"],
                              name="tool/box", plane_frame=Frame.body(0),
                              face=(math.inf, a, a)),
                 PointContact(tool, p["r_tool"], (0, 0, 0), (0, 0, 1), mu=p["mu_tool"],
                              name="tool/table"))
    model = SpatialModel(chains=(chain,), bodies=(box.body(p["m_box"], "box"),),
                         contacts=contacts, gravity=(0.0, 0.0, -float(p["g"])),
                         name="urdf-push")
    q0 = ik(chain, tool_start(p))
    state = model.state(chain_q=[q0], body_x=[(p["x_box"], 0.0, a)])
    return model, state, chain


def run(params: dict, *, h: float, t_final: float, solver: str = "prox",
        progress: bool = False):
    """Simulate and return the engine trajectory (``nsmb run``'s ``run``)."""
    model, s0, chain = model_and_state(params)
    res = simulate(model, s0, h=h, t_final=t_final, controller=CartesianPD(params, chain),
                   solver=solver)
    traj = from_spatial(res, model, {"problem": "urdf-push"})
    traj.visual = visual
    return traj


def summarize(traj, params: dict) -> dict:
    """``push_force_N``: the tool's mean normal force on the box over the middle half of
    the push (expected ``μ_table m g``); ``glide_m``: how far the box slides after the tool
    stops (expected ``speed² / (2 μ_table g)``); ``box_rotation_rad``: its largest rotation;
    ``max_residual`` over the step problems."""
    t = np.asarray(traj.t)
    q = np.asarray(traj.q)
    h = float(t[1] - t[0])
    col = list(traj.contact_labels).index("tool/box")
    LN = np.asarray(traj.lambda_n)[:, col]
    t0, dur = float(params["t_push"]), float(params["push"]) / float(params["speed"])
    mid = (t[1:] > t0 + 0.25 * dur) & (t[1:] < t0 + 0.75 * dur)
    k_stop = int(np.searchsorted(t, t0 + dur))
    quat = q[:, 6:10]  # the box's quaternion (w, x, y, z), after the 3 joint angles and x
    rot = 2.0 * np.arcsin(np.minimum(1.0, np.linalg.norm(quat[:, 1:], axis=1)))
    return {"push_force_N": float(LN[mid].mean() / h) if mid.any() else float("nan"),
            "glide_m": float(q[-1, 3] - q[k_stop, 3]),
            "box_rotation_rad": float(rot.max()),
            "max_residual": float(np.max(traj.residual)) if len(traj.residual) else 0.0}


def visual(traj):
    """The replay geometry: the arm's links as capsules, the tool, the box, the table."""
    from nsmb.viz import scene as sc
    from nsmb.viz import shapes as sh
    from nsmb.viz.from_model import spatial_contacts

    p = {**DEFAULTS, **(traj.metadata.get("parameters") or {})}
    chain = arm(p)
    a = float(p["half"])
    bodies = [sc.VisualBody(f"link{k}", (sc.Visual(sh.Capsule(0.015, 0.3), 0x5577AA),),
                            sc.ChainPose.of(chain, (0, 1, 2), k, kind="segment"))
              for k in (1, 2)]
    bodies.append(sc.VisualBody("tool", (sc.Visual(sh.Sphere(float(p["r_tool"])), 0xDD5533),),
                                sc.ChainPose.of(chain, (0, 1, 2), 3, tool=True)))
    bodies.append(sc.VisualBody("box", (sc.Visual(sh.Box((2 * a, 2 * a, 2 * a)), 0xC0803A),),
                                sc.SpatialPose((3, 4, 5), (6, 7, 8, 9))))
    bodies.append(sc.VisualBody("table", (sc.Visual(sh.Ground(0.8, 0.4, 0.01, spatial=True),
                                                    0x999999, opacity=0.6),),
                                sc.FixedPose(np.eye(4)), frame_camera=False))
    model = model_and_state(p)[0]
    contacts = spatial_contacts(model, {("chain", 0): "tool", ("body", 0): "box"})
    return sc.VisualScene("urdf-push", tuple(bodies), contacts, planar=False,
                          contact_names=tuple(c.name.replace("/", "|") for c in model.contacts),
                          camera_dir=(0.6, 1.4, 0.8))


SCENE = Scene("urdf-push", "a URDF arm pushes a box across a table (3D, Coulomb)",
              DEFAULTS, run=run, h=1e-3, t_final=1.8)


def plot(traj, params: dict, path: str) -> None:
    """The figure of a run: the tool's and the box's ``x`` (top), and the tool's normal force
    on the box against the table friction ``μ_table m g`` it must overcome (bottom; mean
    force of each step, ``Λ/h``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, q = np.asarray(traj.t), np.asarray(traj.q)
    h = float(t[1] - t[0])
    chain = arm(params)
    tool = np.array([ee_pose(chain, qk[:3])[0, 3] for qk in q])
    col = list(traj.contact_labels).index("tool/box")
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax.plot(t, q[:, 3], label="box centre")
    ax.plot(t, tool, "--", label="tool centre")
    ax.set_ylabel("x (m)")
    ax.legend(fontsize=8)
    ax2.plot(t[1:], np.asarray(traj.lambda_n)[:, col] / h, label="tool on box, normal")
    ax2.axhline(float(params["mu_table"]) * float(params["m_box"]) * float(params["g"]),
                color="k", lw=0.8, ls="--", label="μ_table m g")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("force (N)")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    import sys

    from nsmb.trajectory import Trajectory

    if len(sys.argv) != 3:
        raise SystemExit("usage: python examples/urdf_push.py RUN_DIR FIGURE.png")
    tr = Trajectory.load(f"{sys.argv[1]}/trajectory.npz")
    plot(tr, {**DEFAULTS, **(tr.metadata.get("parameters") or {})}, sys.argv[2])
