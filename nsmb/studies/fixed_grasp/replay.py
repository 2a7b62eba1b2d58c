"""Meshcat-ready run files for the ``fixed-grasp`` scene (``nsmb replay DIR`` reads them).

``trajectory.npz`` follows the engine's file contract (``t``, ``q``, ``u``, per-interval
``lambda_n``, ``lambda_t``, ``gap``, ``gamma_n``, ``gamma_t`` for the one sphere–plane contact).
With the engine closure the interval's ``lambda_n``, ``lambda_t`` are the sums of its steps'
impulses, and ``contact_steps.npz`` holds every step
(:mod:`nsmb.studies.fixed_grasp.contact_steps`).
``q`` holds the coordinates first — arm joints (12), object position (3) and
quaternion w, x, y, z (4) — then, for drawing, the world pose (position + quaternion) of each arm
segment (upper arm, forearm, hand; 6 bodies), so that ``visual.json`` needs only data pose sources.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nsmb.studies.fixed_grasp.contact_steps import interval_sums
from nsmb.studies.fixed_grasp.system import FixedGraspResult

_SEGMENTS = ((1, 2), (3, 4), (5, 6))  # frame-origin pairs with nonzero length (a2, d4, d6)
_SEG_NAMES = ("upper", "fore", "hand")


def _quat(R: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return np.array([w, x, y, z])


def _align_z(d: np.ndarray) -> np.ndarray:
    z = d / np.linalg.norm(d)
    a = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def replay_arrays(res: FixedGraspResult, z_env: float, radius: float) -> dict[str, np.ndarray]:
    """The engine-contract arrays of the run (see module docstring)."""
    from nsmb.robots.dynamics import fk
    from nsmb.robots.models import coop_arm_pair

    chains = coop_arm_pair()
    n1 = len(res.t)
    cols = [res.q, res.chi_o, np.array([_quat(R) for R in res.R_o])]
    seg = np.zeros((n1, 6 * 7))
    for k in range(n1):
        j = 0
        for a, c in enumerate(chains):
            T = fk(c, res.q[k, 6 * a : 6 * a + 6])
            for i0, i1 in _SEGMENTS:
                p0, p1 = T[i0, :3, 3], T[i1, :3, 3]
                seg[k, 7 * j : 7 * j + 3] = p0
                seg[k, 7 * j + 3 : 7 * j + 7] = _quat(_align_z(p1 - p0))
                j += 1
    q = np.concatenate([*cols, seg], axis=1)
    # u = dq/dt column by column (engine contract): exact for joints and object position, a
    # central difference for the quaternion and the drawing poses (the twist is in signals.npz)
    u = np.gradient(q, res.t, axis=0) if n1 > 1 else np.zeros_like(q)
    u[:, :12] = res.u
    u[:, 12:15] = res.nu_o[:, :3]
    dt = np.diff(res.t)
    gap = (res.chi_o[:-1, 2] - radius - z_env)[:, None]
    if res.contact_steps is not None:
        # engine closure: the interval's impulse, the sum of its steps' (contact_steps.npz)
        lam_n, lam_t = interval_sums(res.contact_steps)
    else:
        # accel closure: the force at the record times the interval (no per-step record)
        lam_n = (np.maximum(-res.h_ext[:-1, 2], 0.0) * dt)[:, None]
        lam_t = -res.h_ext[:-1, 0:2] * dt[:, None]
    return {
        "t": res.t, "q": q, "u": u, "lambda_n": lam_n, "lambda_t": lam_t,
        "gap": gap, "gamma_n": res.nu_o[1:, 2:3], "gamma_t": res.nu_o[1:, 0:2],
    }  # fmt: skip


def visual_scene(z_env: float, radius: float):
    """VisualScene: six arm segments, the sphere, the compliant plane; one contact."""
    from nsmb.robots.models import coop_arm_pair
    from nsmb.viz import scene as sc
    from nsmb.viz import shapes as sh

    lengths = []
    for c in coop_arm_pair():
        for _i0, i1 in _SEGMENTS:
            lengths.append(float(abs(c.a[i1 - 1]) + abs(c.d[i1 - 1])))
    bodies = []
    base = 19
    names = [f"arm{a + 1}_{s}" for a in range(2) for s in _SEG_NAMES]
    colors = (0x3366AA, 0x5588CC, 0x77AADD, 0xAA5533, 0xCC7755, 0xDD9977)
    for j, (name, L) in enumerate(zip(names, lengths, strict=True)):
        i = base + 7 * j
        bodies.append(sc.VisualBody(
            name, (sc.Visual(sh.Capsule(0.025, L), colors[j]),),
            sc.SpatialPose((i, i + 1, i + 2), (i + 3, i + 4, i + 5, i + 6)),
        ))  # fmt: skip
    bodies.append(sc.VisualBody(
        "object", (sc.Visual(sh.Sphere(radius), 0xE0B030),),
        sc.SpatialPose((12, 13, 14), (15, 16, 17, 18)),
    ))  # fmt: skip
    T = np.eye(4)
    T[:3, 3] = (0.35, 0.0, z_env)
    bodies.append(sc.VisualBody(
        "environment", (sc.Visual(sh.Ground(0.8, 0.02, 0.02, spatial=True), 0x999999),),
        sc.FixedPose(T), frame_camera=False,
    ))  # fmt: skip
    contacts = (
        sc.PointPlaneContact("object", None, (0.0, 0.0, 0.0), (0.0, 0.0, z_env), (0.0, 0.0, 1.0),
                             radius),
    )  # fmt: skip
    return sc.VisualScene("fixed-grasp", tuple(bodies), contacts, planar=False,
                          contact_names=("sphere-plane",))  # fmt: skip


def write_replay_files(res: FixedGraspResult, out: Path, z_env: float, radius: float) -> None:
    """``signals.npz`` (every recorded signal of the run) and ``visual.json`` (replay scene)."""
    from nsmb.viz.serialize import save_scene

    arrays = {k: v for k, v in res.__dict__.items() if isinstance(v, np.ndarray)}
    np.savez(out / "signals.npz", **arrays)
    save_scene(visual_scene(z_env, radius), out / "visual.json")


def as_trajectory(res: FixedGraspResult, z_env: float, radius: float, metadata: dict):
    """The run as an engine :class:`nsmb.trajectory.Trajectory` (what ``nsmb run`` writes).

    Per-interval arrays describe the sphere–plane contact: ``lambda_n``, ``lambda_t`` (world
    x, y) are the impulse on the object over the interval — the sum of its steps' impulses with
    the engine closure (:func:`nsmb.studies.fixed_grasp.contact_steps.interval_sums`), the recorded
    force times the interval with the accel closure; ``gap`` is the object's height above the
    surface at the record, ``gamma_n``/``gamma_t`` the object centre's velocity (the per-step
    contact-point values are in ``contact_steps.npz``); ``kv_force`` is the
    Kelvin–Voigt force |h_ext,z| (N). With the engine closure, ``lambda_b`` is the weld
    impulse on the object over the interval, the sum of its steps' impulses
    (``FixedGraspResult.interval_lambda_b``; 12 per interval: arm 1, arm 2, each force and
    moment in the layout of ``h``, world frame), and ``residual``, ``iterations``, ``status``
    are the worst step problem inside each interval; with the accel closure ``lambda_b`` is
    empty (the closure is not an engine weld) and there is no per-step solver record
    (``residual``, ``iterations``, ``method``, ``status`` are ``None``). ``stopped_early`` in
    the metadata is ``None`` or the loop's failure (``res.status``).
    """
    from nsmb.trajectory import Trajectory

    a = replay_arrays(res, z_env, radius)
    n = len(res.t) - 1
    kv = np.maximum(-res.h_ext[:-1, 2], 0.0)[:, None]
    ok = res.status == "ok"
    engine = len(res.step_residual) == n
    meta = {
        "h": float(res.meta.get("h", 0.0)), "loop_wall_s": float(res.loop_wall_s),
        "us_per_step": float(1e6 * res.loop_wall_s / max(res.steps, 1)),
        "compile_s": res.meta.get("compile_s"),  # the engine closure's; None for accel
        "sim_steps": int(res.steps), "record_every": int(metadata.get("record_every", 1)),
        "status": res.status, "stopped_early": None if ok else res.status, **metadata,
    }  # fmt: skip
    if engine:
        solver = {"residual": res.step_residual, "iterations": res.step_iterations,
                  "method": res.step_method,
                  "status": np.minimum(res.step_unconverged, 1) if ok
                  else np.ones(n, dtype=np.int64)}
    else:  # the accel closure solves no per-step problem: nothing measured
        solver = {"residual": None, "iterations": None, "method": None, "status": None}
    return Trajectory(
        t=a["t"], q=a["q"], u=a["u"], lambda_n=a["lambda_n"], lambda_t=a["lambda_t"],
        gap=a["gap"], gamma_n=a["gamma_n"], gamma_t=a["gamma_t"], gamma_n_pre=a["gamma_n"],
        lambda_b=res.interval_lambda_b if engine else np.zeros((n, 0)), kv_force=kv,
        **solver, n_active=(res.sigma[:-1] > 0).astype(np.int64), metadata=meta,
        contact_labels=["object/environment"],
    )  # fmt: skip
