"""Oracle: the decoupled (task-space) closed loop of FT-HIC (2.46).

With an exact model and no saturation, the inverse-dynamics law (2.45) turns the arm
into ``v̇ = u`` (2.46): a double integrator in the task coordinates, ``r̈_e = u_r`` and
``ω̇_e = u_φ``, with the orientation carried by ``q̇_e = ½ [0; ω_e] ⊗ q_e`` (2.18). The
wall enters only through the measured force ``f_r,n = k_e min(r_e,n − φ0, 0)`` (2.34) (the
force on the surface along the outward normal),
because the ``Jᵀ F_e`` feed-forward cancels the physical contact force.

:func:`simulate_taskspace` integrates this loop with fixed-step RK4 (continuous-time
controller: the law is evaluated at every stage) for constant references (study 1 /
App. B.1). It drives the same compiled :func:`nsmb.control.ft_impedance.task_law` as the
arm controller, so it tests the law itself, including (2.53)'s ``E⁻ᵀ`` algebra: the
rotational loop becomes (2.55) only if that algebra is right.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from nsmb.control.ft_impedance import ImpedanceGains, task_law
from nsmb.control.fthic_law import quat_error_into as _qerr

Array = NDArray[np.float64]

__all__ = ["TaskspaceResult", "simulate_taskspace"]


@njit(cache=True)
def _rhs(g, x, r_d, f_d, q_d, k_e, phi0, eta_min, w, out):
    # x = [r(3), rdot(3), q(4), omega(3)]
    e_r, de_r, e_f, zero3, q_de, w_e, u = w[0], w[1], w[2], w[3], w[4], w[5], w[6]
    for i in range(3):
        e_r[i] = r_d[i] - x[i]
        de_r[i] = -x[3 + i]
        w_e[i] = x[10 + i]
    h = x[0] - phi0
    e_f[0] = (k_e * h if h < 0.0 else 0.0) - f_d
    e_f[1] = 0.0
    e_f[2] = 0.0
    _qerr(q_d, x[6:10], q_de)
    guard = task_law(g, e_r, de_r, e_f, zero3, q_de, zero3, zero3, w_e, eta_min, u)
    for i in range(3):
        out[i] = x[3 + i]
        out[3 + i] = u[i]
        out[10 + i] = u[3 + i]
    # q_dot = 1/2 [0; w] ⊗ q
    q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
    w0, w1, w2 = x[10], x[11], x[12]
    out[6] = 0.5 * (-w0 * q1 - w1 * q2 - w2 * q3)
    out[7] = 0.5 * (w0 * q0 + w1 * q3 - w2 * q2)
    out[8] = 0.5 * (w1 * q0 + w2 * q1 - w0 * q3)
    out[9] = 0.5 * (w2 * q0 + w0 * q2 - w1 * q1)
    return guard


@njit(cache=True)
def _integrate(g, x0, r_d, f_d, q_d, k_e, phi0, eta_min, h, n_steps, every,
               rec_x, rec_ef, rec_u):
    n = x0.shape[0]
    x = x0.copy()
    k1 = np.zeros(n)
    k2 = np.zeros(n)
    k3 = np.zeros(n)
    k4 = np.zeros(n)
    xt = np.zeros(n)
    w = np.zeros((7, 6))
    wr = (w[0, :3], w[1, :3], w[2, :3], w[3, :3], w[4, :4], w[5, :3], w[6, :6])
    guards = 0
    j = 0
    for k in range(n_steps + 1):
        if k % every == 0:
            # record state, force error and the law at the recorded state
            _rhs(g, x, r_d, f_d, q_d, k_e, phi0, eta_min, wr, k1)
            rec_x[j] = x
            rec_ef[j] = wr[2][0]
            rec_u[j] = wr[6]
            j += 1
        if k == n_steps:
            break
        guards += _rhs(g, x, r_d, f_d, q_d, k_e, phi0, eta_min, wr, k1)
        for i in range(n):
            xt[i] = x[i] + 0.5 * h * k1[i]
        _rhs(g, xt, r_d, f_d, q_d, k_e, phi0, eta_min, wr, k2)
        for i in range(n):
            xt[i] = x[i] + 0.5 * h * k2[i]
        _rhs(g, xt, r_d, f_d, q_d, k_e, phi0, eta_min, wr, k3)
        for i in range(n):
            xt[i] = x[i] + h * k3[i]
        _rhs(g, xt, r_d, f_d, q_d, k_e, phi0, eta_min, wr, k4)
        for i in range(n):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        for i in range(n):
            if not np.isfinite(x[i]):
                return guards, k + 1
    return guards, -1


@dataclass(frozen=True)
class TaskspaceResult:
    """Recorded decoupled closed loop (every ``every``-th RK4 step).

    Attributes
    ----------
    t : (m,) ndarray
    r, r_dot : (m, 3) ndarray
        Task position ``[φ, ψ1, ψ2]`` and velocity.
    q_e, omega_e : (m, 4), (m, 3) ndarray
    q_de : (m, 4) ndarray
        ``q_d ⊗ q_e*``.
    e_t : (m, 2) ndarray
        Tangential error ``r_d,t − r_e,t``.
    e_f : (m,) ndarray
        Normal force error ``f_r,n − f_d,n`` (N).
    f_n : (m,) ndarray
        Measured normal force ``k_e min(φ − φ0, 0)``.
    u : (m, 6) ndarray
        Task acceleration at the recorded states.
    guard_steps : int
        RK4 steps whose first stage had the ``η_de`` guard active.
    """

    t: Array
    r: Array
    r_dot: Array
    q_e: Array
    omega_e: Array
    q_de: Array
    e_t: Array
    e_f: Array
    f_n: Array
    u: Array
    guard_steps: int

    def contact_onsets(self) -> Array:
        """Times at which ``f_n`` becomes nonzero (impacts on the compliant wall)."""
        c = self.f_n < 0.0
        idx = np.flatnonzero(c[1:] & ~c[:-1]) + 1
        return self.t[idx]

    def time_below(self, err: Array, tol: float) -> float:
        """First time after which ``|err|`` (max over columns) stays below ``tol`` (inf: never)."""
        e = np.abs(err)
        if e.ndim > 1:
            e = e.max(axis=1)
        above = np.flatnonzero(e >= tol)
        if above.size == 0:
            return float(self.t[0])
        if above[-1] == e.size - 1:
            return float("inf")
        return float(self.t[above[-1] + 1])


def simulate_taskspace(
    gains: ImpedanceGains,
    *,
    r0: ArrayLike = (0.05, 0.17, 0.014),
    q_e0: ArrayLike = (-0.5, 0.5, 0.5, 0.5),
    r_d: ArrayLike = (0.0, 0.20, 0.044),
    f_d: float = -10.0,
    q_d: ArrayLike = (-0.0970, 0.8789, -0.2313, -0.4058),
    k_e: float = 1e5,
    phi0: float = 0.0,
    t_final: float = 1.5,
    h: float = 1e-5,
    every: int = 10,
    r_dot0: ArrayLike = (0.0, 0.0, 0.0),
    omega0: ArrayLike = (0.0, 0.0, 0.0),
    eta_min: float = 0.05,
) -> TaskspaceResult:
    """Integrate the decoupled closed loop (N1) for constant references with RK4.

    Defaults are study 1 / App. B.1: start 5 cm from the wall, ``+3`` cm
    tangential set-point, ``f_d,n = −10`` N, the thesis ``q_e(0)`` and (normalised) ``q_d``.

    Parameters
    ----------
    gains : ImpedanceGains
    r0 : (3,) array_like
        Initial task position ``[φ, p_x, p_z]``.
    k_e, phi0 : float
        Wall stiffness (N/m) and rest offset (m), both unknown to the controller.
    h : float
        RK4 step (s); ``every`` sets the recording decimation.

    Raises
    ------
    ValueError
        A non-finite or non-positive ``k_e``, ``t_final``, ``h``, a non-finite initial
        state or reference, ``every < 1``.
    FloatingPointError
        The state turned non-finite (the loop stops at that step).
    """
    for name, val in (("k_e", k_e), ("t_final", t_final), ("h", h)):
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"{name} must be finite and > 0, got {val}")
    if int(every) < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    for name, val in (("r0", r0), ("r_dot0", r_dot0), ("q_e0", q_e0), ("omega0", omega0),
                      ("r_d", r_d), ("q_d", q_d), ("f_d", f_d)):
        if not np.all(np.isfinite(np.asarray(val, dtype=float))):
            raise ValueError(f"{name} must be finite, got {val!r}")
    qd = np.asarray(q_d, dtype=np.float64)
    qd = qd / np.linalg.norm(qd)
    x0 = np.concatenate([np.asarray(r0, float), np.asarray(r_dot0, float),
                         np.asarray(q_e0, float), np.asarray(omega0, float)])
    if x0.shape != (13,):
        raise ValueError(
            f"r0, r_dot0, omega0 must be 3-vectors and q_e0 a 4-vector, got {x0.shape}")
    n_steps = int(round(t_final / h))
    every = int(every)
    m = n_steps // every + 1
    rec_x = np.zeros((m, 13))
    rec_ef = np.zeros(m)
    rec_u = np.zeros((m, 6))
    rd = np.asarray(r_d, dtype=np.float64)
    guards, failed = _integrate(gains.packed, x0, rd, float(f_d), qd, float(k_e), float(phi0),
                                float(eta_min), float(h), n_steps, every, rec_x, rec_ef, rec_u)
    if failed >= 0:
        raise FloatingPointError(f"task-space loop diverged at step {failed} "
                                 f"(t = {failed * h:.6f} s): non-finite state")
    t = np.arange(m) * every * h
    q_e = rec_x[:, 6:10]
    q_de = np.empty((m, 4))
    for i in range(m):
        _qerr(qd, q_e[i], q_de[i])
    return TaskspaceResult(
        t=t, r=rec_x[:, :3], r_dot=rec_x[:, 3:6], q_e=q_e, omega_e=rec_x[:, 10:],
        q_de=q_de, e_t=rd[1:] - rec_x[:, 1:3], e_f=rec_ef, f_n=rec_ef + f_d, u=rec_u,
        guard_steps=int(guards),
    )
