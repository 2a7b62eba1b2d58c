"""Oracle: the closed chain of n arms rigidly grasping one object at the acceleration level.

The thesis's "procedure presented in [23]" made explicit, independent of the engine's
velocity-level weld rows: the tests compare the engine closure
(:func:`nsmb.studies.fixed_grasp.engine_closure.simulate_engine`) with it.

Joint-space form: the 6n grasp wrenches ``h`` (applied to the object) are solved at the
acceleration level from the differentiated closure (3.11),
``(J M⁻¹ Jᵀ + J_o M_o⁻¹ J_oᵀ) h = J M⁻¹(τ − b) + J̇q̇ − J̇_o ν_o − J_o M_o⁻¹ w_o + 2α ė + α² e``,
with Baumgarte stabilization of the pose closure error ``e`` (end-effector pose minus
object-implied pose). Wrist sensors follow
``τ_f ḣ_s = h − h_s``. Semi-implicit Euler; the controller is called once per step
(zero-order hold).

Reduced task-space form (for check B12): with exact inverse dynamics the closed loop of arm i is
``ν̇_i = u_i + Λ_i⁻¹(h_s,i − h_i)``, ``Λ_i = (J_i M_i⁻¹ J_iᵀ)⁻¹``, and ``ν_i = J_oi ν_o`` gives
``(M_o + Σ J_oiᵀ Λ_i J_oi) ν̇_o = Σ J_oiᵀ (h_s,i + Λ_i(u_i − J̇_oi ν_o)) + w_o``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import scipy.linalg as sla
from numba import njit
from numpy.typing import NDArray

from nsmb.control.base import Sensors
from nsmb.control.cooperative import CascadeController
from nsmb.grasp.kinematics import J_oi, J_oi_dot, decompose
from nsmb.grasp.so3 import cross, exp_so3, orthonormalize
from nsmb.studies.fixed_grasp.system import (
    FixedGraspResult,
    FixedGraspSystem,
    Recorder,
    closure_errors,
    initial_sensor_wrench,
)

Array = NDArray[np.float64]

#: the Baumgarte gain α of the acceleration-level closure (s⁻¹)
BAUMGARTE = 200.0

def _hext(system: FixedGraspSystem, chi_o: Array, nu_o: Array) -> tuple[Array, float]:
    if system.env is None:
        return np.zeros(6), 0.0
    return system.env.wrench(chi_o[2], nu_o[2]), float(system.env.in_contact(chi_o[2]))


def _commanded_hext(system: FixedGraspSystem, ctrl: CascadeController) -> Array:
    if system.env is None:
        return np.zeros(6)
    return system.env.commanded_wrench(ctrl.log.x_oc[2], ctrl.log.xd_oc[2])



def simulate_joint_space(
    system: FixedGraspSystem,
    controller: CascadeController,
    *,
    h: float = 1e-4,
    t_final: float = 1.0,
    record_every: int = 10,
    blowup: float = 1e4,
    use_kernel: bool = True,
    baumgarte: float = BAUMGARTE,
) -> FixedGraspResult:
    """Integrate the joint-space closed chain with the cascade controller.

    Stops early with ``status = "diverged at t=…"`` if a grasp wrench exceeds ``blowup`` or turns
    non-finite; ``status = "singular"`` if the Delassus-type matrix A loses positive definiteness.
    """
    solve_fn = constrained_kernel if use_kernel else constrained_numpy
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h must be > 0, got {h}")
    if not (np.isfinite(t_final) and t_final >= 0):
        raise ValueError(f"t_final must be >= 0, got {t_final}")
    if record_every < 1:
        raise ValueError(f"record_every must be >= 1, got {record_every}")
    arms = system.arms
    n = len(arms)
    nj = [a.n_joints for a in arms]
    sl, k0 = [], 0
    for m in nj:
        sl.append(slice(k0, k0 + m))
        k0 += m
    nq = k0
    q = np.concatenate(system.q0).astype(float)
    u = np.zeros(nq)
    chi_o = np.asarray(system.chi_o0, dtype=float).copy()
    R_o = np.asarray(system.R_o0, dtype=float).copy()
    nu_o = np.zeros(6)
    p_loc, R_oi = system.grasp_constants()
    ps0 = [system.R_o0 @ Roi @ pl for Roi, pl in zip(R_oi, p_loc, strict=True)]
    h_s = initial_sensor_wrench(system, ps0)
    h_act = h_s.copy()
    if not (np.isfinite(baumgarte) and baumgarte >= 0):
        raise ValueError(f"baumgarte must be >= 0, got {baumgarte}")
    alpha = baumgarte
    beta = min(h / system.tau_f, 1.0)
    controller.reset()
    n_steps = int(round(t_final / h))
    rec = Recorder(n_steps // record_every + 2, nq, 6 * n)
    status = "ok"
    sensors = Sensors(h=h, extra={})
    t0 = time.perf_counter()
    k = 0
    for k in range(n_steps + 1):
        t = k * h
        evals = [a.evaluate(q[s], u[s]) for a, s in zip(arms, sl, strict=True)]
        ps = [R_o @ Roi @ pl for Roi, pl in zip(R_oi, p_loc, strict=True)]
        h_ext, sig = _hext(system, chi_o, nu_o)
        if k == n_steps:
            # final record only (controller logs refreshed to time t)
            _refresh_log(controller, t)
            _record(rec, system, controller, t, q, u, chi_o, R_o, nu_o, h_act, h_s, h_ext, sig,
                    evals, ps, p_loc, R_oi, None)
            break
        sensors.extra["wrench"] = h_s
        sensors.extra["arm_eval"] = evals
        tau = controller(t, q, u, sensors)
        taus = [tau[s] for s in sl]
        h_act, qdd_l, nud_o, piv = solve_fn(
            system, evals, taus, u, sl, chi_o, R_o, nu_o, p_loc, R_oi, h_ext, alpha
        )
        if not piv > 0:
            status = f"singular constraint matrix at t={t:.6g}"
            break
        if not np.all(np.isfinite(h_act)) or np.max(np.abs(h_act)) > blowup:
            status = f"diverged at t={t:.6g} (max |h| = {np.max(np.abs(h_act)):.3g})"
            break
        qdd = np.concatenate(qdd_l)
        if k % record_every == 0:
            _record(rec, system, controller, t, q, u, chi_o, R_o, nu_o, h_act, h_s, h_ext, sig,
                    evals, ps, p_loc, R_oi, nud_o)
        # sensors and semi-implicit Euler
        h_s = h_s + beta * (h_act - h_s)
        u = u + h * qdd
        q = q + h * u
        nu_o = nu_o + h * nud_o
        chi_o = chi_o + h * nu_o[:3]
        R_o = exp_so3(nu_o[3:] * h) @ R_o
        if k % 1000 == 0:
            R_o = orthonormalize(R_o)
    wall = time.perf_counter() - t0
    return rec.result(
        status=status,
        steps=k,
        loop_wall_s=wall,
        meta={
            "h": h,
            "t_final": t_final,
            "form": "joint-space",
            "baumgarte": alpha,
            "tau_f": system.tau_f,
        },
    )


def _refresh_log(ctrl: CascadeController, t: float) -> None:
    lg = ctrl.log
    lg.x_oc, lg.xd_oc, _ = ctrl.commanded(t)
    lg.x_od = ctrl.x_od.copy()


def simulate_task_space(
    system: FixedGraspSystem,
    controller: CascadeController,
    *,
    h: float = 1e-4,
    t_final: float = 0.1,
    record_every: int = 10,
) -> FixedGraspResult:
    """Reduced task-space form (a cross-check of the joint-space form): object + sensors, arms
    slaved to the object.

    With exact inverse dynamics each arm obeys ``ν̇_i = u_i + Λ_i⁻¹(h_s,i − h_i)``; eliminating
    ``h_i`` with ``ν_i = J_oi ν_o`` gives the object equation
    ``(M_o + Σ J_oiᵀ Λ_i J_oi) ν̇_o = Σ J_oiᵀ (h_s,i + Λ_i(u_i − J̇_oi ν_o)) + w_o``. The joints are
    carried along by ``q̇_i = J_i⁻¹ J_oi ν_o`` only to evaluate ``Λ_i(q)`` and the controller.

    Stops early with ``status = "non-finite at t=…"`` when the object acceleration or a grasp
    wrench is not finite (the last record is the step before).
    """
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h must be > 0, got {h}")
    arms = system.arms
    n = len(arms)
    sl = [slice(6 * i, 6 * i + 6) for i in range(n)]
    q = np.concatenate(system.q0).astype(float)
    chi_o = np.asarray(system.chi_o0, dtype=float).copy()
    R_o = np.asarray(system.R_o0, dtype=float).copy()
    nu_o = np.zeros(6)
    p_loc, R_oi = system.grasp_constants()
    ps = [R_o @ Roi @ pl for Roi, pl in zip(R_oi, p_loc, strict=True)]
    h_s = initial_sensor_wrench(system, ps)
    h_act = h_s.copy()
    beta = min(h / system.tau_f, 1.0)
    controller.reset()
    n_steps = int(round(t_final / h))
    rec = Recorder(n_steps // record_every + 2, 6 * n, 6 * n)
    sensors = Sensors(h=h, extra={})
    status = "ok"
    t0 = time.perf_counter()
    k = 0
    for k in range(n_steps + 1):
        t = k * h
        ps = [R_o @ Roi @ pl for Roi, pl in zip(R_oi, p_loc, strict=True)]
        Jois = [J_oi(p) for p in ps]
        u = np.zeros(6 * n)
        evals = []
        for i, a in enumerate(arms):
            ev0 = a.evaluate(q[sl[i]], u[sl[i]])
            u[sl[i]] = np.linalg.solve(ev0.J, Jois[i] @ nu_o)
            evals.append(a.evaluate(q[sl[i]], u[sl[i]]))
        h_ext, sig = _hext(system, chi_o, nu_o)
        if k == n_steps:
            _refresh_log(controller, t)
            _record(rec, system, controller, t, q, u, chi_o, R_o, nu_o, h_act, h_s, h_ext, sig,
                    evals, ps, p_loc, R_oi, None)  # fmt: skip
            break
        sensors.extra["wrench"] = h_s
        sensors.extra["arm_eval"] = evals
        controller(t, q, u, sensors)
        u_task = controller.log.u_task
        M_o = system.obj.mass_matrix(R_o)
        w_o = system.obj.free_wrench(R_o, nu_o[3:], h_ext, system.gravity)
        Ma = M_o.copy()
        rhs = w_o.copy()
        Lams, jds = [], []
        for i, ev in enumerate(evals):
            Lam = np.linalg.inv(ev.J @ np.linalg.solve(ev.M, ev.J.T))
            jd = J_oi_dot(ps[i], nu_o[3:]) @ nu_o
            Lams.append(Lam)
            jds.append(jd)
            Ma += Jois[i].T @ Lam @ Jois[i]
            rhs += Jois[i].T @ (h_s[sl[i]] + Lam @ (u_task[i] - jd))
        nud_o = np.linalg.solve(Ma, rhs)
        for i in range(n):
            h_act[sl[i]] = h_s[sl[i]] - Lams[i] @ (Jois[i] @ nud_o + jds[i] - u_task[i])
        if not (np.all(np.isfinite(nud_o)) and np.all(np.isfinite(h_act))):
            status = f"non-finite at t={t:.6g} (object acceleration or grasp wrench)"
            break
        if k % record_every == 0:
            _record(rec, system, controller, t, q, u, chi_o, R_o, nu_o, h_act, h_s, h_ext, sig,
                    evals, ps, p_loc, R_oi, nud_o)  # fmt: skip
        h_s = h_s + beta * (h_act - h_s)
        nu_o = nu_o + h * nud_o
        chi_o = chi_o + h * nu_o[:3]
        R_o = exp_so3(nu_o[3:] * h) @ R_o
        for i, ev in enumerate(evals):
            q[sl[i]] = q[sl[i]] + h * np.linalg.solve(ev.J, J_oi(ps[i]) @ nu_o)
    wall = time.perf_counter() - t0
    return rec.result(status=status, steps=k, loop_wall_s=wall,
                      meta={"h": h, "t_final": t_final, "form": "task-space"})  # fmt: skip


def constrained_numpy(system, evals, taus, u, sl, chi_o, R_o, nu_o, p_loc, R_oi, h_ext,
                      alpha=BAUMGARTE):
    """Plain-numpy twin of :func:`constrained_step` (Baumgarte gain ``alpha``)."""
    ps = [R_o @ Roi @ pl for Roi, pl in zip(R_oi, p_loc, strict=True)]
    M_o = system.obj.mass_matrix(R_o)
    w_o = system.obj.free_wrench(R_o, nu_o[3:], h_ext, system.gravity)
    Jo = np.vstack([J_oi(p) for p in ps])
    Jod_nu = np.concatenate([J_oi_dot(p, nu_o[3:]) @ nu_o for p in ps])
    Mo_inv = np.linalg.inv(M_o)
    A = Jo @ Mo_inv @ Jo.T
    rhs = -Jod_nu - Jo @ (Mo_inv @ w_o)
    X = []
    for i, ev in enumerate(evals):
        cf = sla.cho_factor(ev.M)
        Xi = sla.cho_solve(cf, np.column_stack([ev.J.T, taus[i] - ev.b]))
        X.append(Xi)
        r = slice(6 * i, 6 * i + 6)
        A[r, r] += ev.J @ Xi[:, :6]
        rhs[r] += ev.J @ Xi[:, 6] + ev.Jdqd
    e = closure_errors([ev.chi for ev in evals], [ev.R for ev in evals], chi_o, R_o, p_loc, R_oi)
    ed = np.concatenate([ev.J @ u[s] for ev, s in zip(evals, sl, strict=True)]) - Jo @ nu_o
    rhs += 2 * alpha * ed + alpha**2 * e
    A = 0.5 * (A + A.T)
    piv = float(np.linalg.eigvalsh(A).min())
    if piv <= 0:
        return np.zeros(len(rhs)), [], np.zeros(6), piv
    h_act = sla.cho_solve(sla.cho_factor(A), rhs)
    nud_o = Mo_inv @ (Jo.T @ h_act + w_o)
    qdd = [Xi[:, 6] - Xi[:, :6] @ h_act[6 * i : 6 * i + 6] for i, Xi in enumerate(X)]
    return h_act, qdd, nud_o, piv


def constrained_kernel(system, evals, taus, u, sl, chi_o, R_o, nu_o, p_loc, R_oi, h_ext,
                       alpha=BAUMGARTE):
    """Numba path of the acceleration-level solve (same outputs as :func:`constrained_numpy`)."""
    n = len(evals)
    h_out, qdd, nud, e = np.zeros(6 * n), np.zeros((n, 6)), np.zeros(6), np.zeros(6 * n)
    piv = constrained_step(
        np.array([ev.M for ev in evals]), np.array([ev.b for ev in evals]),
        np.array([ev.J for ev in evals]), np.array([ev.Jdqd for ev in evals]),
        np.array(taus), np.array([u[s] for s in sl]), np.array([ev.chi for ev in evals]),
        np.array([ev.R for ev in evals]), chi_o, R_o, nu_o, np.array(p_loc), np.array(R_oi),
        system.obj.inertia_body, system.obj.mass, system.gravity, h_ext, alpha,
        h_out, qdd, nud, e,
    )  # fmt: skip
    return h_out, list(qdd), nud, piv


def _record(
    rec,
    system,
    ctrl,
    t,
    q,
    u,
    chi_o,
    R_o,
    nu_o,
    h_act,
    h_s,
    h_ext,
    sig,
    evals,
    ps,
    p_loc,
    R_oi,
    nud_o,
) -> None:
    _, h_I = decompose(h_act, ps)
    e = closure_errors([ev.chi for ev in evals], [ev.R for ev in evals], chi_o, R_o, p_loc, R_oi)
    n = len(evals)
    e_p = max(float(np.linalg.norm(e[6 * i : 6 * i + 3])) for i in range(n))
    e_R = max(float(np.linalg.norm(e[6 * i + 3 : 6 * i + 6])) for i in range(n))
    res = 0.0
    if nud_o is not None:
        res = newton_euler_residual(system, chi_o, R_o, nu_o, nud_o, h_act, ps, h_ext)
    rec.put(
        t=t,
        q=q,
        u=u,
        chi_o=chi_o,
        R_o=R_o,
        nu_o=nu_o,
        h=h_act,
        h_s=h_s,
        h_I=h_I,
        h_Iid=ctrl.log.h_Iid,
        h_ext=h_ext,
        h_ext_c=_commanded_hext(system, ctrl),
        sigma=sig,
        x_oc=ctrl.log.x_oc,
        x_od=ctrl.log.x_od,
        e_p=e_p,
        e_R=e_R,
        newton_euler_residual=res,
    )


def newton_euler_residual(
    system: FixedGraspSystem,
    chi_o: Array,
    R_o: Array,
    nu_o: Array,
    nud_o: Array,
    h: Array,
    ps: Sequence[Array],
    h_ext: Array,
) -> float:
    """Object momentum balance about the **world origin**, independent of the J_oᵀ map (3.9).

    Forces f_i act at the grasp points χ_o − p_i with moments μ_i; gravity and −h_ext act at O.
    Returns the max-norm of d/dt(linear, angular momentum) minus the applied force/moment.
    """
    m, g = system.obj.mass, system.gravity
    Iw = R_o @ system.obj.inertia_body @ R_o.T
    w, a, wd = nu_o[3:], nud_o[:3], nud_o[3:]
    F = m * g - h_ext[:3]
    Mom = cross(chi_o, F) - h_ext[3:]
    for i, p in enumerate(ps):
        f, mu = h[6 * i : 6 * i + 3], h[6 * i + 3 : 6 * i + 6]
        F = F + f
        Mom = Mom + mu + cross(chi_o - p, f)
    dP = m * a
    dH = cross(chi_o, m * a) + Iw @ wd + cross(w, Iw @ w)
    return float(max(np.max(np.abs(dP - F)), np.max(np.abs(dH - Mom))))

@njit(cache=True)
def _cross(a, b):
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@njit(cache=True)
def _skew(x):
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


@njit(cache=True)
def _rot_error(Ra, Rt):
    out = np.zeros(3)
    for k in range(3):
        out += 0.5 * _cross(Ra[:, k].copy(), Rt[:, k].copy())
    return out


@njit(cache=True)
def constrained_step(
    Ms, bs, Js, Jdqds, taus, qds, chis, Rs, chi_o, R_o, nu_o, p_local, R_oi, I_body, m_o, g,
    h_ext, alpha, h_out, qdd_out, nud_out, e_out,
):  # fmt: skip
    """Acceleration-level closed-chain solve (joint-space form, Baumgarte-stabilized).

    ``(J M⁻¹ Jᵀ + J_o M_o⁻¹ J_oᵀ) h = J M⁻¹(τ − b) + J̇q̇ − J̇_o ν_o − J_o M_o⁻¹ w_o + 2α ė + α² e``
    by Cholesky; then ``q̈ = M⁻¹(τ − b − Jᵀ h)``, ``ν̇_o = M_o⁻¹(J_oᵀ h + w_o)``; ``e_out`` gets the
    closure error e (end-effector pose minus object-implied pose). Returns the smallest Cholesky
    pivot of A (≤ 0: singular).
    """
    n = Ms.shape[0]
    m = 6 * n
    w = nu_o[3:].copy()
    Iw = R_o @ I_body @ R_o.T
    Mo_inv = np.zeros((6, 6))
    for k in range(3):
        Mo_inv[k, k] = 1.0 / m_o
    Mo_inv[3:, 3:] = np.linalg.inv(Iw)
    w_o = np.zeros(6)
    w_o[:3] = m_o * g - h_ext[:3]
    w_o[3:] = -_cross(w, Iw @ w) - h_ext[3:]
    Jo = np.zeros((m, 6))
    rhs = np.zeros(m)
    A = np.zeros((m, m))
    MinvJT = np.zeros((n, 6, 6))
    Minv_f = np.zeros((n, 6))
    for i in range(n):
        p = R_o @ (R_oi[i] @ p_local[i])
        Jo[6 * i : 6 * i + 6, :] = np.eye(6)
        Jo[6 * i : 6 * i + 3, 3:] = _skew(p)
        jd = _cross(_cross(w, p), w)
        Li = np.linalg.cholesky(Ms[i])
        X = np.linalg.solve(Li.T, np.linalg.solve(Li, Js[i].T))
        y = np.linalg.solve(Li.T, np.linalg.solve(Li, taus[i] - bs[i]))
        MinvJT[i] = X
        Minv_f[i] = y
        A[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] += Js[i] @ X
        tw = Js[i] @ qds[i]
        # closure error and its velocity counterpart
        ep = chis[i] + Rs[i] @ p_local[i] - chi_o
        eR = _rot_error(R_o @ R_oi[i], Rs[i])
        ev = tw.copy()
        ev[:3] -= nu_o[:3] + _cross(p, w)
        ev[3:] -= w
        for k in range(3):
            e_out[6 * i + k] = ep[k]
            e_out[6 * i + 3 + k] = eR[k]
        r = Js[i] @ y + Jdqds[i] + 2.0 * alpha * ev
        r[:3] -= jd
        for k in range(6):
            rhs[6 * i + k] += r[k] + alpha * alpha * e_out[6 * i + k]
    A += Jo @ Mo_inv @ Jo.T
    rhs -= Jo @ (Mo_inv @ w_o)
    A = 0.5 * (A + A.T)
    # Cholesky with pivot monitoring
    Lc = np.zeros((m, m))
    piv = np.inf
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= Lc[j, k] * Lc[j, k]
        piv = min(piv, s)
        if s <= 0.0:
            return s
        Lc[j, j] = np.sqrt(s)
        for i2 in range(j + 1, m):
            t = A[i2, j]
            for k in range(j):
                t -= Lc[i2, k] * Lc[j, k]
            Lc[i2, j] = t / Lc[j, j]
    y2 = np.linalg.solve(Lc, rhs)
    hh = np.linalg.solve(Lc.T, y2)
    h_out[:] = hh
    for i in range(n):
        qdd_out[i] = Minv_f[i] - MinvJT[i] @ hh[6 * i : 6 * i + 6]
    nud_out[:] = Mo_inv @ (Jo.T @ hh + w_o)
    return piv
