"""Compiled control laws that the engine evaluates inside its loop (no Python per step).

A Python controller (``reset()``, ``__call__(t, q, u, sensors) -> tau``, see
:mod:`nsmb.control.base`) costs one trip into the interpreter per step through
``numba.objmode`` (≈ 6 µs on this machine, more under load). A controller whose law
is one of the engine's compiled laws can also describe itself as plain data, a
:class:`ControlLaw`, through an optional method ``compiled_law() -> ControlLaw | None``.
:func:`nsmb.simulate.simulate` then evaluates the law in the compiled loop, with the same
arguments as the Python call (``t_M``, ``q_M``, ``u_A``, zero-order hold over the step), so
the two paths give the same trajectory; ``simulate(..., compiled_controller=False)`` forces
the Python call.

The laws are numba functions known to the engine at import time, picked by an integer
``kind`` (a numba function passed as an argument would not be cached, and the loop would
compile on every run). Their data are two flat arrays ``fp`` (float64) and ``ip`` (int64),
laid out by the law; ``fp`` may contain scratch space the law overwrites.

Laws
----
``LAW_PD_GRAVITY_STEP``
    Joint-space PD with gravity compensation of planar chains and a step reference,
    thesis (3.136): :func:`nsmb.control.pd.pd_gravity_kernel` (layout documented there),
    produced by :meth:`nsmb.control.pd.PDGravityController.compiled_law`.

Adding a law: write its kernel ``(t, q, u, fp, ip, out)``, give it the next ``kind`` and a
branch in :func:`eval_law`, and a ``compiled_law()`` on the controller that packs its data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from nsmb.control.pd import pd_gravity_kernel

__all__ = ["LAWS", "LAW_PD_GRAVITY_STEP", "ControlLaw", "eval_law", "law_of"]

LAW_PD_GRAVITY_STEP = 1
LAWS = {LAW_PD_GRAVITY_STEP: "pd-gravity-step"}
"""Compiled law kinds and their names (``Trajectory.metadata["controller_law"]``)."""


@dataclass(frozen=True, eq=False)
class ControlLaw:
    """A compiled control law as plain data: which law (``kind``) and its arrays.

    Parameters
    ----------
    kind : int
        One of :data:`LAWS`.
    fp : ndarray of float64, 1-D
        Real data (and scratch) of the law.
    ip : ndarray of int64, 1-D
        Integer data of the law.
    """

    kind: int
    fp: NDArray[np.float64]
    ip: NDArray[np.int64]

    def __post_init__(self) -> None:
        if isinstance(self.kind, bool) or not isinstance(self.kind, int | np.integer):
            raise ValueError(f"ControlLaw.kind must be an integer, got {self.kind!r}")
        if int(self.kind) not in LAWS:
            raise ValueError(f"ControlLaw.kind must be one of {sorted(LAWS)}, got {self.kind!r}")
        object.__setattr__(self, "kind", int(self.kind))
        for name, dt in (("fp", np.float64), ("ip", np.int64)):
            a = getattr(self, name)
            if not (isinstance(a, np.ndarray) and a.dtype == dt and a.ndim == 1):
                raise ValueError(
                    f"ControlLaw.{name} must be a 1-D {np.dtype(dt).name} array, got "
                    f"{type(a).__name__} {getattr(a, 'dtype', '')} {np.shape(a)}"
                )
        if not np.all(np.isfinite(self.fp)):
            raise ValueError("ControlLaw.fp must be finite")

    @property
    def name(self) -> str:
        """The law's name in :data:`LAWS`."""
        return LAWS[self.kind]


def law_of(controller: object) -> ControlLaw | None:
    """The compiled law a controller offers (``controller.compiled_law()``), or ``None``.

    Raises
    ------
    ValueError
        ``compiled_law()`` returned something other than a :class:`ControlLaw` or ``None``.
    """
    get = getattr(controller, "compiled_law", None)
    if get is None:
        return None
    law = get()
    if law is not None and not isinstance(law, ControlLaw):
        raise ValueError(
            f"{type(controller).__name__}.compiled_law() must return a ControlLaw or None, "
            f"got {type(law).__name__}"
        )
    return law


@njit(cache=True)
def eval_law(kind, t, q, u, fp, ip, out):
    """Evaluate law ``kind`` at ``(t, q, u)`` into ``out`` (the engine's ``tau``, n_u).

    Called by :func:`nsmb.stepping.run_steps` once per step with ``t = t_M``, ``q = q_M``,
    ``u = u_A``, exactly what the Python controller would be given.
    """
    if kind == LAW_PD_GRAVITY_STEP:
        pd_gravity_kernel(t, q, u, fp, ip, out)
