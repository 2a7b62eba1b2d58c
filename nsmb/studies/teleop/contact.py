"""Problem ``teleop-contact``: IMPACT teleoperation of an engine-simulated RR arm pushing a wall.

The slave is a planar RR arm (:func:`nsmb.robots.planar.planar_rr`, horizontal plane by default)
whose fingertip x coordinate is teleoperated; a wall normal to x stands ``gap0`` ahead of the tip,
either Kelvin–Voigt (``surface=compliant``: ``k_env``, ``d_env``, frictionless smooth force;
``surface=compliant-coulomb``: the same law as compliant rows of the step problem with Coulomb
friction ``mu``), rigid unilateral
(``surface=rigid``: Signorini + Newton impact, ``e_N``, ``mu``) or absent (``surface=none``,
free motion: the run then reproduces the linear loop, check 12). A tip servo makes the free
tip behave as the identified slave axis (4.55) (:mod:`nsmb.teleop.arm`); the master is the
simulated axis (4.54) following a single App. G stroke of ``stroke`` metres from ``t_start``
(the operator "presses" ``stroke − gap0`` into the wall).

Force wind-up: in contact the position error cannot vanish, IMPACT reads it as an
output disturbance and its integral-type absorption (A0(0) = 1) keeps raising the command, so the
contact force grows without bound on a rigid wall (on a compliant one until the penetration
absorbs the estimate). ``freeze_force`` (freeze d̂ while the measured force exceeds it) and
``dhat_max`` (|d̂| ≤ d̂_max) bound it; both are off by default (thesis reproduction).
"""

from __future__ import annotations

import math

import numpy as np

from nsmb.references import JerkLimitedProfile
from nsmb.teleop.arm import TeleopArmController
from nsmb.teleop.cases import (
    MASTER_IDENTIFIED,
    MASTER_NOMINAL_50,
    SLAVE_IDENTIFIED,
    SLAVE_NOMINAL_50,
)
from nsmb.teleop.simulate import TeleopConfig

NAME = "teleop-contact"

DEFAULTS: dict = {
    "surface": "compliant",  # compliant | compliant-coulomb | rigid | none
    "k_env": 2000.0,  # N/m (Kelvin–Voigt stiffness)
    "d_env": 20.0,  # N s/m
    "e_N": 0.0,
    "mu": 0.0,
    "gap0": 0.05,  # m, initial tip-to-wall distance
    "stroke": 0.1,  # m, operator stroke (App. G profile)
    "t_start": 0.5,
    "mode": "impact",  # impact | smith | plain
    "Td": 0.25,
    "L": -1.0,  # nominal one-way delay; < 0 → L = Td
    "eps": 0.045,
    "n": 3,
    "T0": 2.0,
    "nominal": "identified",  # identified | perturbed
    "freeze_force": 0.0,  # N; 0 = off
    "dhat_max": 0.0,  # m; 0 = off
    "Ts": 1e-3,
    "g": 0.0,  # gravity along −y (0: horizontal plane like the thesis's axis)
    "l1": 0.5,
    "l2": 0.5,
    "m1": 2.0,
    "m2": 1.5,
    "x0": 0.6,  # tip start (m)
    "y0": 0.3,
    "tip_radius": 0.01,
}


def _ik(l1: float, l2: float, x: float, y: float) -> tuple[float, float]:
    """Elbow-down inverse kinematics of the RR arm."""
    c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 < c2 < 1.0:
        raise ValueError(f"tip position ({x}, {y}) is out of reach of links {l1}, {l2}")
    q2 = -math.acos(c2)
    q1 = math.atan2(y, x) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    return q1, q2


def teleop_config(p: dict) -> TeleopConfig:
    """The teleoperation design of the scene (virtual slave = identified axis (4.55))."""
    if p["nominal"] == "identified":
        Mn, Sn = MASTER_IDENTIFIED, SLAVE_IDENTIFIED
    elif p["nominal"] == "perturbed":
        Mn, Sn = MASTER_NOMINAL_50, SLAVE_NOMINAL_50
    else:
        raise ValueError(f"nominal must be identified or perturbed, got {p['nominal']!r}")
    L = p["Td"] if p["L"] < 0 else p["L"]
    return TeleopConfig(MASTER_IDENTIFIED, SLAVE_IDENTIFIED, Mn, Sn, eps=p["eps"], Ts=p["Ts"],
                        T1=p["Td"], T2=p["Td"], L=L, mode=p["mode"], A0=(1.0,), n=int(p["n"]),
                        T0=p["T0"], dhat_max=p["dhat_max"] if p["dhat_max"] > 0 else np.inf)


def reference(p: dict):
    """Operator reference ``t -> (q, q̇, q̈)``: one App. G stroke (deviation coordinates)."""
    prof = JerkLimitedProfile(p["t_start"], 0.0, p["stroke"], 0.05, 0.05, 10.0)

    def qref(t: float):
        q, v, a, _ = prof.evaluate(t)
        return float(q), float(v), float(a)

    return qref


SURFACES = ("compliant", "compliant-coulomb", "rigid", "none")


def build(p: dict):
    """Engine model, initial state and the teleoperation controller."""
    from nsmb.model import ChainBody, CompliantContact, Contact, HalfPlane, Model, State
    from nsmb.robots.planar import planar_rr
    from nsmb.studies.base import SceneSetup

    if p["surface"] not in SURFACES:
        raise ValueError(f"surface must be one of {SURFACES}, got {p['surface']!r}")
    if p["surface"] == "compliant" and p["mu"] != 0.0:
        raise ValueError(f"mu={p['mu']!r} has no effect on surface='compliant' (a frictionless "
                         "smooth force); use surface='compliant-coulomb' for a frictional wall")
    if not p["gap0"] > 0:
        raise ValueError(f"gap0 must be positive, got {p['gap0']!r}")
    chain = planar_rr(p["l1"], p["l2"], p["m1"], p["m2"], gravity=p["g"])
    arm = ChainBody("arm", chain, tip_radius=p["tip_radius"])
    x_wall = p["x0"] + p["gap0"] + p["tip_radius"]
    wall = HalfPlane("wall", (x_wall, 0.0), (-1.0, 0.0))
    contacts, compliant = (), ()
    if p["surface"] == "rigid":
        contacts = (Contact("arm", "wall", mu=p["mu"], e_N=p["e_N"]),)
    elif p["surface"] == "compliant":
        compliant = (CompliantContact("arm", "wall", k=p["k_env"], d=p["d_env"]),)
    elif p["surface"] == "compliant-coulomb":
        contacts = (Contact("arm", "wall", mu=p["mu"], k=p["k_env"], d=p["d_env"]),)
    model = Model(bodies=(arm,), obstacles=(wall,), contacts=contacts, compliant=compliant,
                  gravity=(0.0, -p["g"]), name=NAME)
    q0 = _ik(p["l1"], p["l2"], p["x0"], p["y0"])
    cfg = teleop_config(p)

    if p["surface"] in ("rigid", "compliant-coulomb"):
        def force(s):
            return float(np.sum(s.Lambda_N)) / s.h if s.h > 0 else 0.0
    elif p["surface"] == "compliant":
        def force(s):
            return float(np.sum(s.extra.get("kv_force", 0.0)))
    else:
        def force(s):
            return 0.0

    ctrl = TeleopArmController(cfg, chain, p["x0"], p["y0"], reference(p), force,
                               gravity=p["g"],
                               freeze_force=p["freeze_force"] if p["freeze_force"] > 0 else np.inf)
    return SceneSetup(model, State(0.0, list(q0), [0.0, 0.0]), ctrl)


def summarize(ctrl: TeleopArmController, p: dict) -> dict:
    """Contact force, estimate and tracking at the end of the run (per-sample log)."""
    a = ctrl.arrays()
    t = a["t"]
    last = t >= t[-1] - 1.0
    wall = p["gap0"]
    return {
        "final_contact_force_N": float(np.mean(a["f_e"][last])),
        "max_contact_force_N": float(np.max(a["f_e"])),
        "final_dhat_m": float(a["dhat"][-1]),
        "final_command_v_m": float(a["v"][-1]),
        "final_slave_position_m": float(a["qs"][-1]),
        "wall_position_m": wall,
        "penetration_m": float(max(0.0, a["qs"][-1] - wall)),
        "force_growth_N_per_s_last_s": float(np.polyfit(t[last], a["f_e"][last], 1)[0])
        if last.sum() > 2 else 0.0,
        "frozen_fraction": float(np.mean(a["frozen"])),
    }


def load_controller_kernels(setup, h: float, *, progress: bool = False) -> float:
    """Load (or compile) the compiled kernels of the scene's controller before the engine's
    timed loop; returns the seconds it took.

    The controller runs in Python at every engine step and calls numba kernels (the tip
    servo, the planar kinematics, the IMPACT master, the slave law, the master device). One
    call on the initial state, at the first step's midpoint, loads every one of them; the
    controller is then reset, so the run starts from the same state as without the call.
    Without it the first engine step would load them inside the timed loop.
    """
    from nsmb.control.base import Sensors
    from nsmb.progress import COMPILE_MESSAGE, Ticker

    nc = len(setup.model.contacts)
    sensors = Sensors(Lambda_N=np.zeros(nc), Lambda_T=np.zeros(nc), g_N=np.zeros(nc), h=h)
    with Ticker(COMPILE_MESSAGE, enabled=progress) as tk:
        setup.controller(0.5 * h, setup.state0.q.copy(), setup.state0.u.copy(), sensors)
    setup.controller.reset()
    return tk.seconds


def run(params: dict, *, h: float = 5e-4, t_final: float = 15.0, solver: str = "prox",
        progress: bool = False):
    """Simulate the scene; the trajectory also writes the contact figure, ``summary.json`` and
    the controller's per-sample log (``teleop_runs.npz``).

    ``compile_s`` sums the load of the controller's kernels
    (:func:`load_controller_kernels`, also ``controller_compile_s``) and the engine's."""
    from nsmb.simulate import simulate
    from nsmb.studies.teleop.trajectory import make_trajectory
    from nsmb.teleop.plots import contact_figure

    p = dict(DEFAULTS)
    p.update(params)
    steps = p["Ts"] / h
    if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
        raise ValueError(f"the step h={h} must divide the controller sample Ts={p['Ts']}")
    setup = build(p)
    ctrl_s = load_controller_kernels(setup, h, progress=progress)
    traj = simulate(setup.model, setup.state0, h=h, t_final=t_final,
                    controller=setup.controller, solver=solver, progress=progress)
    log = setup.controller.arrays()
    summary = summarize(setup.controller, p)
    fig = contact_figure({p["mode"]: log}, p["gap0"],
                         f"{NAME}: {p['surface']} wall, {p['mode']}, Td={p['Td']} s")
    return make_trajectory(None, None, None, base=traj, figures={"contact": fig},
                           summary=summary, signals={f"log/{k}": v for k, v in log.items()},
                           metadata={"controller_compile_s": ctrl_s,
                                     "compile_s": ctrl_s + traj.metadata["compile_s"]})


def _scene():
    from nsmb.studies.base import Scene

    return Scene(NAME, "IMPACT teleoperation of a simulated RR arm pushing a wall (force wind-up)",
                 DEFAULTS, run=run, h=5e-4, t_final=15.0)


SCENE = _scene()
