"""``bouncing-ball``: a ball dropped on the ground ``y = 0`` (validation problem).

Analytic answer (Newton restitution ``e``, drop gap ``h0``): apex gaps ``h0 e^{2k}``, first impact
at ``sqrt(2 h0 / g)``, rest (Zeno) time ``sqrt(2 h0/g) (1+e)/(1-e)``. Same ball as
``../shared/peers/siconos_bouncing_ball.py`` (r = 0.1 m, m = 1 kg, h0 = 1 m, e = 0.8).
"""

from __future__ import annotations

from nsmb.model import Contact, Disk, HalfPlane, Model, RigidBody, State
from nsmb.scenes.base import Scene, SceneSetup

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


SCENE = Scene("bouncing-ball", "ball dropped on the ground (apexes h0 e^2k)", DEFAULTS, build,
              h=1e-4, t_final=10.0)
