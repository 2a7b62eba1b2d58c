"""Reference trajectories of thesis ch. 2 and App. G.

* :class:`JerkLimitedProfile` — the third-order (jerk-limited) point-to-point profile
  of App. G, restated with the durations (G.5)–(G.7) computed from the displacement and
  the bounds v̄, ā, j̄ (the printed (G.1)–(G.7) have wrong cubic terms, a wrong ``v_5`` and
  circular durations).
* :func:`quintic` — rest-to-rest fifth-order polynomial (study 2 of Sec. 2.7).
* :func:`cycloidal` — the joint move (2.110).
* :func:`half_circle` — the whiteboard half circle of Sec. 2.8.2.
* :class:`Study2Reference` — tangential, force and orientation references of study 2
  (Sec. 2.7, Figs. 2.6–2.9), with ``q_d`` integrated from (2.108).

Every reference returns position, velocity and acceleration together.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from nsmb.quaternion import T_mat

Array = NDArray[np.float64]

__all__ = [
    "JerkLimitedProfile",
    "quintic",
    "cycloidal",
    "half_circle",
    "Study2Reference",
]


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return value


def _finite_array(name: str, value: ArrayLike, shape: tuple[int, ...] | None = None) -> Array:
    """``value`` as a float64 array, finite (and of ``shape`` if given), else ``ValueError``."""
    a = np.asarray(value, dtype=np.float64)
    if shape is not None and a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return a


def _endpoints(n0: str, v0: ArrayLike, n1: str, v1: ArrayLike) -> tuple[Array, Array]:
    a = _finite_array(n0, v0)
    return a, _finite_array(n1, v1, a.shape)


@dataclass(frozen=True)
class JerkLimitedProfile:
    """Jerk-limited rest-to-rest profile of App. G, corrected (durations (G.5)–(G.7) from the
    displacement and the bounds).

    Seven phases (jerk +j̄, accel ā, jerk −j̄, cruise v̄, jerk −j̄, decel −ā, jerk +j̄)
    with durations ``t_j = ā/j̄`` (G.5), ``t_a = v̄/ā − ā/j̄`` (G.6) and
    ``t_v = D/v̄ − v̄/ā − ā/j̄`` (G.7); total ``T = D/v̄ + v̄/ā + ā/j̄``.

    Parameters
    ----------
    t0 : float
        Start time (s).
    p0 : float
        Start position.
    D : float
        Signed displacement ``p7 − p0`` (nonzero; negative mirrors the profile).
    v_max, a_max, j_max : float
        Bounds v̄, ā, j̄ (> 0).

    Raises
    ------
    ValueError
        If ``v_max < a_max²/j_max`` or ``|D| < v_max (v_max/a_max + a_max/j_max)``
        (the full seven-phase profile does not exist; the thesis gives no reduced one).
    """

    t0: float
    p0: float
    D: float
    v_max: float
    a_max: float
    j_max: float
    _t: Array = field(init=False, repr=False, compare=False)
    _p: Array = field(init=False, repr=False, compare=False)
    _v: Array = field(init=False, repr=False, compare=False)
    _a: Array = field(init=False, repr=False, compare=False)
    _j: Array = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        v, a, j = (_positive(n, x) for n, x in
                   (("v_max", self.v_max), ("a_max", self.a_max), ("j_max", self.j_max)))
        if not (np.isfinite(self.t0) and np.isfinite(self.p0)):
            raise ValueError(f"t0 and p0 must be finite, got {self.t0}, {self.p0}")
        if not (np.isfinite(self.D) and self.D != 0.0):
            raise ValueError(f"D must be finite and nonzero, got {self.D}")
        if v < a * a / j:
            raise ValueError(f"v_max must be >= a_max^2/j_max = {a * a / j}, got {v} (G.6)")
        d = abs(float(self.D))
        d_min = v * (v / a + a / j)
        if d < d_min:
            raise ValueError(f"|D| must be >= v_max (v_max/a_max + a_max/j_max) = {d_min}, got {d}")
        tj = a / j
        ta = v / a - a / j
        tv = d / v - v / a - a / j
        durations = [tj, ta, tj, tv, tj, ta, tj]
        jerk = np.array([j, 0.0, -j, 0.0, -j, 0.0, j])
        # Integrate the piecewise-constant jerk exactly from rest: knot states (p, v, a).
        t = np.empty(8)
        p = np.empty(8)
        vel = np.empty(8)
        acc = np.empty(8)
        t[0], p[0], vel[0], acc[0] = float(self.t0), 0.0, 0.0, 0.0
        for i, dt in enumerate(durations):
            t[i + 1] = t[i] + dt
            acc[i + 1] = acc[i] + jerk[i] * dt
            vel[i + 1] = vel[i] + acc[i] * dt + 0.5 * jerk[i] * dt**2
            p[i + 1] = p[i] + vel[i] * dt + 0.5 * acc[i] * dt**2 + jerk[i] * dt**3 / 6.0
        object.__setattr__(self, "_t", t)
        object.__setattr__(self, "_p", p)
        object.__setattr__(self, "_v", vel)
        object.__setattr__(self, "_a", acc)
        object.__setattr__(self, "_j", jerk)

    @property
    def switch_times(self) -> Array:
        """``t_0, ..., t_7``."""
        return self._t.copy()

    @property
    def duration(self) -> float:
        """``t_7 − t_0 = |D|/v̄ + v̄/ā + ā/j̄``."""
        return float(self._t[7] - self._t[0])

    def knots(self) -> tuple[Array, Array]:
        """``(p_i, v_i)`` at the switch times, in the thesis's (G.2)–(G.4) closed forms.

        Computed independently of the exact integration used by :meth:`evaluate`
        (the tests compare the two).
        """
        v, a, j = self.v_max, self.a_max, self.j_max
        tj, ta = a / j, v / a - a / j
        tv = abs(self.D) / v - v / a - a / j
        v1 = 0.5 * j * tj**2
        v2 = a * ta + v1
        v5 = v - 0.5 * j * tj**2
        v6 = v5 - a * ta
        p1 = j * tj**3 / 6.0
        p2 = p1 + v1 * ta + 0.5 * a * ta**2
        p3 = p2 + v2 * tj + 0.5 * a * tj**2 - j * tj**3 / 6.0
        p4 = p3 + v * tv
        p5 = p4 + v * tj - j * tj**3 / 6.0
        p6 = p5 + v5 * ta - 0.5 * a * ta**2
        p7 = p6 + v6 * tj - 0.5 * a * tj**2 + j * tj**3 / 6.0
        s = np.sign(self.D)
        pos = self.p0 + s * np.array([0.0, p1, p2, p3, p4, p5, p6, p7])
        vel = s * np.array([0.0, v1, v2, v, v, v5, v6, 0.0])
        return pos, vel

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        """Position, velocity, acceleration and jerk at ``t`` (scalar or array).

        Holds ``p0`` before ``t0`` and ``p0 + D`` after ``t7`` (segments (G.1), corrected).
        """
        tt = np.asarray(t, dtype=np.float64)
        ti = np.clip(tt, self._t[0], self._t[7])
        k = np.clip(np.searchsorted(self._t, ti, side="right") - 1, 0, 6)
        tau = ti - self._t[k]
        jk = self._j[k]
        a = self._a[k] + jk * tau
        v = self._v[k] + self._a[k] * tau + 0.5 * jk * tau**2
        p = self._p[k] + self._v[k] * tau + 0.5 * self._a[k] * tau**2 + jk * tau**3 / 6.0
        inside = (tt >= self._t[0]) & (tt <= self._t[7])
        jerk = np.where(inside, jk, 0.0)
        s = np.sign(self.D)
        return self.p0 + s * p, s * v, s * a, s * jerk


def quintic(t: ArrayLike, t1: float, r0: ArrayLike, r1: ArrayLike) -> tuple[Array, Array, Array]:
    """Rest-to-rest quintic ``r0 + (r1 − r0)(10 s³ − 15 s⁴ + 6 s⁵)``, ``s = t/t1``.

    Holds ``r0`` for ``t <= 0`` and ``r1`` for ``t >= t1``. Returns ``(r, r_dot, r_ddot)``
    with shape ``(..., len(r0))``.
    """
    t1 = _positive("t1", t1)
    r0, r1 = _endpoints("r0", r0, "r1", r1)
    dr = r1 - r0
    s = np.clip(_finite_array("t", t) / t1, 0.0, 1.0)[..., None]
    b = 10 * s**3 - 15 * s**4 + 6 * s**5
    bd = (30 * s**2 - 60 * s**3 + 30 * s**4) / t1
    bdd = (60 * s - 180 * s**2 + 120 * s**3) / t1**2
    return r0 + dr * b, dr * bd, dr * bdd


def cycloidal(
    t: ArrayLike, t_f: float, x_ini: ArrayLike, x_fin: ArrayLike
) -> tuple[Array, Array, Array]:
    """Cycloidal move (2.110): ``(x_fin − x_ini)/t_f (t − sin(2πt/t_f)/(2π/t_f)) + x_ini``.

    ``t`` is measured from the start of the segment and clipped to ``[0, t_f]``.
    """
    t_f = _positive("t_f", t_f)
    x_ini, x_fin = _endpoints("x_ini", x_ini, "x_fin", x_fin)
    dx = x_fin - x_ini
    tt = np.clip(_finite_array("t", t), 0.0, t_f)[..., None]
    w = 2.0 * np.pi / t_f
    pos = dx / t_f * (tt - np.sin(w * tt) / w) + x_ini
    vel = dx / t_f * (1.0 - np.cos(w * tt))
    acc = dx / t_f * w * np.sin(w * tt)
    return pos, vel, acc


def half_circle(
    sigma: ArrayLike,
    sigma_dot: ArrayLike,
    sigma_ddot: ArrayLike,
    center_start: ArrayLike,
    radius: float,
    varpi0: float = -0.5 * np.pi,
) -> tuple[Array, Array, Array]:
    """Half circle of Sec. 2.8.2, parametrised by the path angle ``ς``.

    ``r = [r1c − R cos(ϖ0 + ς); r2c + R (1 + sin(ϖ0 + ς))]``; with ``ϖ0 = −π/2`` the
    start point is ``(r1c, r2c)``. ``ς, ς̇, ς̈`` typically come from
    :class:`JerkLimitedProfile`.
    """
    radius = _positive("radius", radius)
    c = _finite_array("center_start", center_start, (2,))
    ph = varpi0 + _finite_array("sigma", sigma)
    sd = _finite_array("sigma_dot", sigma_dot)
    sdd = _finite_array("sigma_ddot", sigma_ddot)
    s, co = np.sin(ph), np.cos(ph)
    r = np.stack((c[0] - radius * co, c[1] + radius * (1.0 + s)), axis=-1)
    rd = np.stack((radius * sd * s, radius * sd * co), axis=-1)
    rdd = np.stack((radius * sdd * s + radius * sd**2 * co,
                    radius * sdd * co - radius * sd**2 * s), axis=-1)
    return r, rd, rdd


class Study2Reference:
    """References of simulation study 2 (Sec. 2.7): tracking while in contact.

    * tangential: quintic from ``r_t0`` to ``r_t0 + offset`` on ``[0, t1]``, then
      ``r_t(t1) + 0.075 (1 − cos(t − t1))`` on both components;
    * force: ``f_d,n = f0 (1 + 0.5 sin t)`` with ``f0 = −10`` N;
    * orientation: ``ω_d = s(t) [0.2 cos 0.5t, 0.1 sin 0.5t, 0]``, ``s = 1 − exp(−0.1 t³)``,
      and ``q_d`` integrated from (2.108) with gain ``γ`` (DOP853, rtol 1e-12).

    Parameters
    ----------
    r_t0 : (2,) array_like
        Initial tangential position (m).
    q_d0 : (4,) array_like
        Initial desired quaternion.
    t_final : float
        Horizon over which ``q_d`` is pre-integrated (s).
    """

    def __init__(
        self,
        r_t0: ArrayLike,
        q_d0: ArrayLike,
        t_final: float,
        *,
        t1: float = 1.0,
        offset: ArrayLike = (0.03, 0.03),
        amplitude: float = 0.075,
        f0: float = -10.0,
        gamma: float = 10.0,
    ) -> None:
        self.r_t0 = np.asarray(r_t0, dtype=np.float64)
        self.r_t1 = self.r_t0 + np.asarray(offset, dtype=np.float64)
        self.t1 = _positive("t1", t1)
        self.amplitude = float(amplitude)
        self.f0 = float(f0)
        self.gamma = _positive("gamma", gamma)
        self.t_final = _positive("t_final", t_final)
        q0 = np.asarray(q_d0, dtype=np.float64)
        sol = solve_ivp(self._qdot, (0.0, self.t_final + 1e-9), q0, method="DOP853",
                        rtol=1e-12, atol=1e-14, dense_output=True)
        if not sol.success:
            raise RuntimeError(f"q_d integration failed: {sol.message}")
        self._q_sol = sol.sol

    @staticmethod
    def omega(t: float) -> tuple[Array, Array]:
        """``ω_d(t)`` and ``ω̇_d(t)``, base frame: the printed ω_d read as the vector
        ``s(t) [0.2 cos 0.5t, 0.1 sin 0.5t, 0]``, ``s = 1 − exp(−0.1 t³)``."""
        s = 1.0 - np.exp(-0.1 * t**3)
        sd = 0.3 * t**2 * np.exp(-0.1 * t**3)
        w = np.array([0.2 * np.cos(0.5 * t), 0.1 * np.sin(0.5 * t), 0.0])
        wd = np.array([-0.1 * np.sin(0.5 * t), 0.05 * np.cos(0.5 * t), 0.0])
        return s * w, sd * w + s * wd

    def _qdot(self, t: float, q: Array) -> Array:
        w, _ = self.omega(t)
        return 0.5 * T_mat(q) @ w + 0.5 * self.gamma * (1.0 - q @ q) * q

    def tangential(self, t: float) -> tuple[Array, Array, Array]:
        """``(r_d,t, ṙ_d,t, r̈_d,t)`` (2-vectors)."""
        if t <= self.t1:
            return quintic(t, self.t1, self.r_t0, self.r_t1)
        d = t - self.t1
        a = self.amplitude
        one = np.ones(2)
        return (self.r_t1 + a * (1.0 - np.cos(d)) * one, a * np.sin(d) * one,
                a * np.cos(d) * one)

    def table(self, times: ArrayLike) -> Array:
        """All references on ``times`` as rows ``[r_d (3), ṙ_d (3), r̈_d (3), f_d (3), q_d (4),
        ω_d (3), ω̇_d (3)]`` (task order ``[n, t1, t2]``, normal entries 0)."""
        t = np.asarray(times, dtype=np.float64)
        if t.max(initial=0.0) > self.t_final + 1e-9:
            raise ValueError(f"times must be <= t_final = {self.t_final}, got {t.max()}")
        out = np.zeros((t.size, 22))
        r, rd, rdd = quintic(t, self.t1, self.r_t0, self.r_t1)
        d = (t - self.t1)[:, None]
        late = (t > self.t1)[:, None]
        a = self.amplitude
        out[:, 1:3] = np.where(late, self.r_t1 + a * (1.0 - np.cos(d)), r)
        out[:, 4:6] = np.where(late, a * np.sin(d), rd)
        out[:, 7:9] = np.where(late, a * np.cos(d), rdd)
        out[:, 9] = self.f0 * (1.0 + 0.5 * np.sin(t))
        out[:, 12:16] = self._q_sol(np.maximum(t, 0.0)).T
        s = 1.0 - np.exp(-0.1 * t**3)
        sd = 0.3 * t**2 * np.exp(-0.1 * t**3)
        w = np.stack((0.2 * np.cos(0.5 * t), 0.1 * np.sin(0.5 * t), 0 * t), axis=1)
        wd = np.stack((-0.1 * np.sin(0.5 * t), 0.05 * np.cos(0.5 * t), 0 * t), axis=1)
        out[:, 16:19] = s[:, None] * w
        out[:, 19:22] = sd[:, None] * w + s[:, None] * wd
        return out

    def force(self, t: float) -> float:
        """``f_d,n(t) = f0 (1 + 0.5 sin t)``."""
        return self.f0 * (1.0 + 0.5 * np.sin(t))

    def orientation(self, t: float) -> tuple[Array, Array, Array]:
        """``(q_d, ω_d, ω̇_d)`` at ``t`` (``q_d`` from the pre-integrated (2.108))."""
        if t > self.t_final + 1e-9:
            raise ValueError(f"t must be <= t_final = {self.t_final}, got {t}")
        q = self._q_sol(max(t, 0.0))
        w, wd = self.omega(t)
        return q, w, wd
