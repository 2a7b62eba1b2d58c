"""Impedance tuning (thesis (3.133)–(3.135)), stability-condition checks, Lemma 3.5 diagnostics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nsmb.grasp.so3 import skew

Array = NDArray[np.float64]


def require_spd(name: str, A: Array, *, tol: float = 0.0) -> Array:
    """Return ``A`` as a float array; ``ValueError`` if it is not symmetric positive definite.

    Symmetry is checked to 1e-9 relative; positive definiteness by the smallest eigenvalue > tol.
    """
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"{name} must be a square matrix, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{name} has non-finite entries")
    scale = max(float(np.max(np.abs(A))), 1e-300)
    if np.max(np.abs(A - A.T)) > 1e-9 * scale:
        raise ValueError(
            f"{name} must be symmetric (max |A - A^T| = {np.max(np.abs(A - A.T)):.3g})"
        )
    lam_min = float(np.linalg.eigvalsh(A).min())
    if lam_min <= tol:
        raise ValueError(f"{name} must be positive definite (smallest eigenvalue {lam_min:.6g})")
    return A


def require_positive_diagonal(name: str, A: Array) -> Array:
    """``A`` must be diagonal with positive entries (S_i0, B_i0 of (3.134)–(3.135))."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"{name} must be a square matrix, got shape {A.shape}")
    if np.any(A - np.diag(np.diag(A))):
        raise ValueError(f"{name} must be diagonal")
    if np.any(~np.isfinite(np.diag(A))) or np.any(np.diag(A) <= 0):
        raise ValueError(f"{name} must have positive diagonal entries, got {np.diag(A)}")
    return A


def ee_inertia(J: Array, M: Array) -> Array:
    """End-effector (operational-space) inertia D = (J M⁻¹ Jᵀ)⁻¹ (3.133)."""
    require_spd("M", M)
    A = J @ np.linalg.solve(M, J.T)
    return np.linalg.inv(0.5 * (A + A.T))


@dataclass(frozen=True)
class ImpedanceGains:
    """D_i, B_i, S_i of the internal-force impedance (3.61), from (3.133)–(3.135)."""

    D: Array
    B: Array
    S: Array
    Q: Array


def impedance_gains(D: Array, S0: Array, B0: Array) -> ImpedanceGains:
    """S = Q S0 Qᵀ, B = 2 Q B0 S0^{1/2} Qᵀ with D = Q Qᵀ (Cholesky) — thesis (3.134)–(3.135).

    With S0 = 100 I, B0 = I this gives S = 100 D, B = 20 D: per direction
    Δẍ + 20 Δẋ + 100 Δx = D⁻¹ Δh_I (critically damped at 10 rad/s).
    """
    D = require_spd("D_i", D)
    S0 = require_positive_diagonal("S_i0", S0)
    B0 = require_positive_diagonal("B_i0", B0)
    if S0.shape != D.shape or B0.shape != D.shape:
        raise ValueError(f"S_i0 {S0.shape} and B_i0 {B0.shape} must match D_i {D.shape}")
    Q = np.linalg.cholesky(D)
    S = Q @ S0 @ Q.T
    B = 2.0 * Q @ B0 @ np.sqrt(S0) @ Q.T
    return ImpedanceGains(D=D, B=0.5 * (B + B.T), S=0.5 * (S + S.T), Q=Q)


@dataclass(frozen=True)
class Lemma35Diagnostics:
    """Rank/σ of Γ (3.105) and Ψ (3.106) for two arms (Lemma 3.5; logged at t = 0)."""

    Gamma: Array
    Psi: Array
    rank_Gamma: int
    rank_Psi: int
    sv_Gamma: Array
    sv_Psi: Array


def lemma35(
    S1: Array, S2: Array, R1r: Array, p12_1: Array, tol: float = 1e-9
) -> Lemma35Diagnostics:
    """Γ and Ψ of Lemma 3.5 with S_i partitioned [[S_t, S_c], [S_cᵀ, S_α]] (3.90)–(3.91)."""
    S1t, S1c, S1a = S1[:3, :3], S1[:3, 3:], S1[3:, 3:]
    S2t, S2c, S2a = S2[:3, :3], S2[:3, 3:], S2[3:, 3:]
    Lp = skew(R1r @ p12_1)
    S2t_inv = np.linalg.inv(S2t)
    Ssum_inv = np.linalg.inv(S1t + S2t)
    K = S1c.T - Lp @ S1t - S2c.T @ S2t_inv @ S1t
    Gamma = -K @ Ssum_inv @ S2t
    Psi = S1a + S2a - Lp @ S1c - S2c.T @ S2t_inv @ (S1c + S2c) - K @ Ssum_inv @ (S1c + S2c)
    svG = np.linalg.svd(Gamma, compute_uv=False)
    svP = np.linalg.svd(Psi, compute_uv=False)
    rk = lambda sv: int(np.sum(sv > tol * max(sv[0], 1e-300)))  # noqa: E731
    return Lemma35Diagnostics(Gamma, Psi, rk(svG), rk(svP), svG, svP)


def object_impedance_check(D_o: Array, B_diff: Array, S_diff: Array) -> None:
    """Proposition 3.8: D_o, B_o − ΣB_env, S_o − ΣS_env positive definite, else ``ValueError``."""
    require_spd("D_o", D_o)
    require_spd("B_o - Sigma B_env", B_diff)
    require_spd("S_o - Sigma S_env", S_diff)


@dataclass(frozen=True)
class Lemma35W:
    """W of (3.110) at one instant with ``ΔR̃_1 = R_1d − R_1r ≠ 0`` (Lemma 3.5, App. E).

    ``det_normalized = det W / Π_k ‖W_k‖`` (rows ``W_k``) is 0 for a singular and ±1 for an
    orthogonal W; the raw ``det`` scales like ``‖ΔR̃_1‖³``.
    """

    W: Array
    det: float
    det_normalized: float
    dR_norm: float


def lemma35_W(S1: Array, S2: Array, R1d: Array, R1r: Array, p12_1: Array) -> Lemma35W:
    """W of Lemma 3.5 (3.110) with Γ, Ψ of (3.105)–(3.106) evaluated at the current ``R_1r``.

    Rows: ``(n_1d − n_1r)ᵀ Ψ⁻¹ Γ``, ``(s_1d − s_1r)ᵀ Ψ⁻¹ Γ`` and
    ``(p_12^1)ᵀ ΔR̃_1ᵀ Λ(R_1r p_12^1)`` (= ``((R_1d p_12^1) × (R_1r p_12^1))ᵀ``).
    """
    d = lemma35(S1, S2, R1r, p12_1)
    dR = np.asarray(R1d, dtype=float) - np.asarray(R1r, dtype=float)
    PG = np.linalg.solve(d.Psi, d.Gamma)
    W = np.vstack([dR[:, 0] @ PG, dR[:, 1] @ PG, p12_1 @ dR.T @ skew(R1r @ p12_1)])
    det = float(np.linalg.det(W))
    norms = np.linalg.norm(W, axis=1)
    dn = det / float(np.prod(norms)) if np.all(norms > 0) else 0.0
    return Lemma35W(W, det, dn, float(np.linalg.norm(dR)))
