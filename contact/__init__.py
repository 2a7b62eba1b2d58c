"""contact — the per-step contact problem of nsmb as plain data, and its solvers.

``ContactProblem`` holds ``ξ = G Λ + c`` with Signorini–Coulomb contacts, bilateral rows
and box rows (joint Coulomb friction with constant bounds, §2.8) (thesis (3.39)–(3.41),
(D.15)–(D.18)); ``solve``
runs prox Gauss–Seidel, Lemke, OSQP or Clarabel and judges every answer by the same
natural-map residual. Never imports ``nsmb`` (like Siconos's numerics library). The
compiled kernels for the engine's hot loop are in :mod:`contact.kernels`.

``import contact`` itself is cheap (no numpy, no numba): the names below are loaded on first
use, so a program that only needs the package's location (``nsmb --help``) does not pay for
the solvers.
"""

from __future__ import annotations

import importlib
import sys
import types
from pathlib import Path as _Path
from typing import TYPE_CHECKING, Any

from contact.jit_cache import invalidate_stale as _invalidate_stale

_invalidate_stale(_Path(__file__).parent)  # before any kernel is loaded from the cache

if TYPE_CHECKING:  # pragma: no cover
    from contact.problem import ContactProblem
    from contact.residual import natural_map_residual, residual_parts
    from contact.solve import METHODS, ContactSolution, solve

#: public name -> the submodule that defines it (imported on first access)
_LAZY = {
    "ContactProblem": "contact.problem",
    "natural_map_residual": "contact.residual",
    "residual_parts": "contact.residual",
    "METHODS": "contact.solve",
    "ContactSolution": "contact.solve",
    "solve": "contact.solve",
}


def __getattr__(name: str) -> Any:
    mod = _LAZY.get(name)
    if mod is None:
        raise AttributeError(f"module 'contact' has no attribute {name!r}")
    value = getattr(importlib.import_module(mod), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


class _Package(types.ModuleType):
    """``contact.solve`` stays the function: importing the submodule ``contact.solve`` makes
    the import system bind the module to the package's attribute, which is redirected to the
    module's function of the same name."""

    def __setattr__(self, name: str, value: Any) -> None:
        if isinstance(value, types.ModuleType) and _LAZY.get(name) == value.__name__:
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


__all__ = [
    "METHODS",
    "ContactProblem",
    "ContactSolution",
    "natural_map_residual",
    "residual_parts",
    "solve",
]
