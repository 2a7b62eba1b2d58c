"""The direct-drive RRR arm and the whiteboard of thesis §2.8 on the spatial engine.

Geometry. The thesis does not reproduce the arm's kinematic model (it cites its ref. [81]);
it states three configurations and their end-effector positions (§2.8.2):

=========  ==========================  ===========================
name       ``θ`` (rad)                 ``p_e`` (m)
=========  ==========================  ===========================
``θ_A``    ``(3π/2, −π/2, 0)``         ``(−0.2615, 0, −0.0585)``
``θ_B``    ``(3π/2, π/6, −2π/3)``      ``(−0.2615, −0.1732, 0.2415)``
``θ_C``    ``(3π/2, π/6, −π/2)``       ``(−0.2615, −0.3825, 0.2976)``
=========  ==========================  ===========================

All three fit a waist joint about the vertical followed by a planar shoulder–elbow pair
whose plane is offset sideways from the waist axis:
``ρ = L2 cos θ2 + L3 cos(θ2 + θ3)``, ``p_z = z0 + L2 sin θ2 + L3 sin(θ2 + θ3)``,
``p_x = ρ cos θ1 + d sin θ1``, ``p_y = ρ sin θ1 − d cos θ1`` with ``L2 = 0.200`` m,
``L3 = 0.4186`` m, ``z0 = 0.5601`` m and the lateral offset ``d = 0.2615`` m. The chain below
realises exactly this map (:func:`rrr_arm`; the test checks the three rows to 1e-4 m). The
sign convention of ``θ1`` cannot be checked from the three rows (all have ``θ1 = 3π/2``);
this one has the waist's positive rotation counter-clockwise seen from above.

Inertia. The masses and inertias of ref. [81] are not in the thesis either. The values of
:data:`LINK_MASSES` etc. are chosen for a direct-drive arm of this size: each distal motor
is a mass on its parent link (the elbow motor at the end of link 2), link 3 is an aluminium
arm carrying the F/T sensor and the probe. With them, the gravity torque of joint 2 is at
most 17.9 N m (arm stretched horizontally) and that of joint 3 at most 5.1 N m, below the
nominal torques 60, 30 and 15 N m of the Dynaserv DM motors (§2.8.1); along the
experiment's moves (2.110) the inverse-dynamics torques stay below 60 % of the limits
(``tests/studies/test_rrr_whiteboard.py``).

Environment. The whiteboard is the plane ``y = −a4``, ``a4 = 0.426`` m (§2.8.1,
``a = (0, 1, 0, 0.426)``), with outward normal ``+e_y``. The probe (an aluminium cylinder with
a ball tip, App. C) is a sphere of radius :data:`PROBE_RADIUS` whose centre is the
end-effector point ``p_e`` (the thesis gives no tip radius). The contact is a rigid
Signorini–Coulomb :class:`nsmb.spatial.PointContact` with friction coefficient ``mu``, or,
with a finite stiffness, the compliant (Kelvin–Voigt) variant of the same class, which keeps
the Coulomb friction.

Joint friction. The thesis reports stick-slip joint friction (§2.8.1) without values, and an
approach to the board that took about 1.2 s where the frictionless closed loop needs about
0.14 s: friction dominated it. Each joint carries a set-valued Coulomb row
``−τ_f,i ∈ τ_c,i Sign(θ̇_i)`` (:attr:`nsmb.spatial.SpatialModel.joint_coulomb`), default
:data:`JOINT_FRICTION` = (6, 4, 2) N m, 10–13 % of the nominal torques. The levels are chosen
against that report: FT-HIC's free-space push at ``θ_C`` (``f_d,n = −10`` N) asks for the
joint torques ``M̂ 𝕁⁻¹ u ≈ (4.9, −2.4, 2.6)`` N m, about the size of these levels, so joint 1
sticks, joints 2 and 3 slide against their friction with little net torque left, and the
probe takes about 1 s to reach the board (``docs/rrr-whiteboard.md``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.robots import SerialChain
from nsmb.spatial import SpatialModel

Array = NDArray[np.float64]

__all__ = [
    "A4", "CONFIGURATIONS", "D_LATERAL", "JOINT_FRICTION", "L2", "L3", "LINK_MASSES",
    "PROBE_RADIUS", "STATED_POSITIONS", "TORQUE_LIMITS", "Z0", "planar_elbow_position",
    "rrr_arm", "whiteboard_model",
]

#: shoulder–elbow and elbow–probe lengths, shoulder height, lateral offset (m) (§2.8.2 fit)
L2, L3, Z0, D_LATERAL = 0.200, 0.4186, 0.5601, 0.2615
#: whiteboard plane ``y = −A4`` (m), §2.8.1
A4 = 0.426
#: probe ball radius (m): not given by the thesis; a 5 mm ball
PROBE_RADIUS = 0.005
#: nominal torques of the three Dynaserv DM motors (N m), §2.8.1
TORQUE_LIMITS = (60.0, 30.0, 15.0)
#: default set-valued Coulomb level per joint (N m): chosen (module docstring), the thesis
#: gives none
JOINT_FRICTION = (6.0, 4.0, 2.0)

_PI = math.pi
#: the known configurations of §2.8.2
CONFIGURATIONS = {
    "A": (1.5 * _PI, -0.5 * _PI, 0.0),
    "B": (1.5 * _PI, _PI / 6.0, -2.0 * _PI / 3.0),
    "C": (1.5 * _PI, _PI / 6.0, -0.5 * _PI),
}
#: the end-effector positions the thesis states for them (m)
STATED_POSITIONS = {
    "A": (-0.2615, 0.0, -0.0585),
    "B": (-0.2615, -0.1732, 0.2415),
    "C": (-0.2615, -0.3825, 0.2976),
}

#: link masses (kg): waist link with the shoulder motor, upper arm with the elbow motor,
#: forearm with sensor and probe (chosen, see the module docstring)
LINK_MASSES = (8.0, 6.0, 2.0)
#: centres of mass in the link frames (m)
LINK_COM = ((0.0, -0.13, 0.0), (0.15, 0.0, 0.0), (0.26, 0.0, 0.0))
#: centroidal inertia diagonals in the link frames (kg m²)
LINK_INERTIA = ((0.06, 0.06, 0.05), (0.012, 0.04, 0.04), (0.002, 0.03, 0.03))
#: rotor inertias of the direct-drive motors (kg m²), on M's diagonal
ARMATURE = (0.03, 0.012, 0.004)


def planar_elbow_position(theta: ArrayLike) -> Array:
    """``p_e(θ)`` of the planar-elbow fit (the map the chain must reproduce), m.

    Parameters
    ----------
    theta : array_like (3,)
        Joint angles (rad).
    """
    t1, t2, t3 = (float(x) for x in np.asarray(theta, dtype=np.float64).reshape(3))
    rho = L2 * math.cos(t2) + L3 * math.cos(t2 + t3)
    return np.array([rho * math.cos(t1) + D_LATERAL * math.sin(t1),
                     rho * math.sin(t1) - D_LATERAL * math.cos(t1),
                     Z0 + L2 * math.sin(t2) + L3 * math.sin(t2 + t3)])


def _translation(x: float, y: float, z: float) -> Array:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def rrr_arm(*, masses: ArrayLike = LINK_MASSES, name: str = "rrr") -> SerialChain:
    """The RRR arm as a :class:`~nsmb.robots.SerialChain` given by joint placements.

    Joint 1 (waist) turns about the world ``z`` axis at height ``Z0``; joint 2 (shoulder) sits
    ``D_LATERAL`` along the waist link's ``−y`` and turns about ``−y``, so that positive
    ``θ2`` raises the arm; joint 3 (elbow) is ``L2`` along link 2's ``x``, parallel to joint 2;
    the tool frame (the probe ball's centre, ``p_e``) is ``L3`` along link 3's ``x``. No joint
    friction is attached to the chain: the set-valued rows live on the model
    (:func:`whiteboard_model`).

    Parameters
    ----------
    masses : array_like (3,)
        Link masses (kg), default :data:`LINK_MASSES` (a perturbed controller model may
        change them).
    name : str
        Label.
    """
    m = np.asarray(masses, dtype=np.float64)
    if m.shape != (3,) or not np.all(np.isfinite(m)) or np.any(m <= 0):
        raise ValueError(f"masses must be 3 finite numbers > 0, got {masses!r}")
    placements = np.stack([_translation(0.0, 0.0, Z0), _translation(0.0, -D_LATERAL, 0.0),
                           _translation(L2, 0.0, 0.0)])
    axes = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [0.0, -1.0, 0.0]])
    return SerialChain.from_placements(
        placements, axes, ("revolute",) * 3, masses=m, com=np.array(LINK_COM),
        inertia=np.array(LINK_INERTIA), armature=np.array(ARMATURE),
        tool=_translation(L3, 0.0, 0.0), torque_limits=np.array(TORQUE_LIMITS),
        configurations={k: np.array(v) for k, v in CONFIGURATIONS.items()}, name=name)


def whiteboard_model(*, mu: float = 0.2, joint_friction: ArrayLike | float = JOINT_FRICTION,
                     stiffness: float = math.inf, damping: float = 0.0,
                     probe_radius: float = PROBE_RADIUS, chain: SerialChain | None = None
                     ) -> SpatialModel:
    """The arm, the probe and the whiteboard as a :class:`nsmb.spatial.SpatialModel`.

    Parameters
    ----------
    mu : float
        Coulomb coefficient of the probe on the whiteboard (``>= 0``).
    joint_friction : float or array_like (3,)
        Set-valued Coulomb bound per joint (N m, ``>= 0``; a scalar is used for all three).
        ``0`` removes the rows.
    stiffness, damping : float
        ``math.inf`` (default): rigid contact (then ``damping`` must be 0). Finite: the
        compliant Kelvin–Voigt normal law (3.119) with this stiffness (N/m) and damping
        (N s/m).
    probe_radius : float
        Probe ball radius (m), ``>= 0``.
    chain : SerialChain, optional
        The arm (default :func:`rrr_arm`).

    Raises
    ------
    ValueError
        Naming the parameter: ``mu < 0``, a negative or non-finite joint friction, a
        non-positive stiffness, a negative damping or damping on a rigid contact.
    """
    from nsmb.spatial import Frame, PointContact

    mu = float(mu)
    if not (math.isfinite(mu) and mu >= 0.0):
        raise ValueError(f"mu must be a finite number >= 0, got {mu!r}")
    jf = np.broadcast_to(np.asarray(joint_friction, dtype=np.float64), (3,)).astype(float)
    if not np.all(np.isfinite(jf)) or np.any(jf < 0.0):
        raise ValueError(f"joint_friction must be finite and >= 0 (N m), got {joint_friction!r}")
    try:
        stiffness, damping = float(stiffness), float(damping)
    except (TypeError, ValueError):
        raise ValueError(f"stiffness and damping must be numbers, got {stiffness!r}, "
                         f"{damping!r}") from None
    if not stiffness > 0.0:
        raise ValueError(f"stiffness must be > 0 (inf for a rigid contact), got {stiffness!r}")
    if not (math.isfinite(damping) and damping >= 0.0):
        raise ValueError(f"damping must be a finite number >= 0, got {damping!r}")
    if math.isinf(stiffness) and damping != 0.0:
        raise ValueError(f"damping must be 0 for a rigid contact (stiffness = inf), "
                         f"got {damping!r}")
    chain = rrr_arm() if chain is None else chain
    probe = PointContact(Frame.chain(0), probe_radius, (0.0, -A4, 0.0), (0.0, 1.0, 0.0),
                         mu=mu, k=stiffness, d=damping, name="probe/whiteboard")
    jc = (tuple(float(x) for x in jf),) if np.any(jf > 0.0) else ()
    return SpatialModel(chains=(chain,), contacts=(probe,), gravity=chain.gravity,
                        name="rrr+whiteboard", joint_coulomb=jc)
