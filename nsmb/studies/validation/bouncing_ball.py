"""``bouncing-ball``: a ball dropped on the ground ``y = 0`` (validation problem).

Analytic answer (Newton restitution ``e``, drop gap ``h0``): apex gaps ``h0 e^{2k}``, first impact
at ``sqrt(2 h0 / g)``, rest (Zeno) time ``sqrt(2 h0/g) (1+e)/(1-e)`` (:func:`analytic`). The
same ball as ``benchmarks/peers/siconos_bouncing_ball.py`` and ``mujoco_bouncing_ball.py``
(r = 0.1 m, m = 1 kg, h0 = 1 m, e = 0.8).
"""

from __future__ import annotations

import numpy as np

from nsmb.model import Contact, Disk, HalfPlane, Model, RigidBody, State
from nsmb.studies.base import Scene, SceneSetup

DEFAULTS = {"e": 0.8, "h0": 1.0, "r": 0.1, "m": 1.0, "mu": 0.0, "g": 9.81}


def build(p: dict) -> SceneSetup:
    """Ball of radius ``r``, mass ``m`` (solid sphere inertia 2/5 m r²), gap ``h0``, at rest."""
    if p["h0"] < 0:
        raise ValueError(f"h0 must be >= 0, got {p['h0']!r}")
    ball = RigidBody("ball", p["m"], 0.4 * p["m"] * p["r"] ** 2, Disk(p["r"]))
    model = Model(bodies=(ball,), obstacles=(HalfPlane("ground"),),
                  contacts=(Contact("ball", "ground", mu=p["mu"], e_N=p["e"]),),
                  gravity=(0.0, -p["g"]), name="bouncing-ball")
    return SceneSetup(model, State(0.0, [0.0, p["h0"] + p["r"], 0.0], [0.0, 0.0, 0.0]))


def analytic(p: dict, t: np.ndarray) -> dict[str, np.ndarray]:
    """Centre height ``ball.y(t)`` of the exact bouncing motion: free fall from ``h0 + r``,
    impacts at ``t_k = t_1 (1 + 2 Σ_{j<k} e^j)``, each flight ``2 e^k v_1 / g``, at rest on the
    ground from the Zeno time ``t_1 (1 + e) / (1 - e)`` (``e < 1``)."""
    g, e, h0, r = p["g"], p["e"], p["h0"], p["r"]
    t = np.asarray(t, dtype=float)
    y = np.full(t.shape, r)
    t1 = np.sqrt(2.0 * h0 / g)
    fall = t <= t1
    y[fall] = r + h0 - 0.5 * g * t[fall] ** 2
    v, t_k = g * t1, t1
    while v > 1e-12 * g * t1 and e > 0.0:
        v *= e
        flight = 2.0 * v / g
        sel = (t > t_k) & (t <= t_k + flight)
        s = t[sel] - t_k
        y[sel] = r + v * s - 0.5 * g * s**2
        t_k += flight
    return {"ball.y": y}


SCENE = Scene("bouncing-ball", "ball dropped on the ground (apexes h0 e^2k)", DEFAULTS, build,
              h=1e-4, t_final=10.0, analytic=analytic)
