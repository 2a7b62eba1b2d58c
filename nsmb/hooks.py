"""The two ways the compiled time-stepping loop (:func:`nsmb.engine.run_steps`) enters the
interpreter, for every family of systems.

A Python controller and a Python per-step solver (``contact.solve`` or a capture) are
installed in :data:`CONTROLLER_SLOT` / :data:`SOLVER_SLOT` by the ``simulate`` function that
runs the loop (saving and restoring what was there, so nested runs are fine); the loop calls
:func:`call_controller` / :func:`call_solver`, which cross into ``numba.objmode`` with scalars
and the loop's own arrays only. Each is its own function: it keeps the objmode block out of
the big loop body, where numba's lowering mishandles it.
"""

from __future__ import annotations

import numba
from numba import njit

CONTROLLER_SLOT: list = [None]
SOLVER_SLOT: list = [None]


def _controller_callback(k, t):
    CONTROLLER_SLOT[0](k, t)


def _solver_callback(k, G, c, mu, nb, lam, xi, info):
    SOLVER_SLOT[0](k, G, c, mu, nb, lam, xi, info)


def _solver_callback_box(k, G, c, mu, nb, box, lam, xi, info):
    SOLVER_SLOT[0](k, G, c, mu, nb, lam, xi, info, box)


@njit(cache=True)
def call_controller(k, tm):
    """Run the installed controller for step ``k`` at ``t_M = tm``; it reads ``q_M``, ``u_A``
    and writes ``tau`` in arrays it shares with the loop."""
    with numba.objmode():
        _controller_callback(k, tm)


@njit(cache=True)
def call_solver(k, G, c, mu, nb, lam, xi, info):
    """Run the installed Python solver on the step problem ``(G, c, mu, nb)``; it writes
    ``lam``, ``xi`` and ``info = (iterations, status, ·)``."""
    with numba.objmode():
        _solver_callback(k, G, c, mu, nb, lam, xi, info)


@njit(cache=True)
def call_solver_box(k, G, c, mu, nb, box, lam, xi, info):
    """:func:`call_solver` for a step problem with box rows (set-valued joint friction,
    bounds ``box``, the last unknowns): the installed solver is called with ``box`` as a
    ninth argument."""
    with numba.objmode():
        _solver_callback_box(k, G, c, mu, nb, box, lam, xi, info)
