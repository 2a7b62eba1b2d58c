"""contact — the per-step contact problem of nsmb as plain data, and its solvers.

``ContactProblem`` holds ``ξ = G Λ + c`` with Signorini–Coulomb contacts and bilateral
rows (thesis (3.39)–(3.41), (D.15)–(D.18); spec nonsmooth-contact §5–§7); ``solve``
runs prox Gauss–Seidel, Lemke, OSQP or Clarabel and judges every answer by the same
natural-map residual. Never imports ``nsmb`` (like Siconos's numerics library). The
compiled kernels for the engine's hot loop are in :mod:`contact.kernels`.
"""

from pathlib import Path as _Path

from contact.jit_cache import invalidate_stale as _invalidate_stale

_invalidate_stale(_Path(__file__).parent)  # before any kernel is loaded from the cache

from contact.problem import ContactProblem  # noqa: E402
from contact.residual import natural_map_residual, residual_parts  # noqa: E402
from contact.solve import METHODS, ContactSolution, solve  # noqa: E402

__all__ = [
    "METHODS",
    "ContactProblem",
    "ContactSolution",
    "natural_map_residual",
    "residual_parts",
    "solve",
]
