"""Natural-map residual of the full contact law, computed by ``contact`` for every method.

For a candidate impulse ``Λ`` with ``ξ = G Λ + c`` the residual is (the natural map, with unit
r-factors, of the proximal-point forms of the laws):

* bilateral rows: ``|ξ_B|``;
* normals (Signorini (D.15)–(D.17)): ``|Λ_N - max(0, Λ_N - ξ_N)| = |min(Λ_N, ξ_N)|``;
* tangents (Coulomb (D.18)): ``|Λ_T - proj_{D(Λ_N)}(Λ_T - ξ_T)|`` with
  ``D(Λ_N) = {|Λ_T| <= μ max(Λ_N, 0)}`` (an interval in the planar case, a disk in the
  spatial case, where the Euclidean norm of the 2-vector is taken);
* box rows (joint friction, constant bounds ``b``): ``|Λ_F - clip(Λ_F - ξ_F, -b, b)|``.

``ρ = max`` of these is zero exactly at solutions of the law. The solver backends' own
status flags are never trusted: :func:`contact.solve` reports ``success=False`` when
``ρ`` is above the tolerance whatever the backend said (OSQP can report "solved" far off
tolerance, osqp/osqp#790). This module is the readable numpy version; the compiled twins
are :func:`contact.kernels.natural_map_residual_planar` and ``..._spatial``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contact.problem import ContactProblem

__all__ = ["ResidualParts", "natural_map_residual", "residual_parts"]


@dataclass(frozen=True)
class ResidualParts:
    """Per-row pieces of the natural-map residual.

    Attributes
    ----------
    bilateral : (n_bilateral,) ndarray
        ``|ξ_B|``.
    normal : (n_c,) ndarray
        ``|Λ_N - max(0, Λ_N - ξ_N)|`` per contact.
    tangent : (n_c,) ndarray
        ``|Λ_T - proj_D(Λ_T - ξ_T)|`` per contact.
    velocity : (m,) ndarray
        ``ξ = G Λ + c``.
    box : (n_box,) ndarray
        ``|Λ_F - clip(Λ_F - ξ_F, -b, b)|`` per box row.
    """

    bilateral: NDArray[np.float64]
    normal: NDArray[np.float64]
    tangent: NDArray[np.float64]
    velocity: NDArray[np.float64]
    box: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    @property
    def total(self) -> float:
        parts = [p for p in (self.bilateral, self.normal, self.tangent, self.box) if p.size]
        if not parts:
            return 0.0
        r = float(max(np.max(p) for p in parts))
        return r if np.isfinite(r) else float("inf")


def residual_parts(problem: ContactProblem, impulse: ArrayLike) -> ResidualParts:
    """Evaluate the natural map of the full law at ``impulse`` (see module docstring)."""
    lam = np.asarray(impulse, dtype=np.float64)
    if lam.shape != (problem.size,):
        raise ValueError(f"impulse must have shape ({problem.size},); got {lam.shape}")
    xi = problem.G @ lam + problem.c
    lam_b, lam_n, lam_t = problem.split(lam)
    xi_b, xi_n, xi_t = problem.split(xi)
    r_b = np.abs(xi_b)
    r_n = np.abs(lam_n - np.maximum(0.0, lam_n - xi_n))
    bound = problem.mu * np.maximum(lam_n, 0.0)
    v = lam_t - xi_t  # (n_c, dim-1)
    norm = np.linalg.norm(v, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(norm > bound, bound / np.where(norm > 0, norm, 1.0), 1.0)
    proj = v * scale[:, None]
    r_t = np.linalg.norm(lam_t - proj, axis=1)
    sx, b = problem.box_slice, problem.box_bound
    r_x = np.abs(lam[sx] - np.clip(lam[sx] - xi[sx], -b, b))
    return ResidualParts(bilateral=r_b, normal=r_n, tangent=r_t, velocity=xi, box=r_x)


def natural_map_residual(problem: ContactProblem, impulse: ArrayLike) -> float:
    """Max-norm natural-map residual ``ρ`` of the full law; ``inf`` if not finite."""
    return residual_parts(problem, impulse).total
