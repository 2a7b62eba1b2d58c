"""Parameters and grasp geometry of the non-fixed grasp (thesis §3.2.2, §3.4.2, App. F).

Two planar RR manipulators hang from a ceiling (y = 0, y up, gravity along −y) and hold
a disk through two unilateral frictional fingertip contacts. The thesis gives the
structure, the time step, the solver tolerance and the restitution coefficients but no
dimensions or masses; every number it omits is a named, settable field of
:class:`GraspParams` with a proposed default (docs/nonfixed-grasp.md lists them).
Provenance is recorded per field in :data:`PROVENANCE`: ``T`` stated in the
thesis, ``P`` a project proposal (the thesis is silent).

Coordinates: ``q = [θ11, θ12, x_o, y_o, φ_o, θ31, θ32]``, link-1 angle
absolute from +x, link-2 angle relative.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import numpy as np
from numpy.typing import NDArray

#: Provenance of each parameter: "T" = thesis, "P" = proposal (thesis silent),
#: "I" = inferred from the thesis where it is ambiguous.
PROVENANCE: dict[str, str] = {
    "l1": "P", "l2": "P", "m1": "P", "m2": "P", "lc1": "P", "lc2": "P", "I1": "P", "I2": "P",
    "base1_x": "P", "base1_y": "P", "base3_x": "P", "base3_y": "P",
    "m_o": "P", "R": "P", "J_o": "P", "r_f": "P", "mu": "P",
    "e_N": "T", "e_T": "T", "Kp": "P", "Kd": "P", "g": "P",
    "h": "T", "tol": "T", "t_final": "P",
    "step": "P", "t_step": "P", "step_joint": "T",
    "x_o0": "P", "y_o0": "P", "phi_o0": "P", "grasp_angle_deg": "P",
    "delta_ref": "P", "gap0": "P",
    "contact": "P", "k": "P", "b": "P", "solver": "P", "gap_tol": "I", "projection": "P",
}


CONTACT_MODELS = ("rigid", "kelvin-voigt", "kelvin-voigt-coulomb")
#: The two fingertip contacts, named by the arm (thesis: arms 1 and 3 hold object 2); the
#: engine's contact labels and the keys of ``grasp_report.json``.
CONTACT_LABELS = ("disk/arm1", "disk/arm3")


@dataclass(frozen=True)
class GraspParams:
    """All parameters of the non-fixed grasp scene (thesis values where it gives
    them, :data:`PROVENANCE`).

    Fields left at ``None`` are derived in ``__post_init__``: ``lc = l/2`` (CoM at mid-link),
    ``I = m l²/12`` (slender rod about its CoM), ``J_o = m_o R²/2`` (uniform disk).

    Attributes
    ----------
    l1, l2 : float
        Link lengths (m) of both arms [P 0.30].
    m1, m2 : float
        Link masses (kg) [P 1.0].
    lc1, lc2 : float or None
        CoM distances from the proximal joint (m) [P l/2].
    I1, I2 : float or None
        Centroidal link inertias (kg m²) [P m l²/12 = 0.0075].
    base1_x, base1_y, base3_x, base3_y : float
        Ceiling bases of manipulators 1 and 3 (m) [P (∓0.25, 0)].
    m_o, R, J_o : float
        Disk mass (kg), radius (m), inertia (kg m²) [P 0.5, 0.10, m_o R²/2].
    r_f : float
        Fingertip radius (m), circular tip centred at the end of link 2 [P 0.02].
    mu : float
        Coulomb friction coefficient of both contacts [P 0.3; the thesis gives only μ].
    e_N, e_T : float
        Newton restitution coefficients [T: 0, 0 in §3.4.2; 0.99, 0 in App. F].
    Kp, Kd : float
        PD gains of (3.136), ``K = gain · I₂`` on both arms [P 300 N m/rad, 10 N m s/rad].
    g : float
        Gravity (m/s²), along −y [P 9.81].
    h : float
        Time step (s) [T 4e-5].
    tol : float
        Per-step solver tolerance, absolute on ‖ΔΛ‖∞ (N·s) [T 1e-9].
    t_final : float
        Duration (s) [P 1.0].
    step, t_step : float
        Reference step on link 2 of manipulator 1 (rad) and its time (s) [P 0.05 rad; 0.2 s S1].
    step_joint : int
        Index in ``q`` of the stepped joint [T: "second link of the first manipulator" = 1].
    x_o0, y_o0, phi_o0 : float
        Initial disk pose (m, m, rad) [P (0, −0.45, 0)].
    grasp_angle_deg : float
        Fingertip centres lie this many degrees below the horizontal through the disk
        centre (cradle grasp) [P 30].
    delta_ref : float
        Reference fingertip targets pushed this far into the disk along the normal (m) [P 0.005].
    gap0 : float
        Initial normal gap of both contacts (m) [P 0 for S1, 0.01 for S2].
    contact : str
        ``"rigid"`` (unilateral Signorini–Coulomb, the thesis's model), ``"kelvin-voigt"``
        (compliant normal force ``max(0, kδ + bδ̇)`` as an explicit smooth force,
        frictionless) or ``"kelvin-voigt-coulomb"`` (the same force evaluated at the step's
        end as a compliant row of the step problem, with Coulomb friction ``mu``) [P].
    k, b : float
        Kelvin–Voigt stiffness (N/m) and damping (N s/m) [P 1e5, 200 ≈ 0.7 of critical
        for the ≈ 0.2 kg effective contact mass 1/G_NN].
    solver : str
        Per-step contact solver method [P "prox"].
    gap_tol : float
        Activation threshold of the step's active set, ``g_N(q_M) ≤ gap_tol`` (m) [I 0: spec
        §5.2 step 3 / §11 #3, "no margin"; the engine's own default is 1e-9 m, which removes
        the rare one-step micro-releases of a resting contact, see docs/nonfixed-grasp.md].
    projection : bool
        Position projection of the active contacts after every step
        (``simulate(..., projection=True)``, :mod:`nsmb.projection`) [P False: the thesis's
        scheme has none; on, it restores first order in h after stick–slip,
        docs/nonfixed-grasp.md].
    """

    l1: float = 0.30
    l2: float = 0.30
    m1: float = 1.0
    m2: float = 1.0
    lc1: float | None = None
    lc2: float | None = None
    I1: float | None = None
    I2: float | None = None
    base1_x: float = -0.25
    base1_y: float = 0.0
    base3_x: float = 0.25
    base3_y: float = 0.0
    m_o: float = 0.5
    R: float = 0.10
    J_o: float | None = None
    r_f: float = 0.02
    mu: float = 0.3
    e_N: float = 0.0
    e_T: float = 0.0
    Kp: float = 300.0
    Kd: float = 10.0
    g: float = 9.81
    h: float = 4e-5
    tol: float = 1e-9
    t_final: float = 1.0
    step: float = 0.05
    t_step: float = 0.2
    step_joint: int = 1
    x_o0: float = 0.0
    y_o0: float = -0.45
    phi_o0: float = 0.0
    grasp_angle_deg: float = 30.0
    delta_ref: float = 0.005
    gap0: float = 0.0
    contact: str = "rigid"
    k: float = 1e5
    b: float = 200.0
    solver: str = "prox"
    gap_tol: float = 0.0
    projection: bool = False
    scenario: str = field(default="S1", compare=False)

    def __post_init__(self) -> None:
        derived = {
            "lc1": 0.5 * self.l1 if self.lc1 is None else self.lc1,
            "lc2": 0.5 * self.l2 if self.lc2 is None else self.lc2,
            "I1": self.m1 * self.l1**2 / 12.0 if self.I1 is None else self.I1,
            "I2": self.m2 * self.l2**2 / 12.0 if self.I2 is None else self.I2,
            "J_o": 0.5 * self.m_o * self.R**2 if self.J_o is None else self.J_o,
        }
        for name, value in derived.items():
            object.__setattr__(self, name, float(value))
        self._validate()

    def _validate(self) -> None:
        positive = ("l1", "l2", "m1", "m2", "I1", "I2", "m_o", "R", "J_o", "h", "tol")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(
                    f"GraspParams.{name} must be a finite positive number, got {value!r}"
                )
        nonneg = ("r_f", "mu", "Kp", "Kd", "g", "t_final", "delta_ref", "gap0", "k", "b", "t_step",
                  "gap_tol")
        for name in nonneg:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"GraspParams.{name} must be finite and >= 0, got {value!r}")
        for name in ("e_N", "e_T"):
            value = getattr(self, name)
            if not (0.0 <= value <= 1.0):
                raise ValueError(f"GraspParams.{name} must lie in [0, 1], got {value!r}")
        for name in ("lc1", "lc2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"GraspParams.{name} must be finite and >= 0, got {value!r}")
        for name in ("base1_x", "base1_y", "base3_x", "base3_y", "x_o0", "y_o0", "phi_o0",
                     "step", "grasp_angle_deg"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"GraspParams.{name} must be finite, got {value!r}")
        if not (0.0 < self.grasp_angle_deg < 90.0):
            raise ValueError(
                f"GraspParams.grasp_angle_deg must lie in (0, 90), got {self.grasp_angle_deg!r}"
            )
        if not isinstance(self.projection, bool):
            raise ValueError(f"GraspParams.projection must be a bool, got {self.projection!r}")
        if self.contact not in CONTACT_MODELS:
            raise ValueError(
                f"GraspParams.contact must be one of {CONTACT_MODELS}, got {self.contact!r}"
            )
        if self.step_joint not in (0, 1, 5, 6):
            raise ValueError(
                "GraspParams.step_joint must index an arm joint (0, 1, 5, 6), "
                f"got {self.step_joint!r}"
            )
        if self.delta_ref >= self.R + self.r_f:
            raise ValueError(f"GraspParams.delta_ref={self.delta_ref!r} must be < R + r_f")

    # ------------------------------------------------------------------ helpers
    def with_overrides(self, **overrides: object) -> GraspParams:
        """Copy with some fields replaced; unknown names raise ``ValueError``.

        Derived fields (``lc*``, ``I*``, ``J_o``) are re-derived unless given explicitly.
        """
        names = {f.name for f in fields(self)}
        for key in overrides:
            if key not in names:
                raise ValueError(
                    f"unknown non-fixed-grasp parameter {key!r}; known: {sorted(names)}"
                )
        base = {f.name: getattr(self, f.name) for f in fields(self)}
        # Re-derive dependent defaults when their inputs change and they were not set.
        depends = {"lc1": ("l1",), "lc2": ("l2",), "I1": ("m1", "l1"), "I2": ("m2", "l2"),
                   "J_o": ("m_o", "R")}
        for dep, inputs in depends.items():
            if dep not in overrides and any(i in overrides for i in inputs):
                base[dep] = None
        base.update(overrides)
        return GraspParams(**base)

    def as_dict(self) -> dict:
        """All (resolved) parameter values, for trajectory metadata."""
        return asdict(self)

    @property
    def base1(self) -> NDArray[np.float64]:
        return np.array([self.base1_x, self.base1_y])

    @property
    def base3(self) -> NDArray[np.float64]:
        return np.array([self.base3_x, self.base3_y])

    @property
    def c_o0(self) -> NDArray[np.float64]:
        return np.array([self.x_o0, self.y_o0])


def s1_params(**overrides: object) -> GraspParams:
    """Scenario S1 (thesis §3.4.2): initial contact, e_N = e_T = 0, step at 0.2 s."""
    return GraspParams(scenario="S1").with_overrides(**overrides)


def s2_params(**overrides: object) -> GraspParams:
    """Scenario S2 (thesis App. F): 10 mm initial gap, e_N = 0.99, e_T = 0, step at 0.4 s."""
    base = GraspParams(scenario="S2", e_N=0.99, e_T=0.0, gap0=0.01, t_step=0.4)
    return base.with_overrides(**overrides)


# ---------------------------------------------------------------------- geometry
def rr_inverse_kinematics(
    l1: float, l2: float, base: NDArray[np.float64], target: NDArray[np.float64], elbow: float
) -> NDArray[np.float64]:
    """Joint angles ``(θ1 absolute, θ2 relative)`` putting the RR tip at ``target``.

    Parameters
    ----------
    l1, l2 : float
        Link lengths (m).
    base : ndarray, shape (2,)
        Base position (m).
    target : ndarray, shape (2,)
        Desired tip (fingertip centre) position (m).
    elbow : float
        Sign of ``θ2``: ``+1`` bends link 2 counter-clockwise relative to link 1.

    Returns
    -------
    ndarray, shape (2,)
    """
    d = np.asarray(target, dtype=float) - np.asarray(base, dtype=float)
    r2 = float(d @ d)
    cos2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if not (-1.0 <= cos2 <= 1.0):
        raise ValueError(
            f"target {tuple(np.round(target, 6))} is out of reach of the arm at "
            f"{tuple(np.round(base, 6))} (l1={l1}, l2={l2})"
        )
    th2 = math.copysign(math.acos(cos2), elbow)
    th1 = math.atan2(d[1], d[0]) - math.atan2(l2 * math.sin(th2), l1 + l2 * math.cos(th2))
    return np.array([th1, th2])


def fingertip_directions(p: GraspParams) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit vectors from the disk centre towards fingertips 1 and 3 (cradle grasp, §8.6)."""
    a = math.radians(p.grasp_angle_deg)
    return np.array([-math.cos(a), -math.sin(a)]), np.array([math.cos(a), -math.sin(a)])


def grasp_configuration(p: GraspParams, radial: float) -> NDArray[np.float64]:
    """Arm joint angles with both fingertip centres at distance ``radial`` from the disk centre.

    The disk stays at its initial pose; manipulator 1 (left) bends with ``θ12 > 0``,
    manipulator 3 (right) with ``θ32 < 0`` — elbows pointing outward (§8.6).

    Returns
    -------
    ndarray, shape (4,)
        ``[θ11, θ12, θ31, θ32]``.
    """
    d1, d3 = fingertip_directions(p)
    c = p.c_o0
    q1 = rr_inverse_kinematics(p.l1, p.l2, p.base1, c + radial * d1, elbow=+1.0)
    q3 = rr_inverse_kinematics(p.l1, p.l2, p.base3, c + radial * d3, elbow=-1.0)
    return np.concatenate([q1, q3])


def initial_state(p: GraspParams) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``q(0)``, ``u(0) = 0`` of the scenario: fingertips at gap ``gap0`` from the disk (§8.6)."""
    arms = grasp_configuration(p, p.R + p.r_f + p.gap0)
    q0 = np.array([arms[0], arms[1], p.x_o0, p.y_o0, p.phi_o0, arms[2], arms[3]])
    return q0, np.zeros(7)


def reference_joints(p: GraspParams) -> NDArray[np.float64]:
    """Pre-step joint references ``[q_ref,11, q_ref,12, q_ref,31, q_ref,32]`` (§8.6).

    Fingertip targets are pushed ``delta_ref`` into the (initially placed) disk along the
    contact normals, so the PD law (3.136) squeezes the disk.
    """
    return grasp_configuration(p, p.R + p.r_f - p.delta_ref)


ARM_JOINTS: tuple[tuple[int, int], tuple[int, int]] = ((0, 1), (5, 6))
"""Indices in ``q`` of the joints of manipulator 1 and manipulator 3."""

