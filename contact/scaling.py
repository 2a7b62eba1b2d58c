"""The scale of a contact problem, and the problem normalised to O(1) data.

A problem ``ξ = G Λ + c`` has a Delassus scale ``g`` (``max_i G_ii``, the largest entry of
a positive semidefinite ``G``) and a velocity scale ``v`` (``max|c|``); its impulses are of
size ``σ = v / g``. Both scales are rounded down to powers of two, so normalising

``Ĝ = G / g``, ``ĉ = c / v``, ``Λ = σ Λ̂``, ``ξ = v ξ̂``

is exact in floating point: ``Ĝ`` and ``ĉ`` have largest entries in ``[1, 2)``, every
operation on the normalised problem is the same operation on the original one up to a power
of two, and a problem scaled by ``2^k`` normalises to the very same bits. A zero scale
(``G = 0`` or ``c = 0``) is taken as 1.

The relative residual (:func:`relative_residual`) is the natural map of the normalised
problem divided by its size, ``ρ_rel = ρ̂(Λ̂) / (‖ĉ‖∞ + ‖Λ̂‖∞)``; in the original units

``ρ_rel = ρ_g(Λ) / (‖c‖∞ + g ‖Λ‖∞)``,
``ρ_g = max(|ξ_B|, |min(g Λ_N, ξ_N)|, g |Λ_T − proj_{D(Λ_N)}(Λ_T − ξ_T / g)|,
g |Λ_F − clip(Λ_F − ξ_F / g, ±b)|)`` (box bounds ``b`` are impulses: ``b̂ = b / σ``),

i.e. the natural map with r-factor ``1/g`` measured in velocity units, relative to the
velocity scale of the problem and of the answer. It is invariant under ``(G, c) → s (G, c)``
(the same impulse solves both) and under ``c → s c`` (the impulse scales by ``s``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contact.problem import ContactProblem
from contact.residual import natural_map_residual

__all__ = [
    "ProblemScale",
    "normalize",
    "problem_scale",
    "relative_from_normalized",
    "relative_residual",
]


def _pow2_floor(x: float) -> float:
    """The largest power of two ``<= x``; 1 for ``x`` zero or not finite."""
    if not (x > 0.0 and math.isfinite(x)):
        return 1.0
    _, e = math.frexp(x)  # x = f 2^e with f in [1/2, 1)
    return math.ldexp(1.0, e - 1)


@dataclass(frozen=True)
class ProblemScale:
    """Powers of two that normalise a problem (see module docstring).

    Attributes
    ----------
    delassus : float
        ``g = 2^⌊log2 max_i G_ii⌋`` (1 if ``G = 0``), units of ``G`` (m/s per N·s).
    velocity : float
        ``v = 2^⌊log2 max|c|⌋`` (1 if ``c = 0``), m/s.
    """

    delassus: float
    velocity: float

    @property
    def impulse(self) -> float:
        """``σ = v / g`` (N·s): ``Λ = σ Λ̂``."""
        return self.velocity / self.delassus


def problem_scale(problem: ContactProblem) -> ProblemScale:
    """The normalising powers of two of ``problem``."""
    if problem.size == 0:
        return ProblemScale(1.0, 1.0)
    d = problem.G.diagonal()
    g = max(d.tolist()) if d.size <= _SMALL else float(d.max())
    return ProblemScale(_pow2_floor(g), _pow2_floor(_max_abs(problem.c)))


# below this size a Python loop over the values beats a numpy reduction's call overhead
_SMALL = 64


def _max_abs(x: NDArray) -> float:
    """``max|x|`` (0 for an empty ``x``)."""
    if not x.size:
        return 0.0
    if x.size <= _SMALL:
        return float(max(map(abs, x.tolist())))
    return float(np.abs(x).max())


def normalize(problem: ContactProblem, scale: ProblemScale) -> ContactProblem:
    """``(G / g, c / v)`` with the same friction coefficients and layout, and the box
    bounds (impulses) divided by ``σ`` (exact)."""
    box = problem.box_bound
    return ContactProblem._trusted(
        problem.G / scale.delassus,
        problem.c / scale.velocity,
        problem.mu,  # shared, read-only
        problem.n_bilateral,
        problem.dim,
        problem.label,
        copy=False,
        box_bound=box / scale.impulse if box.size else box,
    )


def relative_from_normalized(rho_hat: float, c_hat: NDArray, lam_hat: NDArray) -> float:
    """``ρ̂ / (‖ĉ‖∞ + ‖Λ̂‖∞)`` (0 when both are 0 and ``ρ̂ = 0``; ``inf`` if not finite)."""
    if not math.isfinite(rho_hat):
        return float("inf")
    size = _max_abs(c_hat) + _max_abs(lam_hat)
    if not math.isfinite(size):
        return float("inf")
    if size == 0.0:
        return 0.0 if rho_hat == 0.0 else float("inf")
    return rho_hat / size


def relative_residual(problem: ContactProblem, impulse: ArrayLike) -> float:
    """Scale-invariant residual ``ρ_rel`` of ``impulse`` (module docstring); ``inf`` if not
    finite. ``contact.solve`` decides ``success`` on it."""
    lam = np.asarray(impulse, dtype=np.float64)
    if lam.shape != (problem.size,):
        raise ValueError(f"impulse must have shape ({problem.size},); got {lam.shape}")
    s = problem_scale(problem)
    pn = normalize(problem, s)
    lam_hat = lam / s.impulse
    return relative_from_normalized(natural_map_residual(pn, lam_hat), pn.c, lam_hat)
