"""Three-level cascade controller for a fixed grasp (thesis §3.3, Fig. 3.4).

1. outer: external-force-based object impedance (3.112)/(3.124) turns the commanded object
   trajectory ``x_oc`` into the desired one ``x_od``; the desired end-effector trajectories ``x_id``
   follow from the grasp kinematics (3.6)–(3.11), (3.80)–(3.84);
2. middle: internal-force-based impedance (3.61) per arm turns ``x_id`` and the internal-wrench
   error into the reference ``x_ir``;
3. inner: task-space inverse dynamics (3.42), (3.49) per arm tracks ``x_ir``.

Sign of the internal-force error: ``Δh_Ii = h_Ii − h_Iid`` with ``h`` the
wrench applied *to the object*; ``internal_force_sign="thesis"`` gives the literal (3.61),
``Δh_Ii = h_Iid − h_Ii``, which is positive feedback when ``h`` is the wrench on the object (too
little
compression makes the reference retract) and diverges; it exists only to demonstrate that. The
thesis's form is right if ``h`` is read as the wrench on the end-effector (a wrist-sensor reading).

The controller reads the measured wrist wrenches from ``sensors.extra["wrench"]`` (stacked
``h_s``, 6 per arm, world frame, applied to the object): a first-order F/T sensor model (time
constant 1 ms)
breaks the algebraic loop of the ``J_iᵀ h_i`` feed-forward in (3.42).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from nsmb.control.base import Sensors
from nsmb.control.cascade_kernels import cascade_step
from nsmb.control.cascade_tuning import (
    ImpedanceGains,
    ee_inertia,
    impedance_gains,
    lemma35,
    object_impedance_check,
    require_spd,
)
from nsmb.grasp.arm import ArmEval, ArmModel
from nsmb.grasp.kinematics import J_oi, decompose, squeeze_wrench
from nsmb.grasp.so3 import (
    L_dot,
    L_matrix,
    T_zyx,
    T_zyx_dot,
    cross,
    euler_zyx,
    exp_so3,
    polar_step,
    rot_error,
)

Array = NDArray[np.float64]
OMEGA_O = 10.0 * np.pi  # §3.4.1: critically damped contact-force response at 10π rad/s


def _as_gain(name: str, K: float | Array, n: int = 6) -> Array:
    K = np.asarray(K, dtype=float)
    if K.ndim == 0:
        K = float(K) * np.eye(n)
    elif K.ndim == 1:
        K = np.diag(K)
    if K.shape != (n, n):
        raise ValueError(f"{name} must be a scalar, a length-{n} vector or {n}×{n}, got {K.shape}")
    return require_spd(name, K)


def _block_diagonal(K: Array, name: str) -> Array:
    """(3.49) uses K = diag(K_t, K_α): coupling blocks are not part of the law."""
    if np.any(K[:3, 3:]) or np.any(K[3:, :3]):
        raise ValueError(f"{name} must be block diagonal diag(K_t, K_alpha) as in (3.49)")
    return K


def motion_control(
    ev: ArmEval,
    qd: Array,
    h_s: Array,
    chi_r: Array,
    R_r: Array,
    v_r: Array,
    w_r: Array,
    a_r: Array,
    wd_r: Array,
    Kp: Array,
    Kv: Array,
) -> tuple[Array, Array, Array, Array]:
    """Task-space inverse dynamics of one arm, thesis (3.42) with the input (3.49).

    ``τ = C q̇ + g + Jᵀ h_s + M J⁻¹ (u − J̇ q̇)`` with
    ``u = [χ̈_r + K_v,t Δχ̇ + K_p,t Δχ; L⁻¹(L̇ᵀ ω_r + Lᵀ ω̇_r − L̇ ω + K_v,α ξ̇ + K_p,α ξ)]``,
    which gives ``Δẍ + K_v Δẋ + K_p Δx = 0`` per block (3.50) when ``h_s`` equals the true wrench.

    Returns
    -------
    tau, u, Δχ, ξ : ndarray
    """
    tw = ev.J @ qd
    L = L_matrix(R_r, ev.R)
    dL = L_dot(R_r, w_r, ev.R, tw[3:])
    e_p, e_v = chi_r - ev.chi, v_r - tw[:3]
    xi = rot_error(ev.R, R_r)
    xid = L.T @ w_r - L @ tw[3:]
    u_t = a_r + Kv[:3, :3] @ e_v + Kp[:3, :3] @ e_p
    u_r = np.linalg.solve(
        L, dL.T @ w_r + L.T @ wd_r - dL @ tw[3:] + Kv[3:, 3:] @ xid + Kp[3:, 3:] @ xi
    )
    ui = np.concatenate([u_t, u_r])
    tau = ev.b + ev.J.T @ h_s + ev.M @ np.linalg.solve(ev.J, ui - ev.Jdqd)
    return tau, ui, e_p, xi


@dataclass(frozen=True)
class CascadeGains:
    """Gains of §3.4.1 (thesis values by default).

    ``B_o_diff`` and ``S_o_diff`` are the differences B_o − ΣB_env and S_o − ΣS_env, which the
    thesis specifies and which are held constant so the Σ switch does not change the filter (3.124).
    """

    Kp: float | Array = 2500.0
    Kv: float | Array = 100.0
    S0: float | Array = 100.0
    B0: float | Array = 1.0
    D_o: float | Array = 0.1
    B_o_diff: float | Array = 2 * 0.1 * 1.0 * OMEGA_O  # 6.28
    S_o_diff: float | Array = 0.1 * OMEGA_O**2  # 98.70


@dataclass
class CascadeLog:
    """Last-call diagnostics of :class:`CascadeController` (read by simulators for figures)."""

    x_oc: Array = field(default_factory=lambda: np.zeros(6))
    xd_oc: Array = field(default_factory=lambda: np.zeros(6))
    x_od: Array = field(default_factory=lambda: np.zeros(6))
    f_Id: float = 0.0
    h_Iid: Array = field(default_factory=lambda: np.zeros(12))
    motion_err: Array = field(default_factory=lambda: np.zeros(12))
    imp_err: Array = field(default_factory=lambda: np.zeros(12))
    u_task: list = field(default_factory=list)


class CascadeController:
    """Cascade impedance controller of thesis §3.3 for n arms holding one object.

    Parameters
    ----------
    arms : sequence of ArmModel
        Arm models (their grasp frame is the last frame).
    q0 : sequence of ndarray
        Initial joint positions; fix the grasp constants ``p_i^i``, ``R^o_i`` and the impedance
        matrices D_i, S_i, B_i of (3.133)–(3.135), computed once and held constant.
    chi_o0, R_o0 : ndarray
        Initial object pose.
    commanded : callable
        ``t -> (x_oc, ẋ_oc, ẍ_oc)``, 6-vectors ``[χ; φ_ZYX]`` and rates.
    squeeze : callable
        ``t -> f_Id`` desired compression (N), applied along p̂_i (from grasp i to the object's
        centre).
    gains : CascadeGains
    internal_force_sign : {"normative", "thesis"}
    arm_slices : sequence of slice, optional
        Where arm i's joints sit in the engine's ``q``/``u``; default consecutive from 0.
    n_u : int, optional
        Length of the returned actuation vector (default: total arm joints).
    use_kernel : bool
        Use the numba kernel (default) or the plain-numpy twin (same arithmetic).

    Raises
    ------
    ValueError
        If a gain violates the stability conditions of Propositions 3.4 and 3.8 (K_p, K_v,
        D_i, B_i, S_i, D_o, B_o − ΣB_env, S_o − ΣS_env positive definite; S_i0, B_i0 positive
        diagonal), or the sign option is unknown.
    """

    def __init__(
        self,
        arms: Sequence[ArmModel],
        q0: Sequence[Array],
        chi_o0: Array,
        R_o0: Array,
        commanded: Callable[[float], tuple[Array, Array, Array]],
        squeeze: Callable[[float], float],
        gains: CascadeGains | None = None,
        internal_force_sign: str = "normative",
        arm_slices: Sequence[slice] | None = None,
        n_u: int | None = None,
        use_kernel: bool = True,
    ) -> None:
        if internal_force_sign not in ("normative", "thesis"):
            raise ValueError(
                f"internal_force_sign must be 'normative' or 'thesis', got {internal_force_sign!r}"
            )
        if len(arms) != len(q0) or len(arms) < 2:
            raise ValueError(f"need >= 2 arms with one q0 each, got {len(arms)} arms, {len(q0)} q0")
        self.arms = list(arms)
        self.n = len(arms)
        self.sign = 1.0 if internal_force_sign == "normative" else -1.0
        g = gains if gains is not None else CascadeGains()
        self.gains = g
        self.Kp = _block_diagonal(_as_gain("Kp", g.Kp), "Kp")
        self.Kv = _block_diagonal(_as_gain("Kv", g.Kv), "Kv")
        S0 = _as_gain("S_i0", g.S0)
        B0 = _as_gain("B_i0", g.B0)
        self.D_o = _as_gain("D_o", g.D_o)
        self.B_o_diff = _as_gain("B_o - Sigma B_env", g.B_o_diff)
        self.S_o_diff = _as_gain("S_o - Sigma S_env", g.S_o_diff)
        object_impedance_check(self.D_o, self.B_o_diff, self.S_o_diff)
        self.D_o_inv = np.linalg.inv(self.D_o)
        if arm_slices is None:
            arm_slices, k = [], 0
            for a in self.arms:
                arm_slices.append(slice(k, k + a.n_joints))
                k += a.n_joints
        self.slices = list(arm_slices)
        self.n_u = n_u if n_u is not None else max(s.stop for s in self.slices)
        self.commanded = commanded
        self.squeeze = squeeze
        self.chi_o0 = np.asarray(chi_o0, dtype=float).copy()
        self.R_o0 = np.asarray(R_o0, dtype=float).copy()
        self.q0 = [np.asarray(q, dtype=float).copy() for q in q0]
        # grasp constants and impedance matrices, computed once at t = 0 and kept constant
        # (3.133)–(3.135)
        self.p_local: list[Array] = []
        self.R_oi: list[Array] = []
        self.imp: list[ImpedanceGains] = []
        self.D_inv: list[Array] = []
        for arm, q in zip(self.arms, self.q0, strict=True):
            ev = arm.evaluate(q, np.zeros(arm.n_joints))
            self.p_local.append(ev.R.T @ (self.chi_o0 - ev.chi))
            self.R_oi.append(self.R_o0.T @ ev.R)
            D = ee_inertia(ev.J, ev.M)
            G = impedance_gains(D, S0, B0)
            self.imp.append(G)
            self.D_inv.append(np.linalg.inv(G.D))
        ev1 = self.arms[0].evaluate(self.q0[0], np.zeros(self.arms[0].n_joints))
        ev2 = self.arms[1].evaluate(self.q0[1], np.zeros(self.arms[1].n_joints))
        p12_1 = ev1.R.T @ (ev2.chi - ev1.chi)
        self.lemma35 = lemma35(self.imp[0].S, self.imp[1].S, ev1.R, p12_1)
        self._p_local = np.array(self.p_local)
        self._R_oi = np.array(self.R_oi)
        self._Dinv = np.array(self.D_inv)
        self._B = np.array([G.B for G in self.imp])
        self._S = np.array([G.S for G in self.imp])
        self.use_kernel = use_kernel
        self.log = CascadeLog(
            h_Iid=np.zeros(6 * self.n),
            motion_err=np.zeros(6 * self.n),
            imp_err=np.zeros(6 * self.n),
        )
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """x_od(0) = x_oc(0), ẋ_od(0) = 0; x_ir(0) = x_id(0); ẋ_ir(0) = ẋ_id(0) (the thesis gives
        no initial states)."""
        x_oc, xd_oc, _ = self.commanded(0.0)
        self.x_od = x_oc.copy()
        self.xd_od = xd_oc.copy()
        des = self._desired_ee(self.x_od, self.xd_od, np.zeros(6))
        self.chi_r = np.array([d[0] for d in des])
        self.R_r = np.array([d[1] for d in des])
        self.v_r = np.array([d[2][:3] for d in des])
        self.w_r = np.array([d[2][3:] for d in des])

    def _desired_ee(self, x_od: Array, xd_od: Array, xdd_od: Array) -> list[tuple]:
        """x_id, ẋ_id, ẍ_id of every arm from the desired object trajectory and the grasp
        constants."""
        phi, phid, phidd = x_od[3:], xd_od[3:], xdd_od[3:]
        R_od = euler_zyx(phi)
        T = T_zyx(phi)
        w_od = T @ phid
        wd_od = T @ phidd + T_zyx_dot(phi, phid) @ phid
        out = []
        for pl, Roi in zip(self.p_local, self.R_oi, strict=True):
            R_id = R_od @ Roi
            p_id = R_id @ pl
            chi_id = x_od[:3] - p_id
            tw = J_oi(p_id) @ np.concatenate([xd_od[:3], w_od])
            acc = np.concatenate(
                [xdd_od[:3] + cross(cross(w_od, p_id), w_od) + cross(p_id, wd_od), wd_od]
            )
            out.append((chi_id, R_id, tw, acc))
        return out

    # ------------------------------------------------------------------ call
    def __call__(self, t: float, q: Array, u: Array, sensors: Sensors) -> Array:
        """Joint torques (3.42) for all arms; advances the controller states by ``sensors.h``."""
        h_s = np.asarray(sensors.extra["wrench"], dtype=float)
        if h_s.shape != (6 * self.n,):
            raise ValueError(
                f"sensors.extra['wrench'] must have shape ({6 * self.n},), got {h_s.shape}"
            )
        evals = sensors.extra.get("arm_eval")
        if evals is None:
            evals = [a.evaluate(q[s], u[s]) for a, s in zip(self.arms, self.slices, strict=True)]
        dt = float(sensors.h)
        if not dt > 0:
            raise ValueError(f"sensors.h must be > 0, got {dt}")
        lg = self.log

        # outer loop: object impedance filter (3.124), difference gains held constant
        x_oc, xd_oc, xdd_oc = self.commanded(t)
        dx, dxd = x_oc - self.x_od, xd_oc - self.xd_od
        xdd_od = xdd_oc + self.D_o_inv @ (self.B_o_diff @ dxd + self.S_o_diff @ dx)
        if self.use_kernel:
            tau, u_task, f_Id, h_Iid = self._arms_kernel(t, evals, u, h_s, xdd_od, dt)
        else:
            tau, u_task, f_Id, h_Iid = self._arms_numpy(t, evals, u, h_s, xdd_od, dt)
        lg.x_oc, lg.xd_oc, lg.x_od = x_oc, xd_oc, self.x_od.copy()
        lg.f_Id, lg.h_Iid, lg.u_task = f_Id, h_Iid, u_task
        # advance the object impedance filter
        self.xd_od = self.xd_od + dt * xdd_od
        self.x_od = self.x_od + dt * self.xd_od
        return tau

    def _arms_numpy(self, t, evals, u, h_s, xdd_od, dt):
        """Plain-numpy twin of :func:`nsmb.control.cascade_kernels.cascade_step`."""
        lg = self.log
        des = self._desired_ee(self.x_od, self.xd_od, xdd_od)

        # internal wrench from the sensors with the actual sticks p_i = R_i p_i^i (3.16)
        ps = [ev.R @ pl for ev, pl in zip(evals, self.p_local, strict=True)]
        _, h_I = decompose(h_s, ps)
        f_Id = self.squeeze(t)
        h_Iid = squeeze_wrench(f_Id, ps)
        dh_I = self.sign * (h_I - h_Iid)

        tau = np.zeros(self.n_u)
        u_task = []
        for i, (ev, s) in enumerate(zip(evals, self.slices, strict=True)):
            chi_id, R_id, tw_id, acc_id = des[i]
            # middle loop: internal-force impedance (3.61) → reference accelerations
            Lt = L_matrix(R_id, self.R_r[i])
            dLt = L_dot(R_id, tw_id[3:], self.R_r[i], self.w_r[i])
            e_imp = np.concatenate([chi_id - self.chi_r[i], rot_error(self.R_r[i], R_id)])
            ed_imp = np.concatenate([tw_id[:3] - self.v_r[i], Lt.T @ tw_id[3:] - Lt @ self.w_r[i]])
            G = self.imp[i]
            edd = self.D_inv[i] @ (dh_I[6 * i : 6 * i + 6] - G.B @ ed_imp - G.S @ e_imp)
            a_r = acc_id[:3] - edd[:3]
            wd_r = np.linalg.solve(
                Lt, dLt.T @ tw_id[3:] + Lt.T @ acc_id[3:] - dLt @ self.w_r[i] - edd[3:]
            )
            # inner loop: task-space inverse dynamics (3.42), (3.49)
            tau[s], ui, e_p, xi = motion_control(
                ev,
                u[s],
                h_s[6 * i : 6 * i + 6],
                self.chi_r[i],
                self.R_r[i],
                self.v_r[i],
                self.w_r[i],
                a_r,
                wd_r,
                self.Kp,
                self.Kv,
            )
            u_task.append(ui)
            lg.motion_err[6 * i : 6 * i + 6] = np.concatenate([e_p, xi])
            lg.imp_err[6 * i : 6 * i + 6] = e_imp
            # advance the reference (semi-implicit Euler, R by the exponential map)
            self.v_r[i] = self.v_r[i] + dt * a_r
            self.chi_r[i] = self.chi_r[i] + dt * self.v_r[i]
            self.w_r[i] = self.w_r[i] + dt * wd_r
            self.R_r[i] = polar_step(exp_so3(self.w_r[i] * dt) @ self.R_r[i])

        return tau, u_task, f_Id, h_Iid

    def _arms_kernel(self, t, evals, u, h_s, xdd_od, dt):
        phi, phid, phidd = self.x_od[3:], self.xd_od[3:], xdd_od[3:]
        R_od = euler_zyx(phi)
        T = T_zyx(phi)
        w_od = T @ phid
        wd_od = T @ phidd + T_zyx_dot(phi, phid) @ phid
        xv = np.concatenate([self.x_od[:3], self.xd_od[:3]])
        n = self.n
        f_Id = float(self.squeeze(t))
        tau_a = np.zeros((n, 6))
        u_a = np.zeros((n, 6))
        h_Iid = np.zeros(6 * n)
        lg = self.log
        cascade_step(
            xv, w_od, xdd_od[:3].copy(), wd_od, R_od, self._p_local, self._R_oi, h_s, f_Id,
            self.sign, self._Dinv, self._B, self._S, self.chi_r, self.R_r, self.v_r, self.w_r,
            np.array([ev.chi for ev in evals]), np.array([ev.R for ev in evals]),
            np.array([ev.J for ev in evals]), np.array([ev.Jdqd for ev in evals]),
            np.array([ev.M for ev in evals]), np.array([ev.b for ev in evals]),
            np.array([u[s] for s in self.slices]), self.Kp, self.Kv, dt,
            tau_a, u_a, h_Iid, lg.motion_err, lg.imp_err,
        )  # fmt: skip
        tau = np.zeros(self.n_u)
        for i, s in enumerate(self.slices):
            tau[s] = tau_a[i]
        return tau, list(u_a), f_Id, h_Iid

    def arm_evals(self, q: Array, u: Array) -> list[ArmEval]:
        """Evaluate every arm at the engine state (helper for simulators sharing the work)."""
        return [a.evaluate(q[s], u[s]) for a, s in zip(self.arms, self.slices, strict=True)]
