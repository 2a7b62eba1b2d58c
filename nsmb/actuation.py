"""The engine's evaluation of compiled control laws (no Python per step).

A controller may describe its law as plain data, a :class:`~nsmb.control.laws.ControlLaw`
(the optional ``compiled_law()`` of the controller contract, :mod:`nsmb.control.laws`).
:func:`nsmb.simulate.simulate` then evaluates it here, inside the compiled loop, with the same
arguments as the Python call (``t_M``, ``q_M``, ``u_A``, zero-order hold over the step), so the
two paths give the same trajectory; ``simulate(..., compiled_controller=False)`` forces the
Python call.

The laws are numba functions known to the engine at import time, picked by an integer
``kind``; :func:`eval_law` branches on it. Dependencies run one way: the engine imports the
laws' kernels from :mod:`nsmb.control`, the controllers do not import the engine.
"""

from __future__ import annotations

from numba import njit

from nsmb.control.laws import LAW_PD_GRAVITY_STEP, LAWS, ControlLaw, law_of
from nsmb.control.pd import pd_gravity_kernel

__all__ = ["LAWS", "LAW_PD_GRAVITY_STEP", "ControlLaw", "eval_law", "law_of"]


@njit(cache=True)
def eval_law(kind, t, q, u, fp, ip, out):
    """Evaluate law ``kind`` at ``(t, q, u)`` into ``out`` (the engine's ``tau``, n_u).

    Called by :func:`nsmb.engine.run_steps` once per step with ``t = t_M``, ``q = q_M``,
    ``u = u_A``, exactly what the Python controller would be given.
    """
    if kind == LAW_PD_GRAVITY_STEP:
        pd_gravity_kernel(t, q, u, fp, ip, out)
