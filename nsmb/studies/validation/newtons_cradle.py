"""``newtons-cradle``: a row of ``n`` equal balls on a frictionless horizontal line, the first
moving at ``v0`` towards the others (no gravity in the plane of motion).

With ``e = 1``: touching balls (``gap = 0``) get, for ``n = 3``, the simultaneous-impact
Newton answer ``(-1/3, 2/3, 2/3) v0``; small gaps give the sequential answer ``(0, 0, 1) v0``.
"""

from __future__ import annotations

from nsmb.model import Contact, Disk, Model, RigidBody, State
from nsmb.studies.base import Scene, SceneSetup

DEFAULTS = {"n": 3, "e": 1.0, "gap": 0.0, "r": 0.05, "m": 1.0, "v0": 1.0}


def build(p: dict) -> SceneSetup:
    n = int(p["n"])
    if n < 2:
        raise ValueError(f"n must be >= 2, got {p['n']!r}")
    if p["gap"] < 0:
        raise ValueError(f"gap must be >= 0, got {p['gap']!r}")
    r, m = p["r"], p["m"]
    balls = tuple(RigidBody(f"ball{i}", m, 0.4 * m * r * r, Disk(r)) for i in range(n))
    contacts = tuple(Contact(f"ball{i + 1}", f"ball{i}", mu=0.0, e_N=p["e"])
                     for i in range(n - 1))
    model = Model(bodies=balls, contacts=contacts, gravity=(0.0, 0.0), name="newtons-cradle")
    q, u = [], []
    for i in range(n):
        q += [i * (2.0 * r + p["gap"]), 0.0, 0.0]
        u += [p["v0"] if i == 0 else 0.0, 0.0, 0.0]
    return SceneSetup(model, State(0.0, q, u))


SCENE = Scene("newtons-cradle", "row of equal balls, the first moving (e = 1: Newton's cradle)",
              DEFAULTS, build, h=1e-4, t_final=0.5)
