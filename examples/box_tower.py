"""A tower of boxes rests on the ground until a thrown disk knocks it over.

Run it and replay it like a built-in problem::

    nsmb run examples/box_tower.py --out results/tower
    nsmb run examples/box_tower.py --out results/tower --set n_boxes=3 v_throw=6.0
    nsmb replay results/tower --html

The system: ``n_boxes`` equal boxes (mass ``m``, ``width`` × ``height``) stacked on the
ground, each resting on the one below with vertex–edge contacts (``Contact("box2",
"box1")``: the corners of each box against the edges of the other, friction ``mu``; every
box has such contacts with every other box and with the ground, for the fall), and a
disk (mass ``m_disk``, radius ``r_disk``) thrown from the left, released at ``t = 0`` on the
ballistic arc that brings its centre to the left face of the top box, at the top box's mid
height, at ``t = t_hit`` with horizontal speed ``v_throw``. The disk touches every box's
edges and the ground; every contact is rigid with ``e_N = 0`` (plastic).

What a run shows, so it can be checked:

- until ``t_hit`` the tower rests: the contacts under box ``i`` (from the ground, 0) carry the
  weight of the boxes above and of box ``i`` itself, ``sum Λ_N = (n_boxes - i) m g h`` per
  step, and nothing moves;
- the hit pushes the top of the tower over: the top box's centre ends far below its resting
  height and the energy (kinetic plus gravitational, disk included) only decreases after
  the throw's energy has entered the tower.
"""

from __future__ import annotations

import numpy as np

from nsmb.model import Box, Contact, Disk, HalfPlane, Model, RigidBody, State
from nsmb.studies.base import Scene, SceneSetup

#: every parameter with its default; ``--set key=value`` is parsed by the default's type
DEFAULTS = {"n_boxes": 5, "m": 1.0, "width": 0.2, "height": 0.2, "mu": 0.5, "m_disk": 2.0,
            "r_disk": 0.1, "v_throw": 4.0, "t_hit": 0.5, "g": 9.81}


def box_name(i: int) -> str:
    """The name of box ``i`` (0 on the ground)."""
    return f"box{i}"


def _check(p: dict) -> None:
    if not (isinstance(p["n_boxes"], int) and 1 <= p["n_boxes"] <= 20):
        raise ValueError(f"n_boxes must be an integer in [1, 20], got {p['n_boxes']!r}")
    for key in ("m", "width", "height", "mu", "m_disk", "r_disk", "v_throw", "t_hit", "g"):
        if not float(p[key]) > 0.0:
            raise ValueError(f"{key} must be > 0, got {p[key]!r}")


def release(p: dict) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity of the disk's centre at ``t = 0``: on the arc that meets the
    top box's left face at its mid height at ``t_hit`` moving at ``(v_throw, -g t_hit)``."""
    n, a, b = p["n_boxes"], 0.5 * p["width"], 0.5 * p["height"]
    hit = np.array([-a - p["r_disk"], (2 * n - 1) * b])
    t = p["t_hit"]
    x0 = hit - np.array([p["v_throw"] * t, -0.5 * p["g"] * t * t])
    return x0, np.array([p["v_throw"], 0.0])


def build(p: dict) -> SceneSetup:
    """The model (the boxes, the disk, the ground) and the state at release."""
    _check(p)
    n, a, b = p["n_boxes"], 0.5 * p["width"], 0.5 * p["height"]
    inertia = p["m"] * (p["width"] ** 2 + p["height"] ** 2) / 12.0
    boxes = tuple(RigidBody(box_name(i), p["m"], inertia, Box(a, b)) for i in range(n))
    disk = RigidBody("disk", p["m_disk"], 0.5 * p["m_disk"] * p["r_disk"] ** 2,
                     Disk(p["r_disk"]))
    # every box on the ground and on every box below it: the falling boxes meet any other
    contacts = [Contact(box_name(i), "ground", mu=p["mu"]) for i in range(n)]
    contacts += [Contact(box_name(i), box_name(j), mu=p["mu"]) for i in range(n)
                 for j in range(i)]
    contacts += [Contact("disk", box_name(i), mu=p["mu"]) for i in range(n)]
    contacts.append(Contact("disk", "ground", mu=p["mu"]))
    model = Model(bodies=(*boxes, disk), obstacles=(HalfPlane("ground"),),
                  contacts=tuple(contacts), gravity=(0.0, -p["g"]), name="box-tower")
    x0, v0 = release(p)
    q = [c for i in range(n) for c in (0.0, (2 * i + 1) * b, 0.0)] + [x0[0], x0[1], 0.0]
    u = [0.0] * (3 * n) + [v0[0], v0[1], 0.0]
    return SceneSetup(model, State(0.0, q, u))


def interface_columns(labels: list[str], i: int) -> list[int]:
    """The contact columns under box ``i``: box 0 on the ground, box ``i`` on box ``i-1``."""
    pre = f"{box_name(0)}/ground" if i == 0 else f"{box_name(i)}/{box_name(i - 1)}"
    return [k for k, lab in enumerate(labels) if lab == pre or lab.startswith(pre + "#")]


def summarize(traj, params: dict) -> dict:
    """``top_drop_m``: how far the top box's centre ends below its resting height;
    ``rest_load_error``: the largest relative difference, over the steps before the hit,
    between the impulses under a box and the weight it carries."""
    n, h = params["n_boxes"], float(traj.t[1] - traj.t[0])
    q = np.asarray(traj.q)
    t = np.asarray(traj.t)
    LN = np.asarray(traj.lambda_n)
    before = t[1:] < params["t_hit"] - 2 * h
    err = 0.0
    for i in range(n):
        w = (n - i) * params["m"] * params["g"] * h
        load = LN[:, interface_columns(traj.contact_labels, i)].sum(axis=1)[before]
        err = max(err, float(np.max(np.abs(load - w)) / w))
    top = 3 * (n - 1) + 1
    return {"top_drop_m": float(q[0, top] - q[-1, top]), "rest_load_error": err}


def plot(traj, params: dict, path: str) -> None:
    """The figure of a run: every box's height and the total energy against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from nsmb.energy import total_energy

    model = build(params).model
    q, u, t = np.asarray(traj.q), np.asarray(traj.u), np.asarray(traj.t)
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for i in range(params["n_boxes"]):
        ax.plot(t, q[:, 3 * i + 1], label=f"{box_name(i)}.y")
    ax.axvline(params["t_hit"], color="k", lw=0.8, ls="--")
    ax.set_ylabel("height of the centre (m)")
    ax.legend(fontsize=8, ncol=3)
    ax2.plot(t, total_energy(model, q, u), color="k")
    ax2.axvline(params["t_hit"], color="k", lw=0.8, ls="--")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("energy (J)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


SCENE = Scene("box-tower", "a tower of boxes on the ground knocked over by a thrown disk",
              DEFAULTS, build, h=1e-3, t_final=2.0)

if __name__ == "__main__":
    import sys

    from nsmb.trajectory import Trajectory

    if len(sys.argv) != 3:
        raise SystemExit("usage: python examples/box_tower.py RUN_DIR FIGURE.png")
    plot(Trajectory.load(f"{sys.argv[1]}/trajectory.npz"), dict(DEFAULTS), sys.argv[2])
