"""Oracle: the arm + wall closed loop integrated by a plain fixed-step loop in Python.

An implementation independent of the engine that the tests compare it with. The controller
object (:class:`~nsmb.control.ft_impedance.HybridImpedanceController`) is called through the
controller interface with the true wall wrench (:class:`nsmb.studies.ft_impedance.arm.
CompliantWall`) as its sensor. Two schemes:

* ``"rk4"``: classical RK4 with the controller evaluated at every stage
  (a continuous-time controller; the accurate mode for the N checks). Joint friction must
  then be smooth (``tanh``) or absent.
* ``"semi-implicit"``: the controller is sampled once per step (zero-order hold) and the
  plant takes a semi-implicit Euler step, implicit in the joint velocity for the viscous
  and the set-valued Coulomb friction (solved by projected Gauss–Seidel on the friction
  impulses), then ``θ⁺ = θ + h θ̇⁺``. Without the viscous term this is, in the midpoint
  variables, the engine's midpoint step; with it the two differ at first order in ``h``.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from nsmb.control.base import Sensors
from nsmb.control.ft_impedance import HybridImpedanceController
from nsmb.robots import SerialChain
from nsmb.robots.dynamics import fk, jacobian, jdot_qdot, mass_bias
from nsmb.studies.ft_impedance.arm import CompliantWall
from nsmb.studies.ft_impedance.result import ArmRun, xi_tilde_of

Array = NDArray[np.float64]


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


def check_run_args(chain: SerialChain, q0: ArrayLike, u0: ArrayLike | None, *, t_final: float,
                   h: float, scheme: str, every: int) -> tuple[Array, Array]:
    """Validate the arguments of :func:`simulate_arm`.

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
