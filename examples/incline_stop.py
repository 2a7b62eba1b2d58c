"""A box slides down a rough incline from rest and is stopped by an end stop.

Run it, list it and replay it like a built-in problem::

    nsmb run examples/incline_stop.py --out results/stop
    nsmb run examples/incline_stop.py --out results/stop --set mu=0.4 theta_deg=35
    nsmb problems examples
    nsmb replay results/stop

The system: a box (mass ``m``, ``width`` × ``height``) released at rest on an incline of angle
``theta_deg`` with Coulomb friction ``mu``, and a wall perpendicular to the incline a
distance ``L`` below the box's leading face (the end stop, restitution ``e_stop``). Both are
fixed half-planes; the box touches them with its corners (rigid unilateral contacts).

What the answer is, so a run can be checked (:func:`analytic` draws it beside the simulated
coordinates):

- for ``tan θ <= μ`` the box sticks where it is;
- otherwise it slides with ``a = g (sin θ - μ cos θ)``, travelled distance ``s = a t² / 2``,
  reaches the stop at ``t* = sqrt(2 L / a)`` with speed ``v* = sqrt(2 a L)``;
- with ``e_stop = 0`` the impact is perfectly plastic: from ``t*`` on the box rests against
  the stop (``s = L``), pressed onto it by gravity.
"""

from __future__ import annotations

import math

import numpy as np

from nsmb.model import Box, Contact, HalfPlane, Model, RigidBody, State
from nsmb.studies.base import Scene, SceneSetup

#: every parameter with its default; ``--set key=value`` is parsed by the default's type
DEFAULTS = {"mu": 0.3, "theta_deg": 30.0, "L": 0.5, "m": 1.0, "width": 0.2, "height": 0.1,
            "g": 9.81, "e_stop": 0.0}


def _frame(theta: float) -> tuple[np.ndarray, np.ndarray]:
    """Outward normal of the incline and the unit vector pointing down the slope."""
    return (np.array([-math.sin(theta), math.cos(theta)]),
            np.array([-math.cos(theta), -math.sin(theta)]))


def build(p: dict) -> SceneSetup:
    """The model (box, incline, end stop) and the state at release."""
    if not 0.0 <= p["theta_deg"] < 90.0:
        raise ValueError(f"theta_deg must lie in [0, 90), got {p['theta_deg']!r}")
    if not p["L"] > 0.0:
        raise ValueError(f"L must be > 0, got {p['L']!r}")
    th = math.radians(p["theta_deg"])
    n, down = _frame(th)
    a, b = 0.5 * p["width"], 0.5 * p["height"]
    box = RigidBody("box", p["m"], p["m"] * (p["width"] ** 2 + p["height"] ** 2) / 12.0,
                    Box(a, b))
    incline = HalfPlane.incline("incline", th)
    # the stop's face is perpendicular to the slope, L below the box's leading face; its
    # outward normal points up the slope
    stop = HalfPlane("stop", tuple((p["L"] + a) * down), tuple(-down))
    model = Model(bodies=(box,), obstacles=(incline, stop),
                  contacts=(Contact("box", "incline", mu=p["mu"]),
                            Contact("box", "stop", mu=p["mu"], e_N=p["e_stop"])),
                  gravity=(0.0, -p["g"]), name="incline-stop")
    c = b * n  # centre of the box resting on the incline at the origin
    return SceneSetup(model, State(0.0, [c[0], c[1], th], [0.0, 0.0, 0.0]))


def slide(p: dict) -> tuple[float, float, float]:
    """``(a, t*, v*)``: the sliding acceleration, the time the box reaches the stop and its
    speed then (``a = 0``, ``t* = inf``, ``v* = 0`` when it sticks, ``tan θ <= μ``)."""
    th = math.radians(p["theta_deg"])
    if math.tan(th) <= p["mu"]:
        return 0.0, math.inf, 0.0
    a = p["g"] * (math.sin(th) - p["mu"] * math.cos(th))
    return a, math.sqrt(2.0 * p["L"] / a), math.sqrt(2.0 * a * p["L"])


def analytic(p: dict, t: np.ndarray) -> dict[str, np.ndarray]:
    """``box.x``, ``box.y`` of the exact answer for a plastic stop (``e_stop = 0``)."""
    a, _, _ = slide(p)
    th = math.radians(p["theta_deg"])
    n, down = _frame(th)
    s = np.minimum(0.5 * a * np.asarray(t, dtype=float) ** 2, p["L"])
    c = 0.5 * p["height"] * n
    return {"box.x": c[0] + s * down[0], "box.y": c[1] + s * down[1]}


def summarize(traj, params: dict) -> dict:
    """The run's own figures for ``nsmb sweep`` (beside the generic solver figures):
    ``slid_m``, the distance the box's centre moved down the slope; ``t_stop_s``, the
    midpoint of the first step in which the stop pushes on the box (NaN if it never does);
    and their analytic values ``slid_analytic_m`` (``L`` or 0) and ``t_stop_analytic_s``
    (``t*`` when the run lasts that long, else NaN)."""
    a, t_star, _ = slide(params)
    _, down = _frame(math.radians(params["theta_deg"]))
    q = np.asarray(traj.q)
    t = np.asarray(traj.t)
    cols = [i for i, lab in enumerate(traj.contact_labels) if lab.startswith("box/stop")]
    pushed = np.flatnonzero(np.max(np.asarray(traj.lambda_n)[:, cols], axis=1) > 0.0)
    reached = t_star <= t[-1]
    return {"slid_m": float((q[-1, :2] - q[0, :2]) @ down),
            "slid_analytic_m": float(params["L"] if reached else 0.5 * a * t[-1] ** 2),
            "t_stop_s": float(0.5 * (t[pushed[0]] + t[pushed[0] + 1])) if pushed.size
            else math.nan,
            "t_stop_analytic_s": float(t_star) if reached else math.nan}


SCENE = Scene("incline-stop", "box sliding down a rough incline onto an end stop", DEFAULTS,
              build, h=1e-3, t_final=1.0, analytic=analytic)
