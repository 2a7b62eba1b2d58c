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

DEFAULTS = {"e": 0.8, "h0": 1.0, "r": 0.1, "m": 1.0, "mu": 0.0, "g": 9.81, "v0": 0.0}


def build(p: dict) -> SceneSetup:
    """Ball of radius ``r``, mass ``m`` (solid sphere inertia 2/5 m r²), gap ``h0``, released
    with the vertical velocity ``v0`` (m/s, up positive; 0: dropped at rest)."""
    if p["h0"] < 0:
        raise ValueError(f"h0 must be >= 0, got {p['h0']!r}")
    ball = RigidBody("ball", p["m"], 0.4 * p["m"] * p["r"] ** 2, Disk(p["r"]))
    model = Model(bodies=(ball,), obstacles=(HalfPlane("ground"),),
                  contacts=(Contact("ball", "ground", mu=p["mu"], e_N=p["e"]),),
                  gravity=(0.0, -p["g"]), name="bouncing-ball")
    return SceneSetup(model, State(0.0, [0.0, p["h0"] + p["r"], 0.0], [0.0, p["v0"], 0.0]))


def analytic(p: dict, t: np.ndarray) -> dict[str, np.ndarray]:
    """Centre height ``ball.y(t)`` of the exact bouncing motion: flight from ``h0 + r`` with
    the upward velocity ``v0``, first impact at ``t_1 = (v0 + v_1)/g`` with the speed
    ``v_1 = sqrt(v0² + 2 g h0)``, each later flight ``2 e^k v_1 / g``, at rest on the ground
    from the Zeno time ``t_1 + 2 e v_1 / (g (1 - e))`` (``e < 1``)."""
    g, e, h0, r, v0 = p["g"], p["e"], p["h0"], p["r"], p["v0"]
    t = np.asarray(t, dtype=float)
    y = np.full(t.shape, r)
    if v0 == 0.0:
        t1 = np.sqrt(2.0 * h0 / g)
        v1 = g * t1
    else:
        v1 = np.sqrt(v0 * v0 + 2.0 * g * h0)
        t1 = (v0 + v1) / g
    fall = t <= t1
    y[fall] = r + h0 + v0 * t[fall] - 0.5 * g * t[fall] ** 2
    v, t_k = v1, t1
    while v > 1e-12 * v1 and e > 0.0:
        v *= e
        flight = 2.0 * v / g
        sel = (t > t_k) & (t <= t_k + flight)
        s = t[sel] - t_k
        y[sel] = r + v * s - 0.5 * g * s**2
        t_k += flight
    return {"ball.y": y}


SCENE = Scene("bouncing-ball", "ball dropped on the ground (apexes h0 e^2k; v0: initial "
              "upward velocity)", DEFAULTS, build,
              h=1e-4, t_final=10.0, analytic=analytic)
