"""A spatial arm against a compliant unilateral wall, integrated with a fixed step.

The wall is (2.33)–(2.35) read with the sign that fits ``f_d,n = −10`` N and (2.58)–(2.59)
(literally, (2.34) is the reaction on the end-effector): the sensor reports the
wrench the end-effector exerts on the surface, ``F_e = [k_e min(h, 0) n; 0]`` with
``h = n·p_e + a4`` (a Kelvin–Voigt surface with damping ``b = 0`` by default), and the
robot feels ``−F_e`` in (2.32):

    ``M(θ) θ̈ + C θ̇ + τ_f(θ̇) + g = τ − Jᵀ F_e``.

The engine of this project is planar (``nsmb.model``); this module is the small
fixed-step integrator for the smooth spatial closed loop (no contact LCP is needed, the
wall force is a smooth function of the state). Two schemes:

* ``"rk4"``: classical RK4 with the controller evaluated at every stage
  (a continuous-time controller; the accurate mode for checks). Joint friction must then be
  smooth (``tanh``) or absent.
* ``"semi-implicit"``: the thesis's "implicit Euler" at 0.5 ms, read as: the controller is sampled
  once per step (zero-order hold) and the plant takes a semi-implicit Euler step,
  implicit in the joint velocity for the viscous and the set-valued Coulomb friction
  (solved exactly per step by projected Gauss–Seidel on the friction impulses), then
  ``θ⁺ = θ + h θ̇⁺``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from nsmb.control.base import Sensors
from nsmb.control.ft_impedance import HybridImpedanceController
from nsmb.robots import SerialChain
from nsmb.robots.dynamics import fk, jacobian, jdot_qdot, mass_bias

Array = NDArray[np.float64]

__all__ = [
    "CompliantWall",
    "SerialArmModel",
    "perturbed_chain",
    "ArmRun",
    "simulate_arm",
    "solve_joint_friction",
    "xi_tilde_of",
]


@dataclass(frozen=True)
class CompliantWall:
    """Unilateral compliant plane ``h = n·p + a4`` (2.33), force (2.34) as the force on the surface,
    ``k_e min(h, 0) n``.

    Parameters
    ----------
    normal : (3,) array_like
        Outward unit normal ``n`` (free space is ``h > 0``).
    a4 : float
        Plane offset: the surface is ``n·p = −a4`` (thesis (2.107): ``y = −0.6`` m).
    k_e : float
        Stiffness (N/m), ``> 0``.
    damping : float
        Kelvin–Voigt damper (N s/m), ``>= 0``; 0 is the thesis model. The force never pulls.
    """

    normal: tuple = (0.0, 1.0, 0.0)
    a4: float = 0.6
    k_e: float = 1e5
    damping: float = 0.0
    n_vec: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=np.float64)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or abs(np.linalg.norm(n) - 1) > 1e-12:
            raise ValueError(f"normal must be a unit 3-vector, got {self.normal}")
        if not (np.isfinite(self.k_e) and self.k_e > 0):
            raise ValueError(f"k_e must be finite and > 0, got {self.k_e}")
        if not (np.isfinite(self.damping) and self.damping >= 0):
            raise ValueError(f"damping must be finite and >= 0, got {self.damping}")
        if not np.isfinite(self.a4):
            raise ValueError(f"a4 must be finite, got {self.a4}")
        object.__setattr__(self, "n_vec", n)

    def gap(self, p: Array) -> float:
        """``h = φ(p) = n·p + a4`` (positive in free space)."""
        return float(self.n_vec @ p + self.a4)

    def wrench(self, p: Array, p_dot: Array) -> Array:
        """``F_e`` (6,): the wrench on the surface, ``[k_e min(h,0) n + damper; 0]``."""
        out = np.zeros(6)
        h = self.gap(p)
        if h < 0.0:
            f = min(self.k_e * h + self.damping * float(self.n_vec @ p_dot), 0.0)
            out[:3] = f * self.n_vec
        return out


class SerialArmModel:
    """:class:`nsmb.control.ft_impedance.ArmModel` for a :class:`SerialChain`.

    The end-effector point is the tool frame (frame 6 origin for the Puma, no tool offset: the
    thesis
    does not give one).

    Parameters
    ----------
    chain : SerialChain
        The model the controller believes (perturbed or exact).
    compensate_friction : bool
        Include the chain's joint friction ``τ̂_f``; the thesis's uncertain studies don't.
    """

    def __init__(self, chain: SerialChain, compensate_friction: bool = False) -> None:
        self.chain = chain
        self.n = chain.n
        self.compensate_friction = bool(compensate_friction) and chain.friction is not None
        self._zeros = np.zeros(chain.n)

    def dynamics(self, q: Array, u: Array) -> tuple[Array, Array]:
        """``(M̂, Ĉθ̇ + ĝ)``."""
        return mass_bias(self.chain, q, u)

    def kinematics(self, q: Array, u: Array) -> tuple[Array, Array, Array, Array]:
        """``(p_e, R_e, J, J̇θ̇)`` in the base frame."""
        T = fk(self.chain, q)[-1] @ self.chain.tool
        return (T[:3, 3].copy(), T[:3, :3].copy(), jacobian(self.chain, q),
                jdot_qdot(self.chain, q, u))

    def friction(self, u: Array) -> Array:
        """``τ̂_f(θ̇)`` or zeros."""
        if self.compensate_friction:
            return self.chain.friction.torque(u)
        return self._zeros


def perturbed_chain(chain: SerialChain, level: float, seed: int) -> SerialChain:
    """The controller's model with ``50 %``-type uncertainty (independent factors
    ``U[0.5, 1.5]`` per mass, centre-of-mass component and inertia; the thesis does not define it).

    Each link's mass, each component of its centre of mass and its inertia tensor are
    multiplied by independent factors ``s ~ U[1 − level, 1 + level]`` from
    ``numpy.random.default_rng(seed)``. Armature and kinematics are unchanged.
    """
    if not (np.isfinite(level) and 0.0 <= level < 1.0):
        raise ValueError(f"level must be in [0, 1), got {level}")
    if level == 0.0:
        return chain
    rng = np.random.default_rng(seed)
    n = chain.n
    s_m = rng.uniform(1 - level, 1 + level, n)
    s_c = rng.uniform(1 - level, 1 + level, (n, 3))
    s_i = rng.uniform(1 - level, 1 + level, n)
    return chain.replace(masses=chain.masses * s_m, com=chain.com * s_c,
                         inertia=chain.inertia * s_i[:, None, None],
                         name=f"{chain.name}-perturbed{level:g}-seed{seed}")


@njit(cache=True)
def solve_joint_friction(W, y, limit, P, tol, max_iter):
    """Set-valued Coulomb friction impulses by projected Gauss–Seidel, in place.

    Finds ``P`` with ``u⁺ = y − W P`` and ``P_i ∈ limit_i Sgn(u⁺_i)`` (``W`` symmetric
    positive definite). Returns ``(iterations, max |ΔP|)``.
    """
    n = y.shape[0]
    it = 0
    dmax = 0.0
    while it < max_iter:
        it += 1
        dmax = 0.0
        for i in range(n):
            ui = y[i]
            for j in range(n):
                ui -= W[i, j] * P[j]
            new = P[i] + ui / W[i, i]
            if new > limit[i]:
                new = limit[i]
            elif new < -limit[i]:
                new = -limit[i]
            d = abs(new - P[i])
            if d > dmax:
                dmax = d
            P[i] = new
        if dmax <= tol:
            break
    return it, dmax


def xi_tilde_of(xi: Array, q_de: Array) -> Array:
    """``Ξ̃ = 𝔗Ξ`` with ``𝔗 = diag(I₃, ½Eᵀ(η_de, ε_de))`` (2.74), ``Eᵀ = ηI + S(ε)``."""
    xi = np.asarray(xi, dtype=np.float64)
    eta, eps = q_de[0], np.asarray(q_de[1:], dtype=np.float64)
    out = xi.copy()
    out[3:] = 0.5 * (eta * xi[3:] + np.cross(eps, xi[3:]))
    return out


@dataclass
class ArmRun:
    """Recorded closed loop (one row per recorded step start).

    Attributes
    ----------
    t : (m,) ndarray
    q, u : (m, n) ndarray
        Joint positions and velocities.
    tau, tau_cmd : (m, n) ndarray
        Applied (saturated) and commanded torque.
    F_e : (m, 6) ndarray
        Wrench on the wall (sensor reading).
    r_e, r_d : (m, 3) ndarray
        Task position ``[φ, ψ1, ψ2]`` and its reference.
    f_n, f_d : (m,) ndarray
        Measured normal force ``f_r,n`` and reference ``f_d,n``.
    q_e, q_d, q_de : (m, 4) ndarray
        Actual (sign-continuous), desired and error quaternion.
    u_task : (m, 6) ndarray
        The controller's task acceleration ``u = [u_r; u_φ]`` of (2.56), (2.53).
    xi : (m,) ndarray
        ``‖Ξ‖`` (2.70)–(2.71), see ``xi_vec``.
    xi_vec : (m, 6) ndarray
        ``Ξ = 𝕁θ̈ + 𝕁̇θ̇ − u`` with the plant's true acceleration (2.70), task order
        ``[n, t1, t2, ω]``. RK4: ``θ̈`` at the step start (continuous-time controller).
        Semi-implicit: the step's mean acceleration ``(θ̇_{k+1} − θ̇_k)/h``; it equals
        ``θ̈`` with smooth friction and, under set-valued Coulomb friction (where ``θ̈``
        is a measure), carries the friction impulse of the step divided by ``h``.
    xi_tilde : (m, 6) ndarray
        ``Ξ̃ = 𝔗Ξ``, ``𝔗 = diag(I₃, ½Eᵀ(η_de, ε_de))`` (2.74), the perturbation of the
        error dynamics (2.72)–(2.73).
    saturated : (m,) bool ndarray
    guard_count : int
        Controller evaluations with the ``η_de`` guard active.
    friction_unconverged : int
        Steps whose friction PGS did not reach its tolerance.
    wall_s : float
        Loop wall time.
    """

    t: Array
    q: Array
    u: Array
    tau: Array
    tau_cmd: Array
    F_e: Array
    r_e: Array
    r_d: Array
    f_n: Array
    f_d: Array
    q_e: Array
    q_d: Array
    q_de: Array
    u_task: Array
    xi: Array
    xi_vec: Array
    xi_tilde: Array
    saturated: NDArray[np.bool_]
    guard_count: int = 0
    friction_unconverged: int = 0
    wall_s: float = 0.0
    meta: dict = field(default_factory=dict)

    def save(self, path: str) -> None:
        """Write all arrays to ``path`` (.npz)."""
        arrays = {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}
        np.savez_compressed(path, **arrays, guard_count=self.guard_count,
                            friction_unconverged=self.friction_unconverged, wall_s=self.wall_s)


def check_run_args(chain: SerialChain, q0: ArrayLike, u0: ArrayLike | None, *, t_final: float,
                   h: float, scheme: str, every: int) -> tuple[Array, Array]:
    """Validate the arguments shared by :func:`simulate_arm` and its compiled twin.

    Returns float64 copies ``(q0, u0)`` (``u0`` defaults to zeros).

    Raises
    ------
    ValueError
        Naming the offending parameter (scheme, t_final, h, every, q0/u0 shape) or the
        unsupported friction form.
    """
    if scheme not in ("semi-implicit", "rk4"):
        raise ValueError(f"scheme must be 'semi-implicit' or 'rk4', got {scheme!r}")
    for name, v in (("t_final", t_final), ("h", h)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0, got {v}")
    if int(every) < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    n = chain.n
    fr = chain.friction
    smooth = fr is None or fr.smoothing > 0.0
    if not smooth and not fr.offset_at_rest:
        raise ValueError("set-valued friction is supported in the thesis form only "
                         "(offset_at_rest=True); use smoothing > 0 for Corke's variant")
    if scheme == "rk4" and not smooth and np.any(fr.coulomb > 0):
        raise ValueError("scheme='rk4' needs smooth joint friction (smoothing > 0) or none; "
                         "use scheme='semi-implicit' for set-valued Coulomb friction")
    q = np.array(q0, dtype=np.float64)
    u = np.zeros(n) if u0 is None else np.array(u0, dtype=np.float64)
    if q.shape != (n,) or u.shape != (n,):
        raise ValueError(f"q0 and u0 must have shape ({n},), got {q.shape}, {u.shape}")
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(u))):
        raise ValueError(f"q0 and u0 must be finite, got {q}, {u}")
    return q, u


def simulate_arm(
    chain: SerialChain,
    wall: CompliantWall,
    controller: HybridImpedanceController,
    q0: ArrayLike,
    u0: ArrayLike | None = None,
    *,
    t_final: float,
    h: float,
    scheme: str = "semi-implicit",
    every: int = 1,
    friction_tol: float = 1e-12,
    friction_max_iter: int = 200,
) -> ArmRun:
    """Integrate the arm + wall closed loop with a fixed step (see module docstring).

    Parameters
    ----------
    chain : SerialChain
        The true plant (its ``friction``, if any, acts on the robot).
    wall : CompliantWall
    controller : HybridImpedanceController
        Called with ``Sensors(extra={"F_e": ...})`` (the true wall wrench).
    q0, u0 : (n,) array_like
    t_final, h : float
        Horizon and step (s).
    scheme : {"semi-implicit", "rk4"}
    every : int
        Record every ``every``-th step.
    """
    q, u = check_run_args(chain, q0, u0, t_final=t_final, h=h, scheme=scheme, every=every)
    n = chain.n
    fr = chain.friction
    smooth = fr is None or fr.smoothing > 0.0
    n_steps = int(round(t_final / h))
    every = int(every)
    m = n_steps // every + 1
    rec = {k: np.zeros((m, d)) for k, d in (("q", n), ("u", n), ("tau", n), ("tau_cmd", n),
                                            ("F_e", 6), ("r_e", 3), ("r_d", 3), ("q_e", 4),
                                            ("q_d", 4), ("q_de", 4), ("u_task", 6))}
    f_n = np.zeros(m)
    f_d = np.zeros(m)
    xi_vec = np.zeros((m, 6))
    xi_tilde = np.zeros((m, 6))
    sat = np.zeros(m, dtype=bool)
    Jr = controller.frame.J_r
    controller.reset()
    P = np.zeros(n)
    unconverged = 0
    sensors = Sensors()

    def stage(t: float, qq: Array, uu: Array, smooth_fr: bool):
        """Plant terms once per stage; the controller reads the true wall wrench."""
        M, b = mass_bias(chain, qq, uu)
        T = fk(chain, qq)[-1] @ chain.tool
        J = jacobian(chain, qq)
        F = wall.wrench(T[:3, 3], J[:3] @ uu)
        sensors.extra["F_e"] = F
        tau = controller(t, qq, uu, sensors)
        rhs = tau - b - J.T @ F
        if smooth_fr and fr is not None:
            rhs -= fr.torque(uu)
        return np.linalg.solve(M, rhs), M, J, F, rhs, tau

    t0 = time.perf_counter()
    j = 0
    for k in range(n_steps + 1):
        t = k * h
        qdd, M, J, F, rhs, tau = stage(t, q, u, smooth)
        lg = controller.log
        if scheme == "rk4":
            acc = qdd
        else:
            if smooth:
                u_next = u + h * qdd
            else:
                # implicit viscous + set-valued Coulomb, explicit asymmetric offset
                A = M + h * np.diag(fr.viscous)
                y = np.linalg.solve(A, M @ u + h * (rhs - fr.offset))
                W = np.linalg.inv(A)
                W = 0.5 * (W + W.T)
                _, dmax = solve_joint_friction(W, y, h * fr.coulomb, P, friction_tol,
                                               friction_max_iter)
                unconverged += int(dmax > friction_tol and k < n_steps)
                u_next = y - W @ P
            acc = (u_next - u) / h  # the step's mean acceleration (see ArmRun.xi_vec)
        if k % every == 0:
            ref = controller.reference(t)
            vdot = J @ acc + jdot_qdot(chain, q, u)
            vdot[:3] = Jr @ vdot[:3]
            xi_vec[j] = vdot - lg.u
            xi_tilde[j] = xi_tilde_of(xi_vec[j], lg.q_de)
            for key, val in (("q", q), ("u", u), ("tau", tau), ("tau_cmd", lg.tau_cmd),
                             ("F_e", F), ("r_e", lg.r_e), ("r_d", ref.r_d), ("q_e", lg.q_e),
                             ("q_d", ref.q_d), ("q_de", lg.q_de), ("u_task", lg.u)):
                rec[key][j] = val
            f_n[j] = lg.f_r[0]
            f_d[j] = ref.f_d[0]
            sat[j] = lg.saturated
            j += 1
        if k == n_steps:
            break
        if scheme == "rk4":
            k1 = qdd
            # the controller state (q_e sign branch) advances through the stages; harmless
            q2, u2 = q + 0.5 * h * u, u + 0.5 * h * k1
            k2 = stage(t + 0.5 * h, q2, u2, True)[0]
            q3, u3 = q + 0.5 * h * u2, u + 0.5 * h * k2
            k3 = stage(t + 0.5 * h, q3, u3, True)[0]
            q4, u4 = q + h * u3, u + h * k3
            k4 = stage(t + h, q4, u4, True)[0]
            q = q + h / 6.0 * (u + 2 * u2 + 2 * u3 + u4)
            u = u + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        else:
            u = u_next
            q = q + h * u
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(u))):
            raise FloatingPointError(f"closed loop diverged at t = {t:.6f} s")
    wall_s = time.perf_counter() - t0
    tt = np.arange(m) * every * h
    return ArmRun(t=tt, **rec, f_n=f_n, f_d=f_d, xi=np.linalg.norm(xi_vec, axis=1),
                  xi_vec=xi_vec, xi_tilde=xi_tilde, saturated=sat,
                  guard_count=controller.log.guard_count, friction_unconverged=unconverged,
                  wall_s=wall_s, meta={"scheme": scheme, "h": h, "t_final": t_final})
