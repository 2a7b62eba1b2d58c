"""Synthetic runs in the engine's file layout (until/besides the real engine runs).

Each fixture writes a run directory with a ``visual.json``; the motions are
small hand-integrated Moreau-type runs (ball) or closed-form ones (block
sliding down an incline, a grasp with a swaying disk), so the replay sees
realistic impulses, gaps and contact velocities.
"""

from __future__ import annotations

import numpy as np
import pytest

from nsmb.viz import scene as sc
from nsmb.viz import shapes as sh
from nsmb.viz.replay_data import save_replay_fixture
from nsmb.viz.serialize import save_scene
from nsmb.viz.transforms import planar_pose

G = 9.81


def ball_scene(radius=0.1):
    return sc.VisualScene(
        name="bouncing_ball",
        bodies=(
            sc.VisualBody("ground", (sc.Visual(sh.Ground(2.0, 0.05, 0.2), 0x777777),),
                          sc.FixedPose(), frame_camera=False),
            sc.VisualBody("ball", (sc.Visual(sh.Disk(radius, 0.05), 0xE07020),),
                          sc.PlanarPose(0, 1, 2)),
        ),
        contacts=(sc.PointPlaneContact("ball", None, (0, 0, 0), (0, 0, 0), (0, 1, 0), radius),),
        contact_names=("ball-ground",),
    )


def ball_run(tmp, *, h=1e-3, t_final=1.0, e=0.5, m=1.0, radius=0.1, y0=0.5, vx=0.3):
    """A 1-contact ball dropped on the ground: Moreau step with Newton restitution."""
    n = int(round(t_final / h))
    t = h * np.arange(n + 1)
    q = np.zeros((n + 1, 3))
    u = np.zeros((n + 1, 3))
    q[0] = (0.0, y0, 0.0)
    u[0] = (vx, 0.0, 0.0)
    ln, lt, gap, gn, gt = (np.zeros((n, 1)) for _ in range(5))
    events = []
    was_closed = False
    for k in range(n):
        qm = q[k] + 0.5 * h * u[k]
        g = qm[1] - radius
        v_free = u[k, 1] - G * h
        lam = 0.0
        if g <= 0 and v_free + e * u[k, 1] < 0:
            v_new = -e * u[k, 1]
            lam = m * (v_new - v_free)
        else:
            v_new = v_free
        u[k + 1] = (u[k, 0], v_new, -u[k, 0] / radius if lam > 0 else u[k, 2])
        q[k + 1] = qm + 0.5 * h * u[k + 1]
        ln[k, 0], gap[k, 0], gn[k, 0], gt[k, 0] = lam, g, v_new, u[k + 1, 0]
        closed = lam > 0
        if closed and not was_closed:
            events.append({"t": float(t[k]), "kind": "impact", "contact": 0})
        was_closed = closed
    return save_replay_fixture(tmp, t=t, q=q, u=u, lambda_n=ln, lambda_t=lt, gap=gap,
                               gamma_n=gn, gamma_t=gt, events=events,
                               meta={"problem": "bouncing_ball", "h": h, "e_N": e})


ALPHA = np.radians(30.0)


def block_scene(alpha=ALPHA, a=0.2, b=0.1):
    ground_T = planar_pose(0.0, 0.0, alpha)
    return sc.VisualScene(
        name="block_incline",
        bodies=(
            sc.VisualBody("incline", (sc.Visual(sh.Ground(3.0, 0.05, 0.3), 0x777777),),
                          sc.FixedPose(ground_T), frame_camera=False),
            sc.VisualBody("block", (sc.Visual(sh.Box((a, b, 0.1)), 0x3070C0),),
                          sc.PlanarPose(0, 1, 2)),
        ),
        contacts=tuple(
            sc.PointPlaneContact("block", "incline", (sx * a / 2, -b / 2, 0.0), (0, 0, 0),
                                 (0, 1, 0)) for sx in (-1, 1)),
        contact_names=("rear", "front"),
    )


def block_run(tmp, *, h=1e-3, t_final=0.8, alpha=ALPHA, mu=0.3, m=1.0, b=0.1):
    """Block sliding down an incline: s = g (sin α − μ cos α) t²/2 (closed form)."""
    n = int(round(t_final / h))
    t = h * np.arange(n + 1)
    acc = G * (np.sin(alpha) - mu * np.cos(alpha))
    s = -0.5 * acc * t**2  # along +x of the incline frame, moving down (−x)
    v = -acc * t
    ex, ey = np.array([np.cos(alpha), np.sin(alpha)]), np.array([-np.sin(alpha), np.cos(alpha)])
    c = s[:, None] * ex + (b / 2) * ey + 0.6 * ex
    q = np.column_stack([c, np.full(n + 1, alpha)])
    u = np.column_stack([v[:, None] * ex, np.zeros(n + 1)])
    N = m * G * np.cos(alpha) * h / 2
    ln = np.full((n, 2), N)
    # t = R90 n = −e_x: sliding towards −e_x is γ_T > 0, friction Λ_T = −μ Λ_N opposes it
    lt = np.full((n, 2), -mu * N)
    gt = np.repeat(-v[1:, None], 2, axis=1)
    gt[0] = 0.0
    return save_replay_fixture(tmp, t=t, q=q, u=u, lambda_n=ln, lambda_t=lt,
                               gap=np.zeros((n, 2)), gamma_n=np.zeros((n, 2)), gamma_t=gt,
                               meta={"problem": "block_incline"})


L1 = L2 = 0.30
R_DISK, R_F = 0.10, 0.02
BASES = ((-0.25, 0.0), (0.25, 0.0))
Q0 = np.array([-1.777901, 0.972123, 0.0, -0.45, 0.0, -1.363692, -0.972123])


def grasp_scene():
    bodies = [sc.VisualBody("ceiling", (sc.Visual(sh.Ground(0.9, 0.03, 0.1), 0x555555,
                                                  planar_pose(0, 0, np.pi)),),
                            sc.FixedPose(), frame_camera=True)]
    for arm, (base, idx) in enumerate(zip(BASES, ((0, 1), (5, 6)), strict=True)):
        for link in range(2):
            vis = [sc.Visual(sh.Link((L1, L2)[link], 0.03, 0.03), 0x4060A0)]
            if link == 1:
                vis.append(sc.Visual(sh.Disk(R_F, 0.035), 0x203060, planar_pose(L2, 0, 0)))
            bodies.append(sc.VisualBody(f"arm{arm + 1}_link{link + 1}", tuple(vis),
                                        sc.PlanarChainPose(base, (L1, L2), idx, link)))
    bodies.append(sc.VisualBody("disk", (sc.Visual(sh.Disk(R_DISK, 0.04), 0xE0A020),),
                                sc.PlanarPose(2, 3, 4)))
    contacts = tuple(sc.CircleCircleContact("disk", f"arm{i}_link2", (0, 0, 0), R_DISK,
                                            (L2, 0, 0), R_F) for i in (1, 2))
    return sc.VisualScene("nonfixed_grasp", tuple(bodies), contacts,
                          contact_names=("finger1", "finger2"))


def grasp_run(tmp, *, h=1e-3, t_final=0.5):
    """The S1 grasp pose with the disk swaying by ±2 mm and the fingers following."""
    n = int(round(t_final / h))
    t = h * np.arange(n + 1)
    w = 2 * np.pi * 3.0
    q = np.repeat(Q0[None], n + 1, axis=0)
    q[:, 2] = 0.002 * np.sin(w * t)
    q[:, 4] = 0.05 * np.sin(w * t)
    q[:, 1] += 0.01 * np.sin(w * t)
    q[:, 6] += 0.01 * np.sin(w * t)
    u = np.gradient(q, h, axis=0)
    ln = np.full((n, 2), 2.0 * h)
    gt = np.repeat((0.002 * w * np.cos(w * t[1:]))[:, None], 2, axis=1)
    gt[np.abs(gt) < 0.01] = 0.0  # stick phases around the turning points
    lt = -0.3 * ln * np.sign(gt)
    return save_replay_fixture(tmp, t=t, q=q, u=u, lambda_n=ln, lambda_t=lt,
                               gap=np.zeros((n, 2)), gamma_n=np.zeros((n, 2)), gamma_t=gt,
                               meta={"problem": "nonfixed_grasp_s1"})


SYNTHETIC = {"ball": (ball_scene, ball_run), "block": (block_scene, block_run),
             "grasp": (grasp_scene, grasp_run)}


@pytest.fixture(params=sorted(SYNTHETIC))
def synthetic_run(request, tmp_path):
    """(name, run_dir, scene) for each synthetic planar run, with visual.json written."""
    make_scene, make_run = SYNTHETIC[request.param]
    d = make_run(tmp_path / request.param)
    scene = make_scene()
    save_scene(scene, d / "visual.json")
    return request.param, d, scene


@pytest.fixture
def ball_dir(tmp_path):
    d = ball_run(tmp_path / "ball")
    save_scene(ball_scene(), d / "visual.json")
    return d


@pytest.fixture
def synth():
    """The builders and constants above (test modules cannot import conftest in importlib mode)."""
    import types

    return types.SimpleNamespace(
        G=G, L1=L1, L2=L2, R_DISK=R_DISK, R_F=R_F, BASES=BASES, Q0=Q0,
        ball_scene=ball_scene, ball_run=ball_run, block_scene=block_scene, block_run=block_run,
        grasp_scene=grasp_scene, grasp_run=grasp_run, SYNTHETIC=SYNTHETIC)


def decode_html_commands(html: str) -> list[dict]:
    """The meshcat commands inlined in a replay HTML (base64 msgpack fetches)."""
    import base64
    import re

    import umsgpack

    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


@pytest.fixture
def decode():
    return decode_html_commands
