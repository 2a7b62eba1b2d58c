"""Schematic replay of the linear teleoperation studies (``teleop-delay``, ``teleop-robots``).

These problems are not multibody models: master and slave are 1-DOF devices
``J q̈ + B q̇ + C q = τ`` (thesis (4.3)–(4.4), (4.9)–(4.10); spec
teleoperation-impact §2) coupled over a delayed channel. The replay therefore
draws a **schematic of the modelled axes, not CAD geometry**:

* ``teleop-robots`` (Sec. 4.5, the horizontal translational DOF "1" of the two
  Philips CFT robots, metres): two linear rails, the master carriage on top at
  ``q_m``, the slave carriage below at ``q_s``, with a ruler (the coordinate is
  the device position, deviation coordinates plus the App. G offset ``p0``).
* ``teleop-delay`` (Sec. 4.4, Table 4.1: generic 1-DOF devices with inertia in
  kg m², angles in rad): two dials, the master pointer at ``q_m``, the slave
  pointer at ``q_s`` (0 rad points up, positive counter-clockwise).

Free motion only: the thesis's runs of both problems have no environment
(the scattering baseline has ``K_env = D_env = 0``), so no wall is
drawn — the contact study is ``teleop-contact``, an engine model replayed as such.

The delayed signals are drawn as translucent markers from the run's own signals
(``teleop_runs.npz``), so the delay is visible: on the master axis the operator
reference ``q_ref`` (green) and the slave position as received at the master,
``y(t) = q_s(t − T_2)`` (orange); on the slave axis the command as received at the
slave, ``r(t) = v(t − T_1)`` (blue; ``v = q_m − d̂`` is IMPACT's corrected command). Two static
arrows stand for the channel (master → slave ``T_1``, slave →
master ``T_2``). The slave is drawn at the *measured* position ``q_s`` = plant +
virtual output disturbance ``d`` (Fig. 4.7), which is what the trajectory records.

:func:`teleop_scene` appends the columns ``(q_ref, y, r)`` to the replay's ``q``
(after ``(q_m, q_s)``); the run's ``metadata["replay_run"]`` names the principal
run in ``teleop_runs.npz`` and its delays (written by the scene modules).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nsmb.viz import scene as sc
from nsmb.viz import shapes as sh
from nsmb.viz.transforms import planar_pose, translation

MASTER_COLOR, SLAVE_COLOR, REF_COLOR = 0x3070C0, 0xE07020, 0x40A040
RAIL_COLOR, TICK_COLOR = 0x888888, 0x444444

#: problem -> device kind of its axes
DEVICES = {"teleop-delay": "rotary", "teleop-robots": "linear"}


def delayed(x: np.ndarray, delay: float, Ts: float) -> np.ndarray:
    """``x(t − delay)`` on the sample grid; held at ``x[0]`` before the first packet arrives
    (the receivers start from the devices' common rest position)."""
    d = int(round(delay / Ts))
    if d < 0:
        raise ValueError(f"delay must be >= 0, got {delay!r}")
    if d == 0:
        return x.copy()
    out = np.empty_like(x)
    out[: min(d, len(x))] = x[0]
    out[d:] = x[: len(x) - d]
    return out


def _nice_step(span: float, n: int = 6) -> float:
    raw = max(span, 1e-9) / n
    e = 10.0 ** np.floor(np.log10(raw))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * e >= raw:
            return float(m * e)
    return float(10 * e)


def _signals(data, info: dict) -> dict[str, np.ndarray]:
    path = Path(data.source) / "teleop_runs.npz"
    if not path.is_file():
        raise ValueError(f"run {str(data.source)!r} has no teleop_runs.npz (the signals of the "
                         "study), so its delayed signals cannot be drawn")
    key = info["run"]
    with np.load(path, allow_pickle=False) as z:
        need = [f"{key}/{s}" for s in ("qm", "qs", "qref", "v")]
        missing = [k for k in need if k not in z.files]
        if missing:
            raise ValueError(f"teleop_runs.npz of {str(data.source)!r} lacks {missing}")
        out = {s: np.asarray(z[f"{key}/{s}"], dtype=float) for s in ("qm", "qs", "qref", "v")}
    n = data.t.size
    if any(len(v) != n for v in out.values()):
        raise ValueError(f"run {key!r} in teleop_runs.npz has {len(out['qm'])} samples, the "
                         f"trajectory {n}")
    if not (np.allclose(out["qm"], data.q[:, 0], rtol=0, atol=1e-12)
            and np.allclose(out["qs"], data.q[:, 1], rtol=0, atol=1e-12)):
        raise ValueError(f"run {key!r} in teleop_runs.npz is not the run of trajectory.npz "
                         "(q_m, q_s differ)")
    return out


def teleop_scene(data) -> sc.VisualScene:
    """Schematic :class:`VisualScene` of a ``teleop-delay`` / ``teleop-robots`` run.

    Extends ``data.q`` (and ``data.u`` with zeros) by the columns ``q_ref``,
    ``y = q_s(t − T2)`` and ``r = v(t − T1)``.

    Raises
    ------
    ValueError
        If the run has no time-domain signal (e.g. ``case=robustness``: frequency-domain
        figures only), or its coordinates are not ``(q_m, q_s)``.
    """
    problem = data.problem
    device = DEVICES.get(problem)
    if device is None:
        raise ValueError(f"no teleoperation schematic for problem {problem!r}")
    augmented = bool(data.meta.get("_replay_markers"))  # a second call on the same data
    if data.q.shape[1] != (5 if augmented else 2):
        raise ValueError(f"{problem} run has {data.q.shape[1]} coordinates, expected 2 "
                         "(q_m, q_s)")
    if data.t.size < 2:
        p = data.meta.get("parameters", {}) or {}
        which = {k: p[k] for k in ("case", "part") if k in p}
        raise ValueError(f"this {problem} run ({which}) has no time-domain run to replay "
                         "(frequency-domain figures only; see its PNG files)")
    info = dict(data.meta.get("replay_run") or {})
    caption_delay = ""
    if augmented:
        extra = data.q[:, 2:]
        caption_delay = str(data.meta["_replay_markers"])
    elif info.get("run"):
        s = _signals(data, info)
        Ts = float(info["Ts"])
        extra = np.column_stack([s["qref"], delayed(s["qs"], info["T2"], Ts),
                                 delayed(s["v"], info["T1"], Ts)])
        caption_delay = (f"T1 = {info['T1']:g} s (master → slave), T2 = {info['T2']:g} s "
                         f"(slave → master); run {info['run']}")
    else:  # a run saved before the scene recorded its principal run: devices only
        extra = np.column_stack([data.q[:, 0], data.q[:, 1], data.q[:, 0]])
        caption_delay = "delays not recorded in this run (markers follow the devices)"
    data.q = np.hstack([data.q[:, :2], extra])
    data.u = np.hstack([data.u[:, :2], np.zeros_like(extra)])
    data.meta["_replay_markers"] = caption_delay
    bodies = _rotary(data.q) if device == "rotary" else _linear(data.q)
    unit = "rad" if device == "rotary" else "m"
    what = ("dials of the two 1-DOF rotary devices of Sec. 4.4 (0 rad up)" if device == "rotary"
            else "rails of the horizontal axis 1 of the CFT robots (Sec. 4.5)")
    caption = (f"Schematic of the modelled 1-DOF axes (not CAD): {what}; top/left master q_m "
               f"(blue), bottom/right slave q_s ({unit}, measured = plant + output disturbance). "
               f"Markers: green q_ref, orange q_s(t−T2) at the master, light blue v(t−T1) at the "
               f"slave; {caption_delay}. Free motion (no environment in these studies).")
    duration = float(data.t[-1] - data.t[0])
    speed = None
    if duration > 20.0:
        speed = next(m * 10.0 ** e for e in range(0, 6) for m in (1, 2, 5)
                     if m * 10.0 ** e >= duration / 20.0)
    return sc.VisualScene(problem, tuple(bodies), (), planar=True, caption=caption,
                          playback_speed=speed)


def _marker(name, shape, color, T, index, kind, opacity=0.55):
    return sc.VisualBody(name, (sc.Visual(shape, color, opacity=opacity),),
                         sc.JointPose(T, index, kind))


def _linear(q: np.ndarray) -> list[sc.VisualBody]:
    """Two rails along x (master at y = +s, slave at y = −s), carriages and markers."""
    lo, hi = float(q.min()), float(q.max())
    span = max(hi - lo, 1e-3)
    w = 0.08 * span  # carriage length along the axis
    s = 0.35 * span  # half distance between the rails
    depth = 0.3 * w
    pad = 0.15 * span + w
    x0, x1 = lo - pad, hi + pad
    bodies = []
    step = _nice_step(x1 - x0)
    ticks = np.arange(np.ceil(x0 / step) * step, x1 + 1e-12, step)
    for tag, y in (("master", s), ("slave", -s)):
        rail = sh.Box((x1 - x0, 0.12 * w, 0.5 * depth))
        bodies.append(sc.VisualBody(f"{tag}_rail", (sc.Visual(rail, RAIL_COLOR),),
                                    sc.FixedPose(translation((0.5 * (x0 + x1), y, 0.0)))))
        vis = tuple(sc.Visual(sh.Box((0.04 * w if abs(x) > 1e-12 else 0.1 * w, 0.5 * w,
                                      0.4 * depth)), TICK_COLOR,
                              translation((x, y - 0.55 * w, 0.0))) for x in ticks)
        bodies.append(sc.VisualBody(f"{tag}_ruler", vis, sc.FixedPose()))
    bodies.append(sc.VisualBody("master", (sc.Visual(sh.Box((w, 0.6 * w, depth)), MASTER_COLOR),),
                                sc.JointPose(translation((0.0, s + 0.25 * w, 0.0)), 0)))
    bodies.append(sc.VisualBody("slave", (sc.Visual(sh.Box((w, 0.6 * w, depth)), SLAVE_COLOR),),
                                sc.JointPose(translation((0.0, -s + 0.25 * w, 0.0)), 1)))
    bar = sh.Box((0.12 * w, 1.0 * w, 1.3 * depth))
    bodies += [
        _marker("q_ref", bar, REF_COLOR, translation((0.0, s + 0.25 * w, 0.0)), 2, "prismatic"),
        _marker("y_at_master", bar, SLAVE_COLOR, translation((0.0, s + 0.25 * w, 0.0)), 3,
                "prismatic"),
        _marker("r_at_slave", bar, 0x80B0F0, translation((0.0, -s + 0.25 * w, 0.0)), 4,
                "prismatic"),
    ]
    # the channel: master -> slave (down) and slave -> master (up), beside the rails
    L = 2 * s - 1.6 * w
    xa = x1 + 0.6 * w
    arrow = sh.Arrow(L, 0.12 * w, 0.5 * depth)
    bodies.append(sc.VisualBody("channel_T1", (sc.Visual(arrow, MASTER_COLOR),),
                                sc.FixedPose(planar_pose(xa, 0.5 * L, -np.pi / 2))))
    bodies.append(sc.VisualBody("channel_T2", (sc.Visual(arrow, SLAVE_COLOR),),
                                sc.FixedPose(planar_pose(xa + 0.6 * w, -0.5 * L, np.pi / 2))))
    return bodies


def _rotary(q: np.ndarray) -> list[sc.VisualBody]:
    """Two dials (master left, slave right); 0 rad points up, positive counter-clockwise."""
    R = 1.0
    depth = 0.1 * R
    cx = 1.8 * R
    up = np.pi / 2
    bodies = []
    for tag, x in (("master", -cx), ("slave", cx)):
        face = sc.Visual(sh.Disk(R, 0.5 * depth, marked=False), 0xDDDDDD)
        ticks = tuple(
            sc.Visual(sh.Box((0.12 * R, 0.02 * R, 0.6 * depth)), TICK_COLOR,
                      planar_pose(x, 0.0, up + a) @ translation((0.92 * R, 0.0, 0.0)))
            for a in np.arange(-np.pi, np.pi, np.pi / 6))
        zero = sc.Visual(sh.Box((0.2 * R, 0.04 * R, 0.7 * depth)), 0x000000,
                         planar_pose(x, 0.0, up) @ translation((0.88 * R, 0.0, 0.0)))
        bodies.append(sc.VisualBody(f"{tag}_dial", (sc.Visual(face.shape, face.color,
                                                              translation((x, 0.0, 0.0))),
                                                    *ticks, zero), sc.FixedPose()))
    pointer = sh.Link(0.8 * R, 0.08 * R, 0.8 * depth)
    thin = sh.Link(0.95 * R, 0.035 * R, 1.2 * depth)
    bodies += [
        sc.VisualBody("master", (sc.Visual(pointer, MASTER_COLOR),),
                      sc.JointPose(planar_pose(-cx, 0.0, up), 0, "revolute")),
        sc.VisualBody("slave", (sc.Visual(pointer, SLAVE_COLOR),),
                      sc.JointPose(planar_pose(cx, 0.0, up), 1, "revolute")),
        _marker("q_ref", thin, REF_COLOR, planar_pose(-cx, 0.0, up), 2, "revolute"),
        _marker("y_at_master", thin, SLAVE_COLOR, planar_pose(-cx, 0.0, up), 3, "revolute"),
        _marker("r_at_slave", thin, 0x80B0F0, planar_pose(cx, 0.0, up), 4, "revolute"),
    ]
    arrow = sh.Arrow(2 * cx - 2.4 * R, 0.06 * R, 0.5 * depth)
    x0 = -cx + 1.2 * R
    bodies.append(sc.VisualBody("channel_T1", (sc.Visual(arrow, MASTER_COLOR),),
                                sc.FixedPose(planar_pose(x0, 0.35 * R, 0.0))))
    bodies.append(sc.VisualBody("channel_T2", (sc.Visual(arrow, SLAVE_COLOR),),
                                sc.FixedPose(planar_pose(-x0, -0.35 * R, np.pi))))
    return bodies
