"""Compiled control laws: the optional fast half of the controller contract.

A Python controller (``reset()``, ``__call__(t, q, u, sensors) -> tau``, see
:mod:`nsmb.control.base`) costs one trip into the interpreter per engine step. A controller
whose law is one of the engine's compiled laws can also describe itself as plain data, a
:class:`ControlLaw`, through an optional method ``compiled_law() -> ControlLaw | None``; the
engine (:mod:`nsmb.actuation`) then evaluates the law inside its compiled loop with the same
arguments as the Python call (``t_M``, ``q_M``, ``u_A``, zero-order hold over the step), so the
two paths give the same trajectory. A :class:`ControlLaw` is itself accepted as
``simulate(..., controller=law)`` (plain, picklable data, no Python object needed).

The laws are picked by an integer ``kind`` (a numba function passed as an argument would not
be cached, and the loop would compile on every run). Their data are two flat arrays ``fp``
(float64) and ``ip`` (int64), laid out by the law; ``fp`` may contain scratch space the law
overwrites. The compiled code does not check indices, so :class:`ControlLaw` checks the layout
against the model size ``n_u`` when it is built.

Laws
----
``LAW_PD_GRAVITY_STEP``
    Joint-space PD with gravity compensation of planar chains and a step reference,
    thesis (3.136): :func:`nsmb.control.pd.pd_gravity_kernel` (layout documented there),
    produced by :meth:`nsmb.control.pd.PDGravityController.compiled_law`.

Adding a law: write its kernel ``(t, q, u, fp, ip, out)`` in :mod:`nsmb.control`, give it the
next ``kind`` here with a layout check in ``_LAYOUT``, a branch in
:func:`nsmb.actuation.eval_law`, and a ``compiled_law()`` on the controller that packs its data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["LAWS", "LAW_PD_GRAVITY_STEP", "ControlLaw", "law_of"]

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
    n_u : int
        Length of ``tau`` (and of ``q``, ``u``) of the model the law drives.
    fp : ndarray of float64, 1-D
        Real data (and scratch) of the law.
    ip : ndarray of int64, 1-D
        Integer data of the law.
    """

    kind: int
    n_u: int
    fp: NDArray[np.float64]
    ip: NDArray[np.int64]

    def __post_init__(self) -> None:
        if isinstance(self.kind, bool) or not isinstance(self.kind, int | np.integer):
            raise ValueError(f"ControlLaw.kind must be an integer, got {self.kind!r}")
        if int(self.kind) not in LAWS:
            raise ValueError(f"ControlLaw.kind must be one of {sorted(LAWS)}, got {self.kind!r}")
        object.__setattr__(self, "kind", int(self.kind))
        if isinstance(self.n_u, bool) or not isinstance(self.n_u, int | np.integer) \
                or self.n_u < 1:
            raise ValueError(f"ControlLaw.n_u must be a positive integer, got {self.n_u!r}")
        object.__setattr__(self, "n_u", int(self.n_u))
        for name, dt in (("fp", np.float64), ("ip", np.int64)):
            a = getattr(self, name)
            if not (isinstance(a, np.ndarray) and a.dtype == dt and a.ndim == 1):
                raise ValueError(
                    f"ControlLaw.{name} must be a 1-D {np.dtype(dt).name} array, got "
                    f"{type(a).__name__} {getattr(a, 'dtype', '')} {np.shape(a)}"
                )
        if not np.all(np.isfinite(self.fp)):
            raise ValueError("ControlLaw.fp must be finite")
        _LAYOUT[self.kind](self.fp, self.ip, self.n_u)

    @property
    def name(self) -> str:
        """The law's name in :data:`LAWS`."""
        return LAWS[self.kind]


def _check_pd_gravity_step(fp: NDArray, ip: NDArray, n_u: int) -> None:
    """The layout of :func:`nsmb.control.pd.pd_gravity_kernel`, with every index in range."""

    def bad(what: str) -> ValueError:
        return ValueError(f"ControlLaw (pd-gravity-step): {what}")

    if ip.size < 4:
        raise bad(f"ip needs the 4 sizes [n_j, n_s, n_ch, n_max], got {ip.size} entries")
    nj, ns, nch, nmax = (int(v) for v in ip[:4])
    if nj < 1 or ns < 0 or nch < 0 or nmax < 1:
        raise bad(f"sizes n_j={nj}, n_s={ns}, n_ch={nch}, n_max={nmax} out of range")
    if ip.size != 4 + nj + ns + 2 * nch:
        raise bad(f"ip has {ip.size} entries, the sizes need {4 + nj + ns + 2 * nch}")
    n_fp = 1 + 2 * nj * nj + nj + 2 * ns + 3 * nch * nmax + nj + 2 * nmax
    if fp.size != n_fp:
        raise bad(f"fp has {fp.size} entries, the sizes need {n_fp}")
    joints = ip[4:4 + nj]
    step_j = ip[4 + nj:4 + nj + ns]
    ch_off = ip[4 + nj + ns:4 + nj + ns + nch]
    ch_n = ip[4 + nj + ns + nch:]
    if np.any(joints < 0) or np.any(joints >= n_u):
        raise bad(f"joints {joints.tolist()} outside 0..{n_u - 1}")
    if np.any(step_j < 0) or np.any(step_j >= nj):
        raise bad(f"step joints {step_j.tolist()} outside 0..{nj - 1}")
    if np.any(ch_n < 1) or np.any(ch_n > nmax) or np.any(ch_off < 0) \
            or np.any(ch_off + ch_n > n_u):
        raise bad(f"chains at {ch_off.tolist()} with {ch_n.tolist()} joints do not fit n_u={n_u}")


_LAYOUT = {LAW_PD_GRAVITY_STEP: _check_pd_gravity_step}


def law_of(controller: object) -> ControlLaw | None:
    """The compiled law of ``controller``: itself if it is a :class:`ControlLaw`, else what
    ``controller.compiled_law()`` returns (``None`` if it has no such method).

    Raises
    ------
    ValueError
        ``compiled_law()`` returned something other than a :class:`ControlLaw` or ``None``.
    """
    if isinstance(controller, ControlLaw):
        return controller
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
