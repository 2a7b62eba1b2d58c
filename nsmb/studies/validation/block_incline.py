"""``block-incline``: a box released at rest on an incline of angle ``theta_deg``.

Analytic answer (Coulomb, one coefficient ``mu``): it sticks for ``tan(theta) <= mu``;
otherwise it slides with ``a = g (sin(theta) - mu cos(theta))`` (no tipping for these
proportions). ``q = (x, y, phi)`` of the box centre; the incline passes through the origin.
"""

from __future__ import annotations

import math

import numpy as np

from nsmb.model import Box, Contact, HalfPlane, Model, RigidBody, State
from nsmb.studies.base import Scene, SceneSetup

DEFAULTS = {"mu": 0.5, "theta_deg": 20.0, "m": 1.0, "width": 0.2, "height": 0.1, "g": 9.81,
            "e": 0.0, "v0": 0.0}


def build(p: dict) -> SceneSetup:
    th = math.radians(p["theta_deg"])
    if not 0.0 <= p["theta_deg"] < 90.0:
        raise ValueError(f"theta_deg must lie in [0, 90), got {p['theta_deg']!r}")
    a, b = 0.5 * p["width"], 0.5 * p["height"]
    inertia = p["m"] * (p["width"] ** 2 + p["height"] ** 2) / 12.0
    block = RigidBody("block", p["m"], inertia, Box(a, b))
    plane = HalfPlane.incline("incline", th)
    model = Model(bodies=(block,), obstacles=(plane,),
                  contacts=(Contact("block", "incline", mu=p["mu"], e_N=p["e"]),),
                  gravity=(0.0, -p["g"]), name="block-incline")
    c = b * np.asarray(plane.normal)
    # v0 down the slope, direction (-cos θ, -sin θ); 0.0 - x keeps +0.0 for v0 = 0
    u0 = [0.0 - p["v0"] * math.cos(th), 0.0 - p["v0"] * math.sin(th), 0.0]
    return SceneSetup(model, State(0.0, [c[0], c[1], th], u0))


def analytic(p: dict, t: np.ndarray) -> dict[str, np.ndarray]:
    """``block.x``, ``block.y`` of the exact answer. From rest: at rest for ``tan θ <= μ``,
    else sliding down the incline with ``a = g (sin θ - μ cos θ)``. Launched down the slope
    at ``v0 > 0``: it slides with that ``a``; for ``a < 0`` it stops at ``t_s = v0 / |a|``,
    after ``v0² / (2 |a|)``, and stays (``tan θ < μ``)."""
    th = math.radians(p["theta_deg"])
    t = np.asarray(t, dtype=float)
    v0 = p["v0"]
    if v0 < 0.0:
        raise ValueError(f"analytic answer needs v0 >= 0 (down the slope), got {v0!r}")
    if v0 == 0.0:
        a = 0.0 if math.tan(th) <= p["mu"] else p["g"] * (math.sin(th) - p["mu"] * math.cos(th))
        s = 0.5 * a * t ** 2
    else:
        a = p["g"] * (math.sin(th) - p["mu"] * math.cos(th))
        ts = v0 / -a if a < 0.0 else np.inf
        tc = np.minimum(t, ts)
        s = v0 * tc + 0.5 * a * tc ** 2
    c = 0.5 * p["height"] * np.array([-math.sin(th), math.cos(th)])
    return {"block.x": c[0] - s * math.cos(th), "block.y": c[1] - s * math.sin(th)}


SCENE = Scene("block-incline", "box released on an incline (stick iff tan θ ≤ μ; v0: initial "
              "speed down the slope)", DEFAULTS,
              build, h=1e-3, t_final=1.0, analytic=analytic)
