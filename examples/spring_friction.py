"""A box on a rough floor tied to a wall by a linear spring: Coulomb-damped oscillation.

Run it like a built-in problem::

    nsmb run examples/spring_friction.py --out results/spring
    nsmb run examples/spring_friction.py --out results/spring --set mu=0.2 x0=0.15

The system: a box (mass ``m``) resting on a floor (a fixed half-plane, Coulomb friction
``mu``) is pulled back to ``x = 0`` by a spring of stiffness ``k``; it is released at rest at
``x = x0``. The spring is a force element of the model (:class:`nsmb.model.Spring`, rest
length 0, from the wall point ``(0, b)`` at the centre's height to the box's centre), so its
force ``-k (x, y - b)`` is part of the compiled smooth forces: no Python runs per step.

The answer it is checked against (the classic Coulomb-damped oscillator): while the box
slides, friction ``μ m g`` opposes the motion, so each half-swing is half a period of the
undamped spring, ``π sqrt(m / k)``, about a centre shifted by ``δ = μ m g / k`` against the
motion. The turning points are ``x_n = (-1)^n (x0 - 2 n δ)`` at ``t_n = n π sqrt(m / k)``,
and the box stops for good at the first turning point with ``|x_n| <= δ``, where static
friction holds it against the spring.
"""

from __future__ import annotations

import math

import numpy as np

from nsmb.model import WORLD, Box, Contact, HalfPlane, Model, RigidBody, Spring, State
from nsmb.studies.base import Scene, SceneSetup

#: every parameter with its default; ``--set key=value`` is parsed by the default's type
DEFAULTS = {"mu": 0.1, "k": 100.0, "m": 1.0, "x0": 0.1, "width": 0.1, "height": 0.05,
            "g": 9.81}


def build(p: dict) -> SceneSetup:
    """The box on the floor, released at rest at ``x0``, tied to the wall by the spring."""
    for key in ("k", "m"):
        if not p[key] > 0.0:
            raise ValueError(f"{key} must be > 0, got {p[key]!r}")
    a, b = 0.5 * p["width"], 0.5 * p["height"]
    box = RigidBody("box", p["m"], p["m"] * (p["width"] ** 2 + p["height"] ** 2) / 12.0,
                    Box(a, b))
    model = Model(bodies=(box,), obstacles=(HalfPlane("floor"),),
                  contacts=(Contact("box", "floor", mu=p["mu"]),),
                  forces=(Spring(WORLD, "box", a_point=(0.0, b), k=p["k"]),),
                  gravity=(0.0, -p["g"]), name="spring-friction")
    return SceneSetup(model, State(0.0, [p["x0"], b, 0.0], [0.0, 0.0, 0.0]))


def turning_points(p: dict) -> tuple[np.ndarray, np.ndarray]:
    """``(t_n, x_n)``: the times and positions where the box comes to rest, the last one
    being where it stays (``|x_n| <= δ``)."""
    delta = p["mu"] * p["m"] * p["g"] / p["k"]
    half = math.pi * math.sqrt(p["m"] / p["k"])
    ts, xs = [0.0], [p["x0"]]
    while abs(xs[-1]) > delta:
        n = len(xs)
        ts.append(n * half)
        xs.append((-1) ** n * (abs(p["x0"]) - 2 * n * delta) * math.copysign(1.0, p["x0"]))
    return np.array(ts), np.array(xs)


def analytic(p: dict, t: np.ndarray) -> dict[str, np.ndarray]:
    """``box.x`` of the exact answer: half cosines between the turning points, then at rest."""
    ts, xs = turning_points(p)
    delta = p["mu"] * p["m"] * p["g"] / p["k"]
    w = math.sqrt(p["k"] / p["m"])
    t = np.asarray(t, dtype=float)
    x = np.full_like(t, xs[-1])
    for n in range(len(ts) - 1):
        centre = math.copysign(delta, xs[n])  # friction shifts the centre toward x_n
        inside = (t >= ts[n]) & (t < ts[n + 1])
        x[inside] = centre + (xs[n] - centre) * np.cos(w * (t[inside] - ts[n]))
    return {"box.x": x}


SCENE = Scene("spring-friction", "box on a rough floor tied to a wall by a spring",
              DEFAULTS, build, h=1e-3, t_final=2.0, analytic=analytic)
