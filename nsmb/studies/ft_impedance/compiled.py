"""Compiled twin of :func:`nsmb.studies.ft_impedance.plant.simulate_arm` (same step, same law).

The Python loop calls :class:`~nsmb.control.ft_impedance.HybridImpedanceController`
through the controller interface (~0.5 ms per step); this module runs the identical
closed loop — plant (2.32) with the wall, controller §3.7 with
:func:`~nsmb.control.ft_impedance.task_law`, both schemes — inside one numba kernel built
on the robot kernels of :mod:`nsmb.robots.kernels`, so that 20 s studies and seed
ensembles take seconds. ``tests/ft`` checks the two paths against each other.

References are sampled in advance on the controller's evaluation grid (step starts for
the semi-implicit scheme, half steps for RK4) by :func:`reference_table`.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from nsmb.control.ft_impedance import HybridImpedanceController, task_law
from nsmb.quaternion import quat_from_rot_into
from nsmb.robots import SerialChain
from nsmb.robots.kernels import (
    serial_fk,
    serial_mass_bias,
    serial_point_jacobian,
    serial_point_jdot_qdot,
)
from nsmb.studies.ft_impedance.plant import (
    ArmRun,
    CompliantWall,
    check_run_args,
    solve_joint_friction,
)
from nsmb.studies.ft_impedance.taskspace import _qerr

Array = NDArray[np.float64]

__all__ = ["reference_table", "simulate_arm_compiled"]

# reference table columns
_RD, _RDD, _RDDD, _FD, _QD, _WD, _WDD = 0, 3, 6, 9, 12, 16, 19
N_REF = 22


def reference_table(reference, times: Array) -> Array:
    """Sample ``reference(t)`` on ``times`` into an ``(m, 22)`` table.

    Columns: ``r_d (3), ṙ_d (3), r̈_d (3), f_d (3), q_d (4), ω_d (3), ω̇_d (3)``. A reference
    with a ``table(times)`` method (vectorised) is asked for it directly.
    """
    if hasattr(reference, "table"):
        return np.ascontiguousarray(reference.table(times))
    out = np.empty((len(times), N_REF))
    for i, t in enumerate(times):
        s = reference(float(t))
        out[i] = np.concatenate((s.r_d, s.r_d_dot, s.r_d_ddot, s.f_d, s.q_d, s.omega_d,
                                 s.omega_d_dot))
    return out


@njit(cache=True)
def _stage(joints, base, links_p, links_m, arm, grav, tool_r, fr_v, fr_c, fr_o, fr_s,
           fr_rest, fr_on, smooth_fr, wn, a4, ke, wb, g, Jr, fa4, eta_min, tau_max, q_prev,
           ref, q, u, T, Mp, bp, Mm, bm, J, Jdu, F, tau, tau_cmd, u6, q_e, q_de, r_e, f_r, qdd,
           rhs):
    """One evaluation of plant + controller at (q, u); returns (guard, saturated)."""
    n = q.shape[0]
    serial_mass_bias(joints, base, links_p, arm, grav, q, u, Mp, bp)
    serial_mass_bias(joints, base, links_m, arm, grav, q, u, Mm, bm)
    serial_fk(joints, base, q, T)
    serial_point_jacobian(joints, base, q, n - 1, tool_r, J)
    serial_point_jdot_qdot(joints, base, links_m, q, u, n - 1, tool_r, Jdu)
    Tn = T[n]
    p = np.empty(3)
    for i in range(3):
        p[i] = Tn[i, 3] + Tn[i, 0] * tool_r[0] + Tn[i, 1] * tool_r[1] + Tn[i, 2] * tool_r[2]
    v = J @ u
    # wall (2.34), as the force on the surface: k_e min(h, 0) along the outward n
    hgap = wn[0] * p[0] + wn[1] * p[1] + wn[2] * p[2] + a4
    for i in range(6):
        F[i] = 0.0
    if hgap < 0.0:
        fmag = ke * hgap + wb * (wn[0] * v[0] + wn[1] * v[1] + wn[2] * v[2])
        if fmag > 0.0:
            fmag = 0.0
        for i in range(3):
            F[i] = fmag * wn[i]
    # controller (2.56), (2.53), (2.45) (the controller's kinematics equal the plant's)
    R = np.ascontiguousarray(Tn[:3, :3])
    quat_from_rot_into(R, q_prev, q_e)
    for i in range(4):
        q_prev[i] = q_e[i]
    _qerr(ref[_QD:_QD + 4], q_e, q_de)
    e_r = np.empty(3)
    de_r = np.empty(3)
    e_f = np.empty(3)
    for i in range(3):
        r_e[i] = Jr[i, 0] * p[0] + Jr[i, 1] * p[1] + Jr[i, 2] * p[2]
        f_r[i] = Jr[i, 0] * F[0] + Jr[i, 1] * F[1] + Jr[i, 2] * F[2]
        rd_i = Jr[i, 0] * v[0] + Jr[i, 1] * v[1] + Jr[i, 2] * v[2]
        e_r[i] = ref[_RD + i] - r_e[i]
        de_r[i] = ref[_RDD + i] - rd_i
        e_f[i] = f_r[i] - ref[_FD + i]
    r_e[0] += fa4
    e_r[0] -= fa4
    guard = task_law(g, e_r, de_r, e_f, ref[_RDDD:_RDDD + 3], q_de, ref[_WD:_WD + 3],
                     ref[_WDD:_WDD + 3], v[3:], eta_min, u6)
    Jbb = np.empty((6, n))
    rr = np.empty(6)
    for i in range(3):
        for c in range(n):
            Jbb[i, c] = Jr[i, 0] * J[0, c] + Jr[i, 1] * J[1, c] + Jr[i, 2] * J[2, c]
            Jbb[3 + i, c] = J[3 + i, c]
        rr[i] = u6[i] - (Jr[i, 0] * Jdu[0] + Jr[i, 1] * Jdu[1] + Jr[i, 2] * Jdu[2])
        rr[3 + i] = u6[3 + i] - Jdu[3 + i]
    qdd_c = np.linalg.solve(Jbb, rr)
    JtF = J.T @ F
    sat = False
    for i in range(n):
        acc = bm[i] + JtF[i]
        for c in range(n):
            acc += Mm[i, c] * qdd_c[c]
        tau_cmd[i] = acc
        if acc > tau_max[i]:
            acc = tau_max[i]
            sat = True
        elif acc < -tau_max[i]:
            acc = -tau_max[i]
            sat = True
        tau[i] = acc
    # plant (2.32)
    for i in range(n):
        rhs[i] = tau[i] - bp[i] - JtF[i]
    if fr_on and smooth_fr:
        for i in range(n):
            vv = u[i]
            if fr_s > 0.0:
                sg = np.tanh(fr_s * vv)
            else:
                sg = 1.0 if vv > 0.0 else (-1.0 if vv < 0.0 else 0.0)
            off = fr_o[i] if fr_rest else fr_o[i] * abs(sg)
            rhs[i] -= fr_c[i] * sg + off + fr_v[i] * vv
    sol = np.linalg.solve(Mp, rhs)
    for i in range(n):
        qdd[i] = sol[i]
    return guard, sat


@njit(cache=True)
def _xi_into(J, Jdu, Jr, acc, u6, q_de, xi, xit):
    """``Ξ = 𝕁θ̈ + 𝕁̇θ̇ − u`` (2.70) and ``Ξ̃ = 𝔗Ξ``, ``𝔗 = diag(I, ½Eᵀ(η_de, ε_de))`` (2.74)."""
    vd = J @ acc + Jdu
    for i in range(3):
        xi[i] = Jr[i, 0] * vd[0] + Jr[i, 1] * vd[1] + Jr[i, 2] * vd[2] - u6[i]
        xi[3 + i] = vd[3 + i] - u6[3 + i]
        xit[i] = xi[i]
    eta, e1, e2, e3 = q_de[0], q_de[1], q_de[2], q_de[3]
    x0, x1, x2 = xi[3], xi[4], xi[5]
    # E^T x = eta x + eps x x
    xit[3] = 0.5 * (eta * x0 + e2 * x2 - e3 * x1)
    xit[4] = 0.5 * (eta * x1 + e3 * x0 - e1 * x2)
    xit[5] = 0.5 * (eta * x2 + e1 * x1 - e2 * x0)


@njit(cache=True)
def _loop(joints, base, links_p, links_m, arm, grav, tool_r, fr_v, fr_c, fr_o, fr_s,
          fr_rest, fr_on, wn, a4, ke, wb, g, Jr, fa4, eta_min, tau_max, q_e0, refs, scheme, h,
          n_steps, every, q0, u0, fric_tol, fric_iter,
          R_q, R_u, R_tau, R_taucmd, R_F, R_re, R_fn, R_qe, R_qde, R_ut, R_xi, R_xit, R_sat):
    n = q0.shape[0]
    q = q0.copy()
    u = u0.copy()
    T = np.empty((n + 1, 4, 4))
    Mp = np.empty((n, n))
    bp = np.empty(n)
    Mm = np.empty((n, n))
    bm = np.empty(n)
    J = np.empty((6, n))
    Jdu = np.empty(6)
    F = np.empty(6)
    tau = np.empty(n)
    tau_cmd = np.empty(n)
    u6 = np.empty(6)
    q_e = np.empty(4)
    q_de = np.empty(4)
    r_e = np.empty(3)
    f_r = np.empty(3)
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    rhs = np.empty(n)
    P = np.zeros(n)
    acc = np.empty(n)
    u_next = np.empty(n)
    q_prev = q_e0.copy()
    smooth_fr = (not fr_on) or fr_s > 0.0
    guards = 0
    unconverged = 0
    j = 0
    stride = 2 if scheme == 1 else 1
    for k in range(n_steps + 1):
        gd, sat = _stage(joints, base, links_p, links_m, arm, grav, tool_r, fr_v, fr_c,
                         fr_o, fr_s, fr_rest, fr_on, smooth_fr, wn, a4, ke, wb, g, Jr, fa4,
                         eta_min, tau_max, q_prev, refs[stride * k], q, u, T, Mp, bp, Mm, bm, J,
                         Jdu, F, tau, tau_cmd, u6, q_e, q_de, r_e, f_r, k1, rhs)
        guards += gd
        # the step's mean acceleration (= θ̈ of the stage unless set-valued friction acts,
        # whose impulse per step makes θ̈ a measure): Ξ (2.70) is evaluated from it
        if scheme == 1:
            for i in range(n):
                acc[i] = k1[i]
        else:
            if smooth_fr:
                for i in range(n):
                    u_next[i] = u[i] + h * k1[i]
            else:
                A = Mp.copy()
                for i in range(n):
                    A[i, i] += h * fr_v[i]
                y = np.linalg.solve(A, Mp @ u + h * (rhs - fr_o))
                W = np.linalg.inv(A)
                W = 0.5 * (W + W.T)
                _, dmax = solve_joint_friction(W, y, h * fr_c, P, fric_tol, fric_iter)
                if dmax > fric_tol and k < n_steps:
                    unconverged += 1
                u_next[:] = y - W @ P
            for i in range(n):
                acc[i] = (u_next[i] - u[i]) / h
        if k % every == 0:
            R_q[j] = q
            R_u[j] = u
            R_tau[j] = tau
            R_taucmd[j] = tau_cmd
            R_F[j] = F
            R_re[j] = r_e
            R_fn[j] = f_r[0]
            R_qe[j] = q_e
            R_qde[j] = q_de
            R_ut[j] = u6
            R_sat[j] = sat
            _xi_into(J, Jdu, Jr, acc, u6, q_de, R_xi[j], R_xit[j])
            j += 1
        if k == n_steps:
            break
        if scheme == 1:
            q2 = q + 0.5 * h * u
            u2 = u + 0.5 * h * k1
            gd, _ = _stage(joints, base, links_p, links_m, arm, grav, tool_r, fr_v, fr_c,
                           fr_o, fr_s, fr_rest, fr_on, smooth_fr, wn, a4, ke, wb, g, Jr, fa4,
                           eta_min, tau_max, q_prev, refs[2 * k + 1], q2, u2, T, Mp, bp, Mm,
                           bm, J, Jdu, F, tau, tau_cmd, u6, q_e, q_de, r_e, f_r, k2, rhs)
            guards += gd
            q3 = q + 0.5 * h * u2
            u3 = u + 0.5 * h * k2
            gd, _ = _stage(joints, base, links_p, links_m, arm, grav, tool_r, fr_v, fr_c,
                           fr_o, fr_s, fr_rest, fr_on, smooth_fr, wn, a4, ke, wb, g, Jr, fa4,
                           eta_min, tau_max, q_prev, refs[2 * k + 1], q3, u3, T, Mp, bp, Mm,
                           bm, J, Jdu, F, tau, tau_cmd, u6, q_e, q_de, r_e, f_r, k3, rhs)
            guards += gd
            q4 = q + h * u3
            u4 = u + h * k3
            gd, _ = _stage(joints, base, links_p, links_m, arm, grav, tool_r, fr_v, fr_c,
                           fr_o, fr_s, fr_rest, fr_on, smooth_fr, wn, a4, ke, wb, g, Jr, fa4,
                           eta_min, tau_max, q_prev, refs[2 * k + 2], q4, u4, T, Mp, bp, Mm,
                           bm, J, Jdu, F, tau, tau_cmd, u6, q_e, q_de, r_e, f_r, k4, rhs)
            guards += gd
            q = q + h / 6.0 * (u + 2.0 * u2 + 2.0 * u3 + u4)
            u = u + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        else:
            u = u_next.copy()
            q = q + h * u
        for i in range(n):
            if not (np.isfinite(q[i]) and np.isfinite(u[i])):
                return guards, unconverged, k + 1
    return guards, unconverged, -1


def simulate_arm_compiled(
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
    """Same contract as :func:`nsmb.studies.ft_impedance.plant.simulate_arm`, compiled.

    The controller object supplies the gains, task frame, reference, limits, guard and
    its model chain (``controller.model.chain``, which must share the plant's kinematics).
    """
    q0, u0 = check_run_args(chain, q0, u0, t_final=t_final, h=h, scheme=scheme, every=every)
    model_chain: SerialChain = controller.model.chain
    if getattr(controller.model, "compensate_friction", False):
        raise ValueError("the compiled loop supports uncompensated friction only")
    same = np.array_equal
    if not (same(model_chain.joints, chain.joints) and same(model_chain.base, chain.base)
            and np.array_equal(model_chain.tool, chain.tool)
            and np.array_equal(model_chain.armature, chain.armature)):
        raise ValueError("controller model and plant must share kinematics and armature")
    n = chain.n
    fr = chain.friction
    fr_on = fr is not None
    n_steps = int(round(t_final / h))
    every = int(every)
    m = n_steps // every + 1
    stride = 2 if scheme == "rk4" else 1
    t_ref = np.arange(stride * n_steps + 1) * (h / stride)
    refs = reference_table(controller.reference, t_ref)
    rec = {k: np.zeros((m, d)) for k, d in (("q", n), ("u", n), ("tau", n), ("tau_cmd", n),
                                            ("F_e", 6), ("r_e", 3), ("q_e", 4), ("q_de", 4),
                                            ("u_task", 6), ("xi_vec", 6), ("xi_tilde", 6))}
    f_n = np.zeros(m)
    sat = np.zeros(m, dtype=np.bool_)
    z = np.zeros(n)
    tau_max = np.full(n, np.inf) if controller.tau_max is None else controller.tau_max
    q_e0 = controller.q_e0 if controller.q_e0 is not None else np.array([1.0, 0, 0, 0])
    def w(x) -> Array:  # one writable float64 copy -> one compiled signature
        return np.array(x, dtype=np.float64, order="C", copy=True)

    # the chain's own read-only C arrays, exactly as nsmb.robots.dynamics and the
    # fixed-grasp adapter pass them: the robot kernels inside _loop then reuse those
    # specializations instead of compiling a writable-array twin of each (~9 s cold)
    args = (
        chain.joints, chain.base, chain.links, model_chain.links,
        chain.armature, chain.gravity, w(chain.tool[:3, 3]),
        w(fr.viscous if fr_on else z), w(fr.coulomb if fr_on else z),
        w(fr.offset if fr_on else z), float(fr.smoothing) if fr_on else 0.0,
        bool(fr.offset_at_rest) if fr_on else True, fr_on,
        w(wall.n_vec), float(wall.a4), float(wall.k_e), float(wall.damping),
        w(controller.gains.packed), w(controller.frame.J_r),
        float(controller.frame.a4), float(controller.eta_min), w(tau_max), w(q_e0), w(refs),
        1 if scheme == "rk4" else 0, float(h))
    tail = (w(q0), w(u0), float(friction_tol), int(friction_max_iter))
    # compile (or load from cache) outside the timed loop: one stage on throw-away records
    t0 = time.perf_counter()
    scratch = [np.zeros((1,) + a.shape[1:], dtype=a.dtype) for a in
               (rec["q"], rec["u"], rec["tau"], rec["tau_cmd"], rec["F_e"], rec["r_e"], f_n,
                rec["q_e"], rec["q_de"], rec["u_task"], rec["xi_vec"], rec["xi_tilde"], sat)]
    _loop(*args, 0, 1, *tail, *scratch)
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    guards, unconv, failed = _loop(*args, n_steps, every, *tail, rec["q"], rec["u"], rec["tau"],
                                   rec["tau_cmd"], rec["F_e"], rec["r_e"], f_n, rec["q_e"],
                                   rec["q_de"], rec["u_task"], rec["xi_vec"], rec["xi_tilde"],
                                   sat)
    wall_s = time.perf_counter() - t0
    if failed >= 0:
        raise FloatingPointError(f"closed loop diverged at step {failed} (t = {failed * h:.6f} s)")
    rows = refs[::stride][::every][:m]
    return ArmRun(t=np.arange(m) * every * h, **rec, r_d=rows[:, _RD:_RD + 3].copy(),
                  f_n=f_n, f_d=rows[:, _FD].copy(), q_d=rows[:, _QD:_QD + 4].copy(),
                  xi=np.linalg.norm(rec["xi_vec"], axis=1),
                  saturated=sat, guard_count=int(guards), friction_unconverged=int(unconv),
                  wall_s=wall_s, meta={"scheme": scheme, "h": h, "t_final": t_final,
                                       "compiled": True, "compile_s": compile_s})
