"""Finite-time stable hybrid impedance control (FT-HIC), thesis ch. 2, and its linear baseline.

Task-space law (thesis §2.4):

* translational (2.56): ``u_r = r̈_d + M_dr⁻¹(B_dr Sig(ė_r)^α2 + K_dr Sig(e_r)^α1
  − K_f (e_f + Sig(e_f)^α1))`` with ``e_r = r_d − r_e``, ``e_f = f_r − f_d``;
* rotational (2.53): ``u_φ = E⁻ᵀ(Ė ω_d + E ω̇_d − Ėᵀ ω_e + 2 M_dφ⁻¹(B_dφ Sig(ε̇_de)^α2
  + K_dφ Sig(ε_de)^α1))`` with ``E = E(η_de, ε_de)``, ``(η_de, ε_de) = q_d ⊗ q_e*``;
* joint torque (2.45), with two misprints corrected: the thesis prints J̇ where 𝕁̇ = 𝕁_r J̇
  belongs ((2.42), (2.45)), and maps the wrench with 𝕁⁻ᵀ where ``𝕁_r⁻ᵀ`` belongs (forces map with
  the inverse transpose, from ``f_eᵀ ṗ_e = f_rᵀ ṙ_e``):
  ``τ = M̂ 𝕁⁻¹(u − 𝕁̇θ̇) + Ĉθ̇ + τ̂_f + ĝ + Jᵀ F_e``, then saturated.

The linear baseline (Sec. 2.7) is the same law with ``α1 = α2 = 1`` and the force term
``K_f e_f`` of (2.47): the thesis builds it "by setting the exponential powers in the feedback
terms of (2.47) and (2.53) to α1 = 1". ``force_term="double"`` gives ``2 K_f e_f`` instead,
(2.56) read at ``α1 = 1``.

:func:`task_law` is the compiled kernel every simulation uses; :func:`task_law_reference`
is a plain-numpy twin built on :mod:`nsmb.quaternion` that the tests compare against.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from nsmb.control.base import Sensors
from nsmb.quaternion import E_inv_T, E_mat, error_rates, quat_error, quat_from_rot, sig

Array = NDArray[np.float64]

__all__ = [
    "ImpedanceGains",
    "TaskFrame",
    "TaskReferenceSample",
    "ArmModel",
    "HybridImpedanceController",
    "task_law",
    "task_law_reference",
    "sig",
]

# Layout of the packed gain vector used by the kernel.
_G_M, _G_B, _G_K, _G_KF, _G_MP, _G_BP, _G_KP = 0, 3, 6, 9, 12, 15, 18
_G_A1, _G_A2, _G_FT = 21, 22, 23
_N_GAINS = 24


@dataclass(frozen=True)
class ImpedanceGains:
    """Gains and exponents of (2.49)–(2.53), checked against Prop. 2.14.

    Defaults are the simulation gains of Sec. 2.7 with the FT exponents.
    Task ordering is ``[normal, tangential 1, tangential 2]`` (``Σ = diag(1, 0, 0)``).

    Parameters
    ----------
    m_t, m_n, b_t, b_n, k_t, k_n : float
        Desired mass, damping and stiffness, tangential and normal (2.49)–(2.51).
        ``m, b > 0``, ``k_t > 0`` (unique equilibrium, (A.6)), ``k_n >= 0`` (0 in the thesis).
    k_f : float or (3,) array_like
        Force gain ``K_f,r`` (2.52); a 3-vector gives a diagonal ``K_f`` (the experiment of Sec. 2.8
        uses ``diag(0.9, 0.35, 0.35)``). ``> 0``.
    M_phi, B_phi, K_phi : float or (3,) array_like
        Diagonal rotational gains (2.53), ``> 0``.
    alpha1 : float
        ``0 < α1 < 1`` (finite time) or ``α1 = 1`` (the linear baseline).
    alpha2 : float, optional
        Must equal ``2 α1 / (1 + α1)`` (Prop. 2.14); computed when omitted.
    force_term : {"single", "double"}, optional
        ``"single"``: ``K_f e_f`` (2.47), allowed only for the linear law, and its default (the
        thesis sets ``α1 = 1`` "in the feedback terms of (2.47) and (2.53)");
        ``"double"``: ``K_f (e_f + Sig(e_f)^α1)`` (2.56), the finite-time law's and its default,
        ``2 K_f e_f`` at ``α1 = 1``. Omitted (``None``): the default for ``alpha1``.
    """

    m_t: float = 1.0
    m_n: float = 1.0
    b_t: float = 20.0
    b_n: float = 20.0
    k_t: float = 100.0
    k_n: float = 0.0
    k_f: float | tuple = 1.0
    M_phi: float | tuple = 1.0
    B_phi: float | tuple = 10.0 * np.sqrt(2.0)
    K_phi: float | tuple = 50.0
    alpha1: float = 0.4
    alpha2: float | None = None
    force_term: str | None = None
    packed: Array = field(init=False, repr=False, compare=False)

    @classmethod
    def finite_time(cls, **kw) -> ImpedanceGains:
        """Sec. 2.7 gains with ``α1 = 2/5``, ``α2 = 4/7``."""
        kw.setdefault("alpha1", 0.4)
        return cls(**kw)

    @classmethod
    def linear(cls, **kw) -> ImpedanceGains:
        """Sec. 2.7 gains with ``α1 = α2 = 1`` (the linear baseline, §3.5; force term
        ``K_f e_f`` (2.47) unless ``force_term="double"``)."""
        kw.setdefault("alpha1", 1.0)
        return cls(**kw)

    def __post_init__(self) -> None:
        def pos(name: str, v: float, *, allow_zero: bool = False) -> float:
            v = float(v)
            ok = np.isfinite(v) and (v >= 0.0 if allow_zero else v > 0.0)
            if not ok:
                rel = ">= 0" if allow_zero else "> 0"
                raise ValueError(f"{name} must be finite and {rel} (Prop. 2.14), got {v}")
            return v

        def diag3(name: str, v) -> Array:
            a = np.broadcast_to(np.asarray(v, dtype=np.float64), (3,)).astype(np.float64)
            if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
                raise ValueError(
                    f"{name} must be positive definite (entries > 0), got {a.tolist()}")
            return a

        m_t, m_n = pos("m_t", self.m_t), pos("m_n", self.m_n)
        b_t, b_n = pos("b_t", self.b_t), pos("b_n", self.b_n)
        k_t, k_n = pos("k_t", self.k_t), pos("k_n", self.k_n, allow_zero=True)
        kf = diag3("k_f", self.k_f)
        mp, bp = diag3("M_phi", self.M_phi), diag3("B_phi", self.B_phi)
        kp = diag3("K_phi", self.K_phi)
        a1 = float(self.alpha1)
        if not (np.isfinite(a1) and 0.0 < a1 <= 1.0):
            raise ValueError(f"alpha1 must satisfy 0 < alpha1 < 1 (or = 1 for linear), got {a1}")
        a2_req = 2.0 * a1 / (1.0 + a1)
        a2 = a2_req if self.alpha2 is None else float(self.alpha2)
        if not abs(a2 - a2_req) <= 1e-12:
            raise ValueError(
                f"alpha2 must equal 2*alpha1/(1+alpha1) = {a2_req} (Prop. 2.14), got {a2}")
        force_term = self.force_term
        if force_term is None:
            force_term = "single" if a1 == 1.0 else "double"
        if force_term not in ("double", "single"):
            raise ValueError(f"force_term must be 'double' or 'single', got {force_term!r}")
        if force_term == "single" and a1 != 1.0:
            raise ValueError(f"force_term='single' is the linear baseline only, got alpha1={a1}")
        object.__setattr__(self, "alpha2", a2)
        object.__setattr__(self, "force_term", force_term)
        g = np.zeros(_N_GAINS)
        g[_G_M:_G_M + 3] = (m_n, m_t, m_t)
        g[_G_B:_G_B + 3] = (b_n, b_t, b_t)
        g[_G_K:_G_K + 3] = (k_n, k_t, k_t)
        g[_G_KF:_G_KF + 3] = kf
        g[_G_MP:_G_MP + 3] = mp
        g[_G_BP:_G_BP + 3] = bp
        g[_G_KP:_G_KP + 3] = kp
        g[_G_A1], g[_G_A2] = a1, a2
        g[_G_FT] = 1.0 if self.force_term == "double" else 0.0
        g.setflags(write=False)
        object.__setattr__(self, "packed", g)

    @property
    def is_linear(self) -> bool:
        """``True`` for ``α1 = 1``."""
        return self.alpha1 == 1.0


@njit(cache=True)
def _sg(x, a):
    if x > 0.0:
        return x**a
    if x < 0.0:
        return -((-x) ** a)
    return 0.0


@njit(cache=True)
def task_law(g, e_r, de_r, e_f, rdd_d, q_de, w_d, wd_d, w_e, eta_min, out):
    """Task-space acceleration ``u = [u_r; u_φ]`` of (2.56) and (2.53), written into ``out``.

    Parameters
    ----------
    g : ndarray (24,)
        :attr:`ImpedanceGains.packed`.
    e_r, de_r : ndarray (3,)
        ``r_d − r_e`` and ``ṙ_d − ṙ_e`` (task order ``[n, t1, t2]``).
    e_f : ndarray (3,)
        ``f_r − f_d``.
    rdd_d : ndarray (3,)
        ``r̈_d`` (normal entry 0).
    q_de : ndarray (4,)
        ``q_d ⊗ q_e*``.
    w_d, wd_d, w_e : ndarray (3,)
        ``ω_d``, ``ω̇_d`` and measured ``ω_e`` (base frame).
    eta_min : float
        Singularity guard (``|η_de| < η_min`` ⇒ ``±η_min`` in ``E⁻ᵀ``).
    out : ndarray (6,)

    Returns
    -------
    int
        1 if the guard was active, else 0.
    """
    a1 = g[_G_A1]
    a2 = g[_G_A2]
    double = g[_G_FT] > 0.5
    for i in range(3):
        ff = g[_G_KF + i] * (e_f[i] + _sg(e_f[i], a1)) if double else g[_G_KF + i] * e_f[i]
        out[i] = rdd_d[i] + (g[_G_B + i] * _sg(de_r[i], a2) + g[_G_K + i] * _sg(e_r[i], a1)
                             - ff) / g[_G_M + i]
    eta = q_de[0]
    e1, e2, e3 = q_de[1], q_de[2], q_de[3]
    # (2.29)-(2.30): eta_dot = -1/2 eps.(w_d - w_e); eps_dot = 1/2 E w_d - 1/2 E^T w_e,
    # E = eta I - S(eps):  E w = eta w - eps x w,  E^T w = eta w + eps x w.
    dw0, dw1, dw2 = w_d[0] - w_e[0], w_d[1] - w_e[1], w_d[2] - w_e[2]
    etad = -0.5 * (e1 * dw0 + e2 * dw1 + e3 * dw2)
    # eps x (w_d + w_e)
    s0, s1, s2 = w_d[0] + w_e[0], w_d[1] + w_e[1], w_d[2] + w_e[2]
    c0 = e2 * s2 - e3 * s1
    c1 = e3 * s0 - e1 * s2
    c2 = e1 * s1 - e2 * s0
    ed0 = 0.5 * (eta * dw0 - c0)
    ed1 = 0.5 * (eta * dw1 - c1)
    ed2 = 0.5 * (eta * dw2 - c2)
    # Edot = etad I - S(epsd): Edot w_d - Edot^T w_e = etad (w_d - w_e) - epsd x (w_d + w_e)
    x0 = etad * dw0 - (ed1 * s2 - ed2 * s1)
    x1 = etad * dw1 - (ed2 * s0 - ed0 * s2)
    x2 = etad * dw2 - (ed0 * s1 - ed1 * s0)
    # + E wd_d = eta wd_d - eps x wd_d
    x0 += eta * wd_d[0] - (e2 * wd_d[2] - e3 * wd_d[1])
    x1 += eta * wd_d[1] - (e3 * wd_d[0] - e1 * wd_d[2])
    x2 += eta * wd_d[2] - (e1 * wd_d[1] - e2 * wd_d[0])
    # + 2 M^-1 (B Sig(epsd)^a2 + K Sig(eps)^a1)
    x0 += 2.0 * (g[_G_BP] * _sg(ed0, a2) + g[_G_KP] * _sg(e1, a1)) / g[_G_MP]
    x1 += 2.0 * (g[_G_BP + 1] * _sg(ed1, a2) + g[_G_KP + 1] * _sg(e2, a1)) / g[_G_MP + 1]
    x2 += 2.0 * (g[_G_BP + 2] * _sg(ed2, a2) + g[_G_KP + 2] * _sg(e3, a1)) / g[_G_MP + 2]
    guard = 0
    et = eta
    if abs(eta) < eta_min:
        guard = 1
        et = eta_min if eta >= 0.0 else -eta_min
    # E^{-T} x = et x - eps x x + eps (eps.x) / et   (2.96)
    ex = e1 * x0 + e2 * x1 + e3 * x2
    out[3] = et * x0 - (e2 * x2 - e3 * x1) + e1 * ex / et
    out[4] = et * x1 - (e3 * x0 - e1 * x2) + e2 * ex / et
    out[5] = et * x2 - (e1 * x1 - e2 * x0) + e3 * ex / et
    return guard


def task_law_reference(gains: ImpedanceGains, e_r, de_r, e_f, rdd_d, q_de, w_d, wd_d, w_e,
                       eta_min: float = 0.05) -> tuple[Array, bool]:
    """Plain-numpy twin of :func:`task_law`, written directly from (2.29)–(2.31), (2.53), (2.56)."""
    a1, a2 = gains.alpha1, gains.alpha2
    g = gains.packed
    M, B, K, Kf = g[_G_M:_G_M + 3], g[_G_B:_G_B + 3], g[_G_K:_G_K + 3], g[_G_KF:_G_KF + 3]
    ef = np.asarray(e_f, dtype=np.float64)
    force = Kf * (ef + sig(ef, a1)) if gains.force_term == "double" else Kf * ef
    u_r = np.asarray(rdd_d) + (B * sig(de_r, a2) + K * sig(e_r, a1) - force) / M
    q_de = np.asarray(q_de, dtype=np.float64)
    eta, eps = q_de[0], q_de[1:]
    eta_dot, eps_dot = error_rates(q_de, w_d, w_e)
    E = E_mat(eta, eps)
    Ed = E_mat(eta_dot, eps_dot)
    Mp, Bp, Kp = g[_G_MP:_G_MP + 3], g[_G_BP:_G_BP + 3], g[_G_KP:_G_KP + 3]
    inner = (Ed @ w_d + E @ wd_d - Ed.T @ w_e
             + 2.0 * (Bp * sig(eps_dot, a2) + Kp * sig(eps, a1)) / Mp)
    guard = abs(eta) < eta_min
    et = (eta_min if eta >= 0 else -eta_min) if guard else eta
    u_phi = E_inv_T(et, eps) @ inner
    return np.concatenate((u_r, u_phi)), bool(guard)


@dataclass(frozen=True)
class TaskFrame:
    """Planar-surface task coordinates (2.37): ``r_e = [n·p + a4, t1·p, t2·p]``.

    ``J_r = [n; t1; t2]`` is constant and orthonormal, so ``f_r = J_r⁻ᵀ f_e = J_r f_e``
    (the thesis's (2.41) prints ``J_r⁻¹``; forces map with ``J_r⁻ᵀ``). Defaults: the thesis wall
    ``y = −0.6`` m (2.107) with ``ψ = (p_x, p_z)``, as in the experiment (the thesis does not
    name the tangential coordinates of its simulations).
    """

    normal: tuple = (0.0, 1.0, 0.0)
    t1: tuple = (1.0, 0.0, 0.0)
    t2: tuple = (0.0, 0.0, 1.0)
    a4: float = 0.6
    J_r: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        Jr = np.array([self.normal, self.t1, self.t2], dtype=np.float64)
        if Jr.shape != (3, 3) or not np.allclose(Jr @ Jr.T, np.eye(3), atol=1e-12):
            raise ValueError(f"normal, t1, t2 must be orthonormal 3-vectors, got {Jr.tolist()}")
        if not np.isfinite(self.a4):
            raise ValueError(f"a4 must be finite, got {self.a4}")
        Jr.setflags(write=False)
        object.__setattr__(self, "J_r", Jr)

    def coords(self, p: Array) -> Array:
        """``r_e = Γ(p_e)``."""
        r = self.J_r @ p
        r[0] += self.a4
        return r


class TaskReferenceSample(Protocol):
    """What a reference returns at time ``t`` (any object with these attributes)."""

    r_d: Array        # (3,) task position [n, t1, t2]; normal entry unused when k_n = 0
    r_d_dot: Array    # (3,)
    r_d_ddot: Array   # (3,)
    f_d: Array        # (3,) desired task force [f_d,n, 0, 0]
    q_d: Array        # (4,)
    omega_d: Array    # (3,)
    omega_d_dot: Array  # (3,)


class ArmModel(Protocol):
    """The controller's (possibly perturbed) model of the arm.

    ``dynamics(q, u) -> (M, b)`` with ``b = C(q, u) u + g(q)``; ``kinematics(q, u) ->
    (p, R, J, Jdot_u)`` for the end-effector point (base frame, ``J`` geometric (2.14),
    rows ``[linear; angular]``); ``friction(u) -> τ_f`` (may return zeros).
    """

    n: int

    def dynamics(self, q: Array, u: Array) -> tuple[Array, Array]: ...

    def kinematics(self, q: Array, u: Array) -> tuple[Array, Array, Array, Array]: ...

    def friction(self, u: Array) -> Array: ...


@dataclass
class ControllerLog:
    """Last evaluation, for logging by the simulation loop."""

    t: float = np.nan
    u: Array = field(default_factory=lambda: np.zeros(6))
    q_e: Array = field(default_factory=lambda: np.zeros(4))
    q_de: Array = field(default_factory=lambda: np.zeros(4))
    r_e: Array = field(default_factory=lambda: np.zeros(3))
    f_r: Array = field(default_factory=lambda: np.zeros(3))
    tau_cmd: Array = field(default_factory=lambda: np.zeros(0))
    saturated: bool = False
    guard: bool = False
    guard_count: int = 0


class HybridImpedanceController:
    """FT-HIC / linear HIC on an arm, behind :class:`nsmb.control.base.Controller`.

    Per step: kinematics and the sign-continuous ``q_e``, errors, ``u`` from (2.56) and (2.53),
    ``τ`` from (2.45) with the controller's model, then saturation.

    Parameters
    ----------
    model : ArmModel
        The controller's model (``M̂, Ĉ, ĝ, τ̂_f``), possibly perturbed.
    gains : ImpedanceGains
        Gains and exponents.
    frame : TaskFrame
        Surface geometry (only the normal direction matters to the law).
    reference : callable
        ``reference(t) -> TaskReferenceSample``.
    force_sensor : callable, optional
        ``force_sensor(t, q, u) -> F_e`` (6,), the wrench on the surface in the base frame.
        Used when ``sensors.extra`` has no ``"F_e"``.
    tau_max : (n,) array_like, optional
        Actuator limits (symmetric); ``None`` = no saturation.
    eta_min : float
        Singularity guard: ``|η_de| < η_min`` uses ``±η_min`` in ``E⁻ᵀ`` (the thesis leaves
        the handling of ``η_de = 0`` to its ref. [89]).
    q_e0 : (4,) array_like, optional
        Initial sign branch of ``q_e`` (the thesis's ``[-0.5, 0.5, 0.5, 0.5]``, although it states
        ``η ≥ 0``; the law is invariant under ``q_de -> -q_de``).
    """

    def __init__(
        self,
        model: ArmModel,
        gains: ImpedanceGains,
        frame: TaskFrame,
        reference: Callable[[float], TaskReferenceSample],
        *,
        force_sensor: Callable[[float, Array, Array], Array] | None = None,
        tau_max: ArrayLike | None = None,
        eta_min: float = 0.05,
        q_e0: ArrayLike | None = None,
    ) -> None:
        if not (np.isfinite(eta_min) and 0.0 < eta_min < 1.0):
            raise ValueError(f"eta_min must be in (0, 1), got {eta_min}")
        self.model = model
        self.gains = gains
        self.frame = frame
        self.reference = reference
        self.force_sensor = force_sensor
        self.eta_min = float(eta_min)
        if tau_max is not None:
            tm = np.asarray(tau_max, dtype=np.float64)
            if tm.shape != (model.n,) or np.any(~(tm > 0)):
                raise ValueError(f"tau_max must be {model.n} positive limits, got {tm}")
            self.tau_max = tm
        else:
            self.tau_max = None
        self.q_e0 = None if q_e0 is None else np.asarray(q_e0, dtype=np.float64)
        self._u = np.zeros(6)
        self._Jbb = np.zeros((6, model.n))
        self.log = ControllerLog()
        self.reset()

    def reset(self) -> None:
        """Restart the quaternion sign branch and the guard counter."""
        self._q_prev = None if self.q_e0 is None else self.q_e0.copy()
        self.log = ControllerLog()

    def measured_wrench(self, t: float, q: Array, u: Array, sensors: Sensors | None) -> Array:
        """``F_e`` from ``sensors.extra["F_e"]`` or the force sensor callable (else zeros)."""
        if sensors is not None and "F_e" in sensors.extra:
            return np.asarray(sensors.extra["F_e"], dtype=np.float64)
        if self.force_sensor is not None:
            return self.force_sensor(t, q, u)
        return np.zeros(6)

    def task_state(self, q: Array, u: Array) -> tuple:
        """Kinematics, ``J``, ``J̇θ̇``, sign-continuous ``q_e``, ``r_e``, ``f_r`` (advances the
        ``q_e`` sign branch)."""
        p, R, J, Jdu = self.model.kinematics(q, u)
        q_e = quat_from_rot(R, self._q_prev)
        return p, R, J, Jdu, q_e

    def __call__(self, t: float, q: Array, u: Array, sensors: Sensors | None = None) -> Array:
        """Joint torque (2.45) at ``(t, q, u)``."""
        q = np.asarray(q, dtype=np.float64)
        u = np.asarray(u, dtype=np.float64)
        p, R, J, Jdu, q_e = self.task_state(q, u)
        self._q_prev = q_e
        F_e = self.measured_wrench(t, q, u, sensors)
        Jr = self.frame.J_r
        r_e = self.frame.coords(p)
        v = J @ u
        rdot_e = Jr @ v[:3]
        w_e = v[3:]
        f_r = Jr @ F_e[:3]
        ref = self.reference(t)
        q_de = quat_error(ref.q_d, q_e)
        e_r = ref.r_d - r_e
        de_r = ref.r_d_dot - rdot_e
        e_f = f_r - ref.f_d
        guard = task_law(self.gains.packed, e_r, de_r, e_f, ref.r_d_ddot, q_de, ref.omega_d,
                         ref.omega_d_dot, w_e, self.eta_min, self._u)
        # (2.45): tau = M Jbb^-1 (u - Jbb_dot qdot) + C qdot + tau_f + g + J^T F_e
        Jbb = self._Jbb
        Jbb[:3] = Jr @ J[:3]
        Jbb[3:] = J[3:]
        rhs = self._u.copy()
        rhs[:3] -= Jr @ Jdu[:3]
        rhs[3:] -= Jdu[3:]
        qdd = np.linalg.solve(Jbb, rhs)
        M, b = self.model.dynamics(q, u)
        tau = M @ qdd + b + self.model.friction(u) + J.T @ F_e
        tau_cmd = tau
        sat = False
        if self.tau_max is not None:
            tau = np.clip(tau, -self.tau_max, self.tau_max)
            sat = bool(np.any(tau != tau_cmd))
        lg = self.log
        lg.t, lg.u, lg.q_e, lg.q_de, lg.r_e, lg.f_r = t, self._u.copy(), q_e, q_de, r_e, f_r
        lg.tau_cmd, lg.saturated, lg.guard = tau_cmd, sat, bool(guard)
        lg.guard_count += int(guard)
        return tau

