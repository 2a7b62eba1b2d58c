"""Robustness quantities of thesis Sec. 2.6: ``Ξ``, ``Ξ̃ = 𝔗Ξ``, the bound (2.90).

With the controller's model ``(M̂, Ĉ, ĝ, τ̂_f = 0)`` the closed loop is ``v̇ = u + Ξ`` (2.70),

    ``Ξ = −𝕁[A𝕁⁻¹(u − 𝕁̇θ̇) + M⁻¹(δC θ̇ + τ_f + δg)]``,   ``A = I − M⁻¹M̂``,

which is (2.71) written out (Remark 2.20, (2.89), (A.36)); the loops log ``Ξ`` from the
plant's true acceleration (:attr:`ArmRun.xi_vec`) and :func:`xi_from_models` evaluates the
right-hand side, so the two can be held equal. The error dynamics (2.74) see
``Ξ̃ = 𝔗Ξ`` with ``𝔗 = diag(I₃, ½Eᵀ)``.

**The bound (2.90)** ``‖Ξ̃‖ ≤ ϱ = ρ₄‖x‖² + ρ₃‖x‖ + ρ₂‖x‖^α2 + ρ₁‖x‖^α1 + ρ₀`` is assembled
term by term from (A.30)–(A.39), with ``x = [e_r; ε_de; ė_r; ε̇_de]`` and
``e_r,n = f_d,n/k_e − φ`` (the reference (2.58), exact in contact for any ``f_d(t)``).
Corrections to the printed constants (2.91)–(2.95), each needed for the inequality to hold:

1. ``‖𝕁‖ ≤ 𝕁_M = max(J_r,M, 1) J_M`` multiplies the ``α_M`` term too ((A.32) drops ``J_M``).
2. (A.36) is ``𝕁M⁻¹`` (printed ``𝕁M``), so the Coriolis term is ``𝕁_M (C_M + Ĉ_M)/M_m``
   (printed: ``M_M C_M``, and ``M M_M C_M`` in (2.95)).
3. ``‖θ̇‖² ≤ 𝕁̃_M²‖v‖²``: the quadratic terms carry ``𝕁̃_M²`` (printed: ``𝕁̃_M``).
4. The linear force-feedback term is ``K_E = k_f k_e Σ`` ((2.60) drops ``k_f``); ``k_f k_e^α1`` is
in
   ``K̄_d,r`` (printed (2.94): ``k_f k_e^α1`` on ``‖x‖``).
5. ``‖v‖ ≤ ‖𝔗⁻¹‖(𝒱 + ‖ė‖)`` by (A.34) (printed: ``‖e‖``).
6. Time-varying ``f_d`` (study 2): ``v_d`` carries ``ḟ_d/k_e`` in its normal entry, and
   the controller's damping acts on ``−ṙ_n = ė_r,n − ḟ_d/k_e``, which adds
   ``(b_n/m_n)(sup|ḟ_d|/k_e)^α2`` to ``ρ₀`` (``|a + b|^α ≤ |a|^α + |b|^α``). The thesis
   assumes ``f_d`` constant.

``‖𝔗⁻¹‖ = max(1, 2/|η_de|)`` and ``‖𝔗̇‖ = ½‖Ė‖ = ½(η̇_de² + ‖ε̇_de‖²)^½`` are evaluated at
each sample (``ϱ(x, t)``, Remark 2.21: no finite constant exists as ``η_de → 0``).

**Workspace bounds** (2.77)–(2.88) are maxima/minima over sampled configurations: uniform
joint angles (all θ, since every joint is revolute) together with the run's own samples
(and their velocity directions for the quadratic terms ``C``, ``𝕁̇``), so that every
pointwise inequality used holds on the run. ``J̃_M = sup‖J⁻¹‖`` is unbounded over all θ
(Remark 2.19; the controller uses the exact inverse, no damped least squares), so it is
taken over the run's samples only. ``α_M = sup‖I − M⁻¹M̂‖`` is measured for the actual
perturbed ``M̂`` (the bound of Remark 2.20 is for a constant ``M̂``).

The derivation assumes the commanded torque is applied: where saturation clips it, the
difference ``𝕁M⁻¹(τ − τ_cmd)`` is outside ``Ξ`` of (2.71) and ``ϱ`` may be exceeded.
Only contact samples (``f_r,n < 0``) are in the scope of (2.90) (Prop. 2.14).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from nsmb.robots import SerialChain
from nsmb.robots.dynamics import gravity_torque, jacobian, jdot_qdot, mass_bias

Array = NDArray[np.float64]

__all__ = ["WorkspaceBounds", "workspace_bounds", "xi_from_models", "robustness",
           "rho_coefficients"]


@dataclass(frozen=True)
class WorkspaceBounds:
    """Constants of (2.77)–(2.84), (2.87)–(2.88) and Remark 2.20 (see the module docstring).

    ``M_m, M_M``: min ``λ_min(M)``, max ``λ_max(M)``; ``C_M, C_hat_M``: sup ``‖Cθ̇‖/‖θ̇‖²``
    (plant, model); ``G_M, G_hat_M``: sup ``‖g‖``, ``‖ĝ‖``; ``F1, F2``: ``‖τ_f‖ ≤ F1 + F2‖θ̇‖``;
    ``J_M``: sup ``‖J‖``; ``Jbar_M``: sup ``‖J̇θ̇‖/‖θ̇‖²``; ``Jinv_M``: sup ``‖J⁻¹‖`` (run only);
    ``Jr_M``, ``Jrinv_M``: ``‖J_r‖``, ``‖J_r⁻¹‖``; ``alpha_M``: sup ``‖I − M⁻¹M̂‖``;
    ``n_samples``: configurations used.
    """

    M_m: float
    M_M: float
    C_M: float
    C_hat_M: float
    G_M: float
    G_hat_M: float
    F1: float
    F2: float
    J_M: float
    Jbar_M: float
    Jinv_M: float
    Jr_M: float
    Jrinv_M: float
    alpha_M: float
    n_samples: int

    @property
    def JJ_M(self) -> float:
        """``‖𝕁‖ ≤ max(J_r,M, 1) J_M``."""
        return max(self.Jr_M, 1.0) * self.J_M

    @property
    def JJinv_M(self) -> float:
        """``‖𝕁⁻¹‖ ≤ J̃_r,M J̃_M`` (2.88), ``J̃_r,M`` for ``blkdiag(J_r, I)⁻¹``."""
        return max(self.Jrinv_M, 1.0) * self.Jinv_M

    @property
    def JJbar_M(self) -> float:
        """``‖𝕁̇θ̇‖ ≤ max(J_r,M, 1) J̄_M ‖θ̇‖²`` (``J_r`` constant for a plane)."""
        return max(self.Jr_M, 1.0) * self.Jbar_M


def _quad(chain: SerialChain, q: Array, d: Array, g: Array) -> float:
    """``‖C(q, d) d‖`` for a unit direction ``d``."""
    return float(np.linalg.norm(mass_bias(chain, q, d)[1] - g))


def workspace_bounds(plant: SerialChain, model: SerialChain, J_r: Array, q_run: Array,
                     u_run: Array, *, n_uniform: int = 500, seed: int = 0) -> WorkspaceBounds:
    """Sample the constants of (2.77)–(2.88) (module docstring: which sets, and why).

    Parameters
    ----------
    plant, model : SerialChain
        True chain (its friction gives ``F1, F2``) and the controller's model.
    J_r : (3, 3) ndarray
        Task-coordinate Jacobian of the plane (constant).
    q_run, u_run : (k, n) ndarray
        Configurations and velocities of the run (their directions enter ``C_M``, ``J̄_M``).
    n_uniform : int
        Uniform samples of ``[−π, π]ⁿ``.
    seed : int
        Seed of the uniform samples.
    """
    if n_uniform < 0:
        raise ValueError(f"n_uniform must be >= 0, got {n_uniform}")
    q_run = np.atleast_2d(np.asarray(q_run, dtype=np.float64))
    u_run = np.atleast_2d(np.asarray(u_run, dtype=np.float64))
    if q_run.shape != u_run.shape or q_run.shape[1] != plant.n:
        raise ValueError(f"q_run and u_run must be (k, {plant.n}), got {q_run.shape}, "
                         f"{u_run.shape}")
    rng = np.random.default_rng(seed)
    n = plant.n
    q_uni = rng.uniform(-np.pi, np.pi, (n_uniform, n))
    d_uni = rng.normal(size=(n_uniform, n))
    d_uni /= np.linalg.norm(d_uni, axis=1, keepdims=True)
    un = np.linalg.norm(u_run, axis=1)
    d_run = np.where(un[:, None] > 0, u_run / np.maximum(un, 1e-300)[:, None], d_uni[:1] if
                     n_uniform else np.eye(n)[:1])
    M_m, M_M = np.inf, 0.0
    C_M = Ch_M = G_M = Gh_M = J_M = Jb_M = Jinv_M = alpha_M = 0.0
    for qs, ds, on_run in ((q_uni, d_uni, False), (q_run, d_run, True)):
        for q, d in zip(qs, ds, strict=True):
            M, _ = mass_bias(plant, q, np.zeros(n))
            Mh, _ = mass_bias(model, q, np.zeros(n))
            g = gravity_torque(plant, q)
            gh = gravity_torque(model, q)
            lam = np.linalg.eigvalsh(0.5 * (M + M.T))
            M_m, M_M = min(M_m, lam[0]), max(M_M, lam[-1])
            alpha_M = max(alpha_M, np.linalg.norm(np.eye(n) - np.linalg.solve(M, Mh), 2))
            G_M, Gh_M = max(G_M, np.linalg.norm(g)), max(Gh_M, np.linalg.norm(gh))
            C_M = max(C_M, _quad(plant, q, d, g))
            Ch_M = max(Ch_M, _quad(model, q, d, gh))
            J = jacobian(plant, q)
            J_M = max(J_M, np.linalg.norm(J, 2))
            Jb_M = max(Jb_M, np.linalg.norm(jdot_qdot(plant, q, d)))
            if on_run:
                Jinv_M = max(Jinv_M, 1.0 / np.linalg.svd(J, compute_uv=False)[-1])
    fr = plant.friction
    if fr is None:
        F1 = F2 = 0.0
    else:
        F1 = float(np.linalg.norm(fr.coulomb + np.abs(fr.offset)))
        F2 = float(fr.viscous.max())
    Jr = np.asarray(J_r, dtype=np.float64)
    return WorkspaceBounds(
        M_m=float(M_m), M_M=float(M_M), C_M=float(C_M), C_hat_M=float(Ch_M), G_M=float(G_M),
        G_hat_M=float(Gh_M), F1=F1, F2=F2, J_M=float(J_M), Jbar_M=float(Jb_M),
        Jinv_M=float(Jinv_M), Jr_M=float(np.linalg.norm(Jr, 2)),
        Jrinv_M=float(np.linalg.norm(np.linalg.inv(Jr), 2)), alpha_M=float(alpha_M),
        n_samples=int(n_uniform + len(q_run)))


def xi_from_models(plant: SerialChain, model: SerialChain, J_r: Array, q: Array, qd: Array,
                   u_task: Array, tau_f: Array) -> Array:
    """Right-hand side of (2.71): ``−𝕁[A𝕁⁻¹(u − 𝕁̇θ̇) + M⁻¹(δCθ̇ + τ_f + δg)]``.

    ``tau_f`` is the plant's friction torque acting at this sample (``τ̂_f = 0``).
    Unsaturated torques assumed.
    """
    n = plant.n
    M, b = mass_bias(plant, q, qd)
    Mh, bh = mass_bias(model, q, qd)
    J = jacobian(plant, q)
    JJ = np.vstack((J_r @ J[:3], J[3:]))
    Jd = jdot_qdot(plant, q, qd)
    JJd = np.r_[J_r @ Jd[:3], Jd[3:]]
    A = np.eye(n) - np.linalg.solve(M, Mh)
    inner = A @ np.linalg.solve(JJ, u_task - JJd) + np.linalg.solve(M, (b - bh) + tau_f)
    return -(JJ @ inner)


def rho_coefficients(wb: WorkspaceBounds, *, T_inv: Array, T_dot: Array, acc_d: float,
                     vel_d: float, fdot_ke: float, gains, k_e: float) -> Array:
    """``(ρ₀, …, ρ₄)`` of (2.90), corrected (module docstring), per sample.

    Parameters
    ----------
    wb : WorkspaceBounds
    T_inv, T_dot : (k,) ndarray
        ``‖𝔗⁻¹‖`` and ``‖𝔗̇‖`` at each sample.
    acc_d, vel_d : float
        ``√(𝒜_M² + ℵ_M²)`` and ``√(𝒱_M² + Ω_M²)`` (2.82) (``v_d`` with ``ḟ_d/k_e``).
    fdot_ke : float
        ``sup|ḟ_d,n|/k_e``.
    gains : ImpedanceGains
    k_e : float
        Wall stiffness (the oracle knows it; the controller does not).

    Returns
    -------
    (k, 5) ndarray
        Columns ``ρ₀ … ρ₄``.
    """
    g = gains.packed
    a1, a2 = gains.alpha1, gains.alpha2
    m = np.r_[g[0:3], g[12:15]]
    b = np.r_[g[3:6], g[15:18]]
    kf = g[9:12]
    kd = np.r_[g[6:9], g[18:21]].copy()
    if g[23] > 0.5:                     # force term K_f (e_f + Sig(e_f)^α1) of (2.56)
        kd[0] += kf[0] * k_e**a1        # K̄_d,r (2.60); "single" (K_f e_f) has only K_E
    beta, kappa = np.max(b / m), np.max(kd / m)
    kappa_E = kf[0] * k_e / m[0]        # K_E = k_f k_e Σ ((2.60) drops k_f)
    c1, c2 = 6.0 ** ((1 - a1) / 2), 6.0 ** ((1 - a2) / 2)
    a = wb.JJ_M * wb.alpha_M * wb.JJinv_M
    s = wb.JJ_M / wb.M_m
    K2 = wb.JJ_M * ((wb.C_M + wb.C_hat_M) / wb.M_m + wb.alpha_M * wb.JJinv_M * wb.JJbar_M)
    T, D = np.asarray(T_inv, dtype=np.float64), np.asarray(T_dot, dtype=np.float64)
    W = wb.JJinv_M * T
    V = vel_d
    rho = np.empty((T.shape[0], 5))
    rho[:, 0] = (a * T * (acc_d + D * V * (1 + T) + (b[0] / m[0]) * fdot_ke**a2)
                 + s * (wb.G_M + wb.G_hat_M) + s * (wb.F1 + wb.F2 * W * V) + K2 * W**2 * V**2)
    rho[:, 1] = a * T * c1 * kappa
    rho[:, 2] = a * T * c2 * beta
    rho[:, 3] = a * T * (D * T + kappa_E) + s * wb.F2 * W + 2 * K2 * W**2 * V
    rho[:, 4] = K2 * W**2
    return rho


def robustness(res, plant: SerialChain, model: SerialChain, controller, k_e: float, *,
               stride: int = 10, n_uniform: int = 500, seed: int = 0) -> dict:
    """``‖Ξ̃‖`` against ``ϱ(x, t)`` (2.90) along a recorded run (every ``stride``-th sample).

    Parameters
    ----------
    res : ArmRun
    plant, model : SerialChain
        True chain and controller model of the run.
    controller : HybridImpedanceController
        Supplies the gains, task frame and reference of the run.
    k_e : float
        True wall stiffness.

    Returns
    -------
    dict
        ``t``, ``x_norm``, ``xi_tilde_norm``, ``varrho``, ``rho`` (k × 5), ``in_contact``,
        ``saturated`` (arrays over the used samples) and ``bounds`` (the
        :class:`WorkspaceBounds` as a dict), ``summary`` (scalars for the run outputs).
    """
    from nsmb.control.fthic_law import reference_table

    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    idx = np.arange(0, len(res.t), int(stride))
    t = res.t[idx]
    q, qd = res.q[idx], res.u[idx]
    Jr = controller.frame.J_r
    ref = reference_table(controller.reference, t)
    # references (2.82) on the whole run, with v_d's normal entry f_d'/k_e
    ref_all = reference_table(controller.reference, res.t)
    fdot = np.gradient(ref_all[:, 9], res.t)
    v_d = np.column_stack((fdot / k_e, ref_all[:, 4:6], ref_all[:, 16:19]))
    acc_d = float(np.sqrt(np.max(np.sum(ref_all[:, 6:9] ** 2, axis=1))
                          + np.max(np.sum(ref_all[:, 19:22] ** 2, axis=1))))
    vel_d = float(np.sqrt(np.max(np.sum(v_d[:, :3] ** 2, axis=1))
                          + np.max(np.sum(v_d[:, 3:] ** 2, axis=1))))
    fdot_ke = float(np.abs(fdot).max() / k_e)
    x = np.empty((len(idx), 12))
    T_inv = np.empty(len(idx))
    T_dot = np.empty(len(idx))
    for i, (qq, uu) in enumerate(zip(q, qd, strict=True)):
        J = jacobian(plant, qq)
        v = J @ uu
        rdot = Jr @ v[:3]
        w_e = v[3:]
        k = idx[i]
        e_f = res.f_n[k] - res.f_d[k]
        fd_dot = np.interp(t[i], res.t, fdot)
        x[i, 0] = -e_f / k_e                           # e_r,n = f_d/k_e − φ (in contact)
        x[i, 1:3] = res.r_d[k, 1:] - res.r_e[k, 1:]
        x[i, 6] = fd_dot / k_e - rdot[0]
        x[i, 7:9] = ref[i, 4:6] - rdot[1:]
        eta, eps = res.q_de[k, 0], res.q_de[k, 1:]
        w_d = ref[i, 16:19]
        dw = w_d - w_e
        eta_dot = -0.5 * eps @ dw                       # (2.29)
        eps_dot = 0.5 * (eta * dw - np.cross(eps, w_d + w_e))   # (2.30)
        x[i, 3:6] = eps
        x[i, 9:12] = eps_dot
        T_inv[i] = max(1.0, 2.0 / abs(eta))
        T_dot[i] = 0.5 * np.sqrt(eta_dot**2 + eps_dot @ eps_dot)
    wb = workspace_bounds(plant, model, Jr, q, qd, n_uniform=n_uniform, seed=seed)
    rho = rho_coefficients(wb, T_inv=T_inv, T_dot=T_dot, acc_d=acc_d, vel_d=vel_d,
                           fdot_ke=fdot_ke, gains=controller.gains, k_e=k_e)
    X = np.linalg.norm(x, axis=1)
    a1, a2 = controller.gains.alpha1, controller.gains.alpha2
    varrho = rho[:, 4] * X**2 + rho[:, 3] * X + rho[:, 2] * X**a2 + rho[:, 1] * X**a1 + rho[:, 0]
    xt = np.linalg.norm(res.xi_tilde[idx], axis=1)
    contact = res.f_n[idx] < 0.0
    sat = res.saturated[idx]
    scope = contact & ~sat
    ratio = xt / varrho
    summary = {
        "samples": int(len(idx)), "samples_in_scope": int(scope.sum()),
        "max_xi_tilde": float(xt.max()), "max_xi_tilde_in_scope":
            float(xt[scope].max()) if scope.any() else float("nan"),
        "min_varrho": float(varrho.min()), "max_ratio_in_scope":
            float(ratio[scope].max()) if scope.any() else float("nan"),
        "violations_in_scope": int(np.count_nonzero(ratio[scope] > 1.0)),
        "violations_saturated": int(np.count_nonzero(ratio[sat] > 1.0)),
        "max_norm_x": float(X.max()), "max_T_inv": float(T_inv.max()),
        "acc_d": acc_d, "vel_d": vel_d, "fdot_over_ke": fdot_ke,
        "rho_at_max_ratio": rho[int(np.argmax(np.where(scope, ratio, -np.inf)))].tolist()
            if scope.any() else None,
    }
    return {"t": t, "x_norm": X, "xi_tilde_norm": xt, "varrho": varrho, "rho": rho,
            "in_contact": contact, "saturated": sat, "bounds": asdict(wb), "summary": summary}
