"""``disk-incline``: a uniform disk released at rest on an incline of angle ``theta_deg``.

Analytic answer: for ``tan(theta) <= 3 mu`` it rolls without slipping, ``a = (2/3) g sin(theta)``;
otherwise it slides and spins, ``a = g (sin(theta) - mu cos(theta))``,
``dω/dt = 2 mu g cos(theta) / r``.
"""

from __future__ import annotations

import math

import numpy as np

from nsmb.model import Contact, Disk, HalfPlane, Model, RigidBody, State
from nsmb.studies.base import Scene, SceneSetup

DEFAULTS = {"mu": 0.3, "theta_deg": 30.0, "r": 0.1, "m": 1.0, "e": 0.0, "g": 9.81, "v0": 0.0}


def build(p: dict) -> SceneSetup:
    th = math.radians(p["theta_deg"])
    if not 0.0 <= p["theta_deg"] < 90.0:
        raise ValueError(f"theta_deg must lie in [0, 90), got {p['theta_deg']!r}")
    disk = RigidBody("disk", p["m"], 0.5 * p["m"] * p["r"] ** 2, Disk(p["r"]))
    plane = HalfPlane.incline("incline", th)
    model = Model(bodies=(disk,), obstacles=(plane,),
                  contacts=(Contact("disk", "incline", mu=p["mu"], e_N=p["e"]),),
                  gravity=(0.0, -p["g"]), name="disk-incline")
    c = p["r"] * np.asarray(plane.normal)
    # rolling down the slope at v0 (direction (-cos θ, -sin θ), φ' = v0 / r); 0.0 - x keeps
    # +0.0 for v0 = 0
    u0 = [0.0 - p["v0"] * math.cos(th), 0.0 - p["v0"] * math.sin(th), p["v0"] / p["r"]]
    return SceneSetup(model, State(0.0, [c[0], c[1], 0.0], u0))


def analytic(p: dict, t: np.ndarray) -> dict[str, np.ndarray]:
    """``disk.x``, ``disk.y``, ``disk.phi`` of the exact answer, started rolling at ``v0``
    down the slope (0: from rest): rolling without slipping (``a = 2/3 g sin θ``,
    ``φ = s / r``) for ``tan θ <= 3 μ``, else sliding with ``a = g (sin θ - μ cos θ)`` and
    spinning up at ``2 μ g cos θ / r`` (the slip ``v - r φ'`` grows from 0, so friction
    stays kinetic)."""
    th, r, g, mu, v0 = math.radians(p["theta_deg"]), p["r"], p["g"], p["mu"], p["v0"]
    t = np.asarray(t, dtype=float)
    if math.tan(th) <= 3.0 * mu:
        a = 2.0 / 3.0 * g * math.sin(th)
        s = 0.5 * a * t**2 if v0 == 0.0 else v0 * t + 0.5 * a * t**2
        phi = s / r
    else:
        s = 0.5 * g * (math.sin(th) - mu * math.cos(th)) * t**2
        phi = mu * g * math.cos(th) / r * t**2
        if v0 != 0.0:
            s = s + v0 * t
            phi = phi + v0 / r * t
    c = r * np.array([-math.sin(th), math.cos(th)])
    return {"disk.x": c[0] - s * math.cos(th), "disk.y": c[1] - s * math.sin(th), "disk.phi": phi}


SCENE = Scene("disk-incline", "uniform disk on an incline (rolls iff tan θ ≤ 3μ; v0: initial "
              "rolling speed down the slope)", DEFAULTS,
              build, h=1e-3, t_final=1.0, analytic=analytic)
