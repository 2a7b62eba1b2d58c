"""FT-HIC (thesis ch. 2) as a compiled law of the spatial engine's loop (no Python per step).

The engine (:func:`nsmb.engine.run_steps`) evaluates :func:`fthic_law` once per step at
``(t_M, q_M, u_A)`` (zero-order hold, ``StepControl.law = LAW_FTHIC``), as it evaluates the
fixed grasp's :func:`nsmb.control.cascade_law.cascade_law`. The law does what
:class:`nsmb.control.ft_impedance.HybridImpedanceController` does behind the controller
interface, with the study's wall sensor in front of it:

* the controller's own (possibly perturbed) chain: ``M̂``, ``b̂ = Ĉθ̇ + ĝ``
  (:func:`nsmb.robots.kernels.serial_mass_bias`; the loop's ``M``, ``b`` are the plant's),
  the tool frame's pose, ``J`` and ``J̇θ̇`` (:mod:`nsmb.robots.kernels`);
* the wall sensor ``F_e = [k_e min(φ, 0) n + damper; 0]``, ``φ = n·p_e + a4`` (2.33)–(2.35),
  the force the end-effector exerts on the wall, which the engine's Kelvin–Voigt contact
  applies at the same ``(q_M, u_A)``;
* the sign-continuous ``q_e`` (:func:`nsmb.quaternion.quat_from_rot_into`), ``q_de = q_d ⊗
  q_e*`` ((2.25)–(2.26)), the task law (2.56), (2.53) (:func:`nsmb.control.ft_impedance.task_law`,
  with its ``η_de`` guard), the joint torque (2.45) and the symmetric saturation;
* the references from a table on the step midpoints ``t_k + h/2`` (:func:`reference_table`).

Its data are one :class:`FTHICLaw` (arrays; the ``q_e`` sign branch and the logs advance in
place). Row ``k`` of the logs is step ``k``'s evaluation; ``Ξ = 𝕁θ̈ + 𝕁̇θ̇ − u`` (2.70) of
row ``k`` needs the step's end velocity and is written by the next evaluation (the last row
by :func:`close_row` after the run). (numba's cache does not follow callees across files: an
edit of :mod:`nsmb.control.ft_impedance` or :mod:`nsmb.robots.kernels` needs an edit here and
in :mod:`nsmb.spatial.step`, or the cached loop keeps the old machine code.)
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from nsmb.control.ft_impedance import task_law
from nsmb.quaternion import quat_from_rot_into
from nsmb.robots.kernels import (
    serial_fk,
    serial_mass_bias,
    serial_point_jacobian,
    serial_point_jdot_qdot,
)

Array = NDArray[np.float64]

__all__ = ["FTHICLaw", "N_REF", "close_row", "fthic_law", "quat_error_into",
           "reference_table", "xi_into"]

# reference table columns
_RD, _RDD, _RDDD, _FD, _QD, _WD, _WDD = 0, 3, 6, 9, 12, 16, 19
#: columns of a reference table: r_d, ṙ_d, r̈_d, f_d (3 each), q_d (4), ω_d, ω̇_d (3 each)
N_REF = 22
# par layout
_P_H, _P_ETA, _P_BLOWUP, _P_FA4, _P_KE, _P_WB, _P_A4 = 0, 1, 2, 3, 4, 5, 6


def reference_table(reference: Any, times: Array) -> Array:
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
def quat_error_into(qd, qe, out):
    """``q_de = q_d ⊗ q_e*`` (its parts (2.25)–(2.26)) into ``out`` (4,); the compiled twin of
    :func:`nsmb.quaternion.quat_error`."""
    a0, a1, a2, a3 = qd[0], qd[1], qd[2], qd[3]
    b0, b1, b2, b3 = qe[0], -qe[1], -qe[2], -qe[3]
    out[0] = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
    out[1] = a0 * b1 + b0 * a1 + a2 * b3 - a3 * b2
    out[2] = a0 * b2 + b0 * a2 + a3 * b1 - a1 * b3
    out[3] = a0 * b3 + b0 * a3 + a1 * b2 - a2 * b1


@njit(cache=True)
def xi_into(J, Jdu, Jr, acc, u6, q_de, xi, xit):
    """``Ξ = 𝕁θ̈ + 𝕁̇θ̇ − u`` (2.70) and ``Ξ̃ = 𝔗Ξ``, ``𝔗 = diag(I, ½Eᵀ(η_de, ε_de))`` (2.74).

    ``acc`` is the joint acceleration (here the step's mean ``(u_E − u_A)/h``), ``J``,
    ``Jdu`` the geometric Jacobian and ``J̇θ̇`` of the tool point, ``Jr`` the task frame.
    """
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


class FTHICLaw(NamedTuple):
    """Data of :func:`fthic_law` for an arm of ``n`` joints and a run of ``m`` steps.

    Fixed: ``par = [h, η_min, blowup, a4 of the task frame, k_e, wall damping, a4 of the
    wall]``; the controller's chain (``joints``, ``base``, ``links`` (its perturbed inertial
    data), ``armature``, ``gravity``, ``tool`` (4 × 4, on the last link)); the gains
    (:attr:`~nsmb.control.ft_impedance.ImpedanceGains.packed`), the task frame ``Jr``, the wall
    normal ``wn``, the torque limits ``tau_max`` (``inf``: none) and the reference table
    ``refs`` (``(m, 22)``, row ``k`` at ``t_k + h/2``).
    State: ``q_prev`` (the ``q_e`` sign branch), ``J_prev``, ``Jdu_prev`` (the previous
    evaluation's, for its ``Ξ`` row). Scratch: ``T``, ``Mm``, ``bm``, ``J``, ``Jdu``,
    ``Jbb``, ``v6`` (6 × 6), ``v3`` (6 × 3).
    Logs, row ``k`` per step (``m`` rows): ``q``, ``u`` (``q_M``, ``u_A``), ``tau``,
    ``tau_cmd``, ``F_e``, ``r_e``, ``f_n``, ``gap`` (``φ(q_M)``), ``q_e``, ``q_de``,
    ``u_task``, ``sat`` (1.0 where saturated), ``xi``, ``xi_tilde``, ``gamma_n`` (the tool's
    normal velocity after the step, ``n·J(q_M) u_E``).
    ``out = [largest |τ_cmd| of the last call, steps evaluated, guard activations]``.
    """

    par: np.ndarray
    joints: np.ndarray
    base: np.ndarray
    links: np.ndarray
    armature: np.ndarray
    gravity: np.ndarray
    tool: np.ndarray
    g: np.ndarray
    Jr: np.ndarray
    wn: np.ndarray
    tau_max: np.ndarray
    refs: np.ndarray
    q_prev: np.ndarray
    J_prev: np.ndarray
    Jdu_prev: np.ndarray
    T: np.ndarray
    Mm: np.ndarray
    bm: np.ndarray
    J: np.ndarray
    Jdu: np.ndarray
    Jbb: np.ndarray
    v6: np.ndarray
    v3: np.ndarray
    q: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    tau_cmd: np.ndarray
    F_e: np.ndarray
    r_e: np.ndarray
    f_n: np.ndarray
    gap: np.ndarray
    q_e: np.ndarray
    q_de: np.ndarray
    u_task: np.ndarray
    sat: np.ndarray
    xi: np.ndarray
    xi_tilde: np.ndarray
    gamma_n: np.ndarray
    out: np.ndarray


@njit(cache=True)
def close_row(d, j, uE):
    """Row ``j``'s ``Ξ``, ``Ξ̃`` and ``γ_N`` from the step's end velocity ``u_E``, with the
    ``J``, ``J̇θ̇`` of evaluation ``j`` (``d.J_prev``, ``d.Jdu_prev``)."""
    n = uE.shape[0]
    h = d.par[_P_H]
    acc = d.v6[5, :n]
    for i in range(n):
        acc[i] = (uE[i] - d.u[j, i]) / h
    xi_into(d.J_prev, d.Jdu_prev, d.Jr, acc, d.u_task[j], d.q_de[j], d.xi[j], d.xi_tilde[j])
    gn = 0.0
    for r in range(3):
        v = 0.0
        for c in range(n):
            v += d.J_prev[r, c] * uE[c]
        gn += d.wn[r] * v
    d.gamma_n[j] = gn


@njit(cache=True)
def fthic_law(k, qM, uA, tau, d):
    """One FT-HIC evaluation at ``(t_M, q_M, u_A)`` of step ``k`` into ``tau`` ((2.45)).

    ``d`` is an :class:`FTHICLaw`; the reference is row ``k`` of ``d.refs``. Returns the
    largest ``|τ_cmd|`` (the loop stops the run when it is above ``d.par[2]`` or not
    finite). Before evaluating, row ``k − 1``'s ``Ξ`` is closed with ``u_A`` (that step's
    ``u_E``).
    """
    n = qM.shape[0]
    m = d.q.shape[0]
    if k >= m:  # past the reference table: nothing to evaluate against
        d.out[0] = np.inf
        return np.inf
    if k > 0:
        close_row(d, k - 1, uA)
    ref = d.refs[k]
    eta_min, fa4, ke, wb, a4 = (d.par[_P_ETA], d.par[_P_FA4], d.par[_P_KE], d.par[_P_WB],
                                d.par[_P_A4])
    # the controller's model at (q_M, u_A): M̂, b̂; tool pose, J, J̇θ̇
    serial_mass_bias(d.joints, d.base, d.links, d.armature, d.gravity, qM, uA, d.Mm, d.bm)
    serial_fk(d.joints, d.base, qM, d.T)
    tr = d.tool[:3, 3]
    serial_point_jacobian(d.joints, d.base, qM, n - 1, tr, d.J)
    serial_point_jdot_qdot(d.joints, d.base, d.links, qM, uA, n - 1, tr, d.Jdu)
    Tn = d.T[n]
    p, e_r, de_r, e_f, f_r, v = d.v3[0], d.v3[1], d.v3[2], d.v3[3], d.v3[4], d.v6[0]
    R = d.v6[1:4, :3]
    for i in range(3):
        p[i] = Tn[i, 3] + Tn[i, 0] * tr[0] + Tn[i, 1] * tr[1] + Tn[i, 2] * tr[2]
        for c in range(3):
            R[i, c] = (Tn[i, 0] * d.tool[0, c] + Tn[i, 1] * d.tool[1, c]
                       + Tn[i, 2] * d.tool[2, c])
    for r in range(6):
        acc = 0.0
        for c in range(n):
            acc += d.J[r, c] * uA[c]
        v[r] = acc
    # the wall sensor (2.34): the force on the surface, k_e min(φ, 0) n (+ damper, never pulls)
    wn = d.wn
    gap = wn[0] * p[0] + wn[1] * p[1] + wn[2] * p[2] + a4
    F = d.F_e[k]
    for i in range(6):
        F[i] = 0.0
    if gap < 0.0:
        fmag = ke * gap + wb * (wn[0] * v[0] + wn[1] * v[1] + wn[2] * v[2])
        if fmag > 0.0:
            fmag = 0.0
        for i in range(3):
            F[i] = fmag * wn[i]
    # sign-continuous q_e, q_de = q_d ⊗ q_e*, the errors and the task law (2.56), (2.53)
    q_e, q_de, r_e, u6 = d.q_e[k], d.q_de[k], d.r_e[k], d.u_task[k]
    quat_from_rot_into(np.ascontiguousarray(R), d.q_prev, q_e)
    for i in range(4):
        d.q_prev[i] = q_e[i]
    quat_error_into(ref[_QD:_QD + 4], q_e, q_de)
    Jr = d.Jr
    for i in range(3):
        r_e[i] = Jr[i, 0] * p[0] + Jr[i, 1] * p[1] + Jr[i, 2] * p[2]
        f_r[i] = Jr[i, 0] * F[0] + Jr[i, 1] * F[1] + Jr[i, 2] * F[2]
        rd_i = Jr[i, 0] * v[0] + Jr[i, 1] * v[1] + Jr[i, 2] * v[2]
        e_r[i] = ref[_RD + i] - r_e[i]
        de_r[i] = ref[_RDD + i] - rd_i
        e_f[i] = f_r[i] - ref[_FD + i]
    r_e[0] += fa4
    e_r[0] -= fa4
    guard = task_law(d.g, e_r, de_r, e_f, ref[_RDDD:_RDDD + 3], q_de, ref[_WD:_WD + 3],
                     ref[_WDD:_WDD + 3], v[3:], eta_min, u6)
    # (2.45): τ = M̂ 𝕁⁻¹(u − 𝕁̇θ̇) + b̂ + Jᵀ F_e, 𝕁 = diag(J_r, I) J; then saturated
    Jbb, rr = d.Jbb, d.v6[4]
    for i in range(3):
        for c in range(n):
            Jbb[i, c] = Jr[i, 0] * d.J[0, c] + Jr[i, 1] * d.J[1, c] + Jr[i, 2] * d.J[2, c]
            Jbb[3 + i, c] = d.J[3 + i, c]
        rr[i] = u6[i] - (Jr[i, 0] * d.Jdu[0] + Jr[i, 1] * d.Jdu[1] + Jr[i, 2] * d.Jdu[2])
        rr[3 + i] = u6[3 + i] - d.Jdu[3 + i]
    qdd = np.linalg.solve(Jbb, rr)
    sat = False
    big = 0.0
    for i in range(n):
        acc = d.bm[i]
        for r in range(3):
            acc += d.J[r, i] * F[r]
        for c in range(n):
            acc += d.Mm[i, c] * qdd[c]
        d.tau_cmd[k, i] = acc
        if not abs(acc) <= big:
            big = abs(acc)
        if acc > d.tau_max[i]:
            acc = d.tau_max[i]
            sat = True
        elif acc < -d.tau_max[i]:
            acc = -d.tau_max[i]
            sat = True
        tau[i] = acc
        d.tau[k, i] = acc
        d.q[k, i] = qM[i]
        d.u[k, i] = uA[i]
    d.f_n[k] = f_r[0]
    d.gap[k] = gap
    d.sat[k] = 1.0 if sat else 0.0
    for r in range(6):
        for c in range(n):
            d.J_prev[r, c] = d.J[r, c]
        d.Jdu_prev[r] = d.Jdu[r]
    d.out[0] = big
    d.out[1] = k + 1
    d.out[2] += guard
    return big
