"""Ready-made arms: the Puma 560 (Corke's model, for ch. 2) and the fixed-grasp 6R pair (a
project proposal: the thesis gives no arm data for §3.4.1)."""

from __future__ import annotations

import numpy as np

from nsmb.robots.friction import JointFriction
from nsmb.robots.serial import SerialChain

__all__ = ["puma560", "PUMA560_TORQUE_LIMITS", "PUMA560_CONFIGURATIONS", "coop_arm",
           "coop_arm_pair", "perturb"]

_PI2 = np.pi / 2

#: Widely quoted Puma 560 actuator limits (N m) (not checked against [9]).
PUMA560_TORQUE_LIMITS = np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])

# Corke's mdl_puma560 (standard DH): per joint
# d, a, alpha, m, r_c, (Ixx, Iyy, Izz), J_m, G, B, Tc+, Tc-
_PUMA = [
    (0.0, 0.0, _PI2, 0.0, (0.0, 0.0, 0.0), (0.0, 0.35, 0.0),
     2.0e-4, -62.6111, 1.48e-3, 0.395, -0.435),
    (0.0, 0.4318, 0.0, 17.4, (-0.3638, 0.006, 0.2275), (0.13, 0.524, 0.539),
     2.0e-4, 107.815, 8.17e-4, 0.126, -0.071),
    (0.15005, 0.0203, -_PI2, 4.8, (-0.0203, -0.0141, 0.070), (0.066, 0.086, 0.0125),
     2.0e-4, -53.7063, 1.38e-3, 0.132, -0.105),
    (0.4318, 0.0, _PI2, 0.82, (0.0, 0.019, 0.0), (1.8e-3, 1.3e-3, 1.8e-3),
     3.3e-5, 76.0364, 7.12e-5, 0.0112, -0.0169),
    (0.0, 0.0, -_PI2, 0.34, (0.0, 0.0, 0.0), (3e-4, 4e-4, 3e-4),
     3.3e-5, 71.923, 8.26e-5, 0.00926, -0.0145),
    (0.0, 0.0, 0.0, 0.09, (0.0, 0.0, 0.032), (1.5e-4, 1.5e-4, 4e-5),
     3.3e-5, 76.686, 3.67e-5, 0.00396, -0.0105),
]

#: Named Puma configurations (rad): Corke's qz/qr/qs/qn and the Study-1 start
#: (this project's inverse-kinematics branch; the thesis gives only the start pose).
PUMA560_CONFIGURATIONS = {
    "qz": np.zeros(6),                                  # zero angles, "L"-shaped pose
    "qr": np.array([0.0, _PI2, -_PI2, 0.0, 0.0, 0.0]),  # "ready": arm straight up
    "qs": np.array([0.0, 0.0, -_PI2, 0.0, 0.0, 0.0]),   # "stretch": arm horizontal
    "qn": np.array([0.0, np.pi / 4, np.pi, 0.0, np.pi / 4, 0.0]),  # "nominal": a dextrous pose
    # the IK branch (chosen here) for study 1's p_e(0) = (0.17, -0.55, 0.014),
    # q_e(0) = (-.5, .5, .5, .5)
    "study1": np.deg2rad([-57.7154, 51.4345, -187.2161, 41.3979, -126.1273, 27.4630]),
}


def puma560(*, friction: bool = True, smoothing: float = 0.0, offset_at_rest: bool = True,
            armature: bool = True, name: str = "puma560") -> SerialChain:
    """The Puma 560 of Corke's ``mdl_puma560`` (standard DH).

    Link masses, centres of mass and inertias are Armstrong, Khatib & Burdick (1986) via
    Corke & Armstrong-Hélouvry (1994), as in Corke's toolbox. Gravity ``-9.81 e_z``,
    base at the origin, tool = frame 6.

    Parameters
    ----------
    friction : bool
        Attach the joint-side friction of the thesis form:
        ``tau_cou1 = |G| (Tc+ - Tc-)/2``, ``tau_cou2 = |G| (Tc+ + Tc-)/2``, ``tau_visc = B G²``.
    smoothing : float
        ``alpha`` of the smooth signum ``tanh(alpha v)``; ``0`` = exact signum (thesis).
    offset_at_rest : bool
        Thesis form (offset also at rest) or Corke's zero-at-rest variant.
    armature : bool
        Add ``J_m G²`` to ``M``'s diagonal (Corke's convention; spec: part of plant and model).

    Notes
    -----
    The published set is lumped: link 1 has zero mass and only ``I_yy`` (its only effective
    moment), and link 3's moments violate the triangle inequality
    (0.066 + 0.0125 < 0.086). The model is therefore built with ``inertia_check="psd"``.
    Torque limits: :data:`PUMA560_TORQUE_LIMITS`; named configurations
    ``qz, qr, qs, qn, study1``. The shoulder height is ``d_1 = 0`` (base frame at the
    shoulder, as in MATLAB ``mdl_puma560``); some roboticstoolbox-python versions
    use ``d_1 = 0.672`` (mounting surface to shoulder), which would move every Cartesian
    position by 0.672 m in ``z``.
    """
    rows = np.array([[r[0], r[1], r[2], r[3]] for r in _PUMA])
    Jm = np.array([r[6] for r in _PUMA])
    G = np.array([r[7] for r in _PUMA])
    B = np.array([r[8] for r in _PUMA])
    tcp = np.array([r[9] for r in _PUMA])
    tcm = np.array([r[10] for r in _PUMA])
    fr = None
    if friction:
        fr = JointFriction(viscous=B * G**2, coulomb=np.abs(G) * (tcp - tcm) / 2,
                           offset=np.abs(G) * (tcp + tcm) / 2, smoothing=smoothing,
                           offset_at_rest=offset_at_rest)
    return SerialChain(
        a=rows[:, 1], alpha=rows[:, 2], d=rows[:, 0], masses=rows[:, 3],
        com=np.array([r[4] for r in _PUMA]), inertia=np.array([r[5] for r in _PUMA]),
        convention="standard", armature=Jm * G**2 if armature else None, friction=fr,
        torque_limits=PUMA560_TORQUE_LIMITS, configurations=PUMA560_CONFIGURATIONS,
        inertia_check="psd", name=name)


# proposal (the thesis gives no data): anthropomorphic arm, spherical wrist, standard DH
_COOP_A = [0.0, 0.30, 0.0, 0.0, 0.0, 0.0]
_COOP_ALPHA = [_PI2, 0.0, _PI2, -_PI2, _PI2, 0.0]
_COOP_D = [0.0, 0.0, 0.0, 0.28, 0.0, 0.10]
_COOP_M = [1.0, 2.0, 0.5, 1.5, 0.3, 0.5]
_COOP_COM = [(0, 0, 0), (-0.15, 0, 0), (0, 0, 0), (0, 0.14, 0), (0, 0, 0), (0, 0, -0.05)]
_COOP_I = [(0.002, 0.002, 0.002), (0.001, 0.015, 0.015), (0.001, 0.001, 0.001),
           (0.0098, 0.0005, 0.0098), (5e-4, 5e-4, 5e-4), (6e-4, 6e-4, 3e-4)]
#: Initial joints of the tilted grasp, arm 1; arm 2 mirrors q1, q4, q6.
COOP_Q0_TILTED = np.array([0.532039, 0.720918, -0.019059, -1.395765, 0.965561, -2.398490])
COOP_Q0_UNTILTED = np.array([0.519146, 0.63694, -0.020239, -1.13458, 1.279765, -2.589831])
_MIRROR = np.array([-1.0, 1.0, 1.0, -1.0, 1.0, -1.0])


def coop_arm(index: int = 1, *, base: tuple[float, float, float] | None = None,
             name: str | None = None) -> SerialChain:
    """One arm of the fixed-grasp pair (a project proposal: the thesis gives no
    arm data).

    Parameters
    ----------
    index : {1, 2}
        Arm 1 sits at ``(0, -0.40, 0.60)``, arm 2 at ``(0, +0.40, 0.60)``; base axes = world
        axes; frame 6 is the grasp frame. Named configurations ``q0`` (tilted grasp, the
        default) and ``q0_untilted`` are mirrored for arm 2.
    base : tuple, optional
        Override the base position.
    """
    if index not in (1, 2):
        raise ValueError(f"index must be 1 or 2, got {index!r}")
    if base is None:
        base = (0.0, -0.40 if index == 1 else 0.40, 0.60)
    T = np.eye(4)
    T[:3, 3] = base
    sign = np.ones(6) if index == 1 else _MIRROR
    confs = {"qz": np.zeros(6), "q0": sign * COOP_Q0_TILTED,
             "q0_untilted": sign * COOP_Q0_UNTILTED}
    return SerialChain(a=_COOP_A, alpha=_COOP_ALPHA, d=_COOP_D, masses=_COOP_M,
                       com=np.array(_COOP_COM, dtype=float),
                       inertia=np.array(_COOP_I, dtype=float), base=T,
                       configurations=confs, name=name or f"coop_arm_{index}")


def coop_arm_pair() -> tuple[SerialChain, SerialChain]:
    """The two identical 6R arms of the fixed grasp, bases ``(0, ∓0.40, 0.60)``."""
    return coop_arm(1), coop_arm(2)


def perturb(model: SerialChain, rng: np.random.Generator | None = None, spread: float = 0.5, *,
            scale: float | None = None, com: bool = True) -> SerialChain:
    """Controller-side model with uncertain link parameters (the thesis's "50 %
    uncertainty").

    Each link's mass, each component of its centre of mass (if ``com``) and its inertia
    tensor are multiplied by independent factors ``s ~ U[1 - spread, 1 + spread]`` drawn
    from ``rng``; ``scale`` instead uses one deterministic factor for all (e.g. ``1.5``, the
    regression mode). Armature, friction and kinematics are not perturbed.

    Parameters
    ----------
    model : SerialChain
        The nominal (plant) model; it is not modified.
    rng : numpy.random.Generator, optional
        Seeded generator (required unless ``scale`` is given).
    spread : float
        Half-width of the uniform factor interval, in ``[0, 1)``.
    scale : float, optional
        Deterministic factor (``> 0``) replacing the random draws.
    com : bool
        Also perturb the centre-of-mass components (Corke's ``perturb`` does not).
    """
    n = model.n
    if scale is not None:
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"scale must be finite and > 0, got {scale!r}")
        fm = np.full(n, float(scale))
        fc = np.full((n, 3), float(scale))
        fi = np.full(n, float(scale))
    else:
        if rng is None or not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {rng!r}")
        if not (0.0 <= spread < 1.0):
            raise ValueError(f"spread must be in [0, 1), got {spread!r}")
        fm = rng.uniform(1 - spread, 1 + spread, n)
        fc = rng.uniform(1 - spread, 1 + spread, (n, 3))
        fi = rng.uniform(1 - spread, 1 + spread, n)
    return model.replace(masses=model.masses * fm,
                         com=model.com * fc if com else model.com,
                         inertia=model.inertia * fi[:, None, None],
                         name=f"{model.name}_perturbed")
