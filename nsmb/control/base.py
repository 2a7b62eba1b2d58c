"""The controller interface every nsmb controller implements.

The engine evaluates a controller once per time step, with a zero-order hold at
the step's midpoint ``(t_M, q_M, u_A)`` (spec nonsmooth-contact §11 #13), and adds
the returned generalized actuation to the smooth forces ``h`` of (3.39).
Controllers never reach into the engine; delay buffers, filters and estimator
states live inside them and are cleared by :meth:`Controller.reset`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray


@dataclass
class Sensors:
    """What a controller may read besides ``(t, q, u)``.

    Attributes
    ----------
    Lambda_N, Lambda_T : ndarray
        Normal and tangential contact impulses of the previous step, per contact (N·s).
    g_N : ndarray
        Normal gaps at the previous step's midpoint (m).
    h : float
        Time step (s); ``Lambda / h`` is the mean contact force over the step.
    extra : dict
        Scene-specific measurements (e.g. an end-effector wrench from a compliant wall).
    """

    Lambda_N: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    Lambda_T: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    g_N: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    h: float = 0.0
    extra: dict = field(default_factory=dict)


@runtime_checkable
class Controller(Protocol):
    """Generalized actuation from the measured state.

    ``__call__(t, q, u, sensors)`` returns an array of length ``n_u`` (the number of
    generalized velocities of the model it drives), zero on unactuated coordinates.
    """

    def reset(self) -> None:
        """Clear internal state (filters, delay buffers, integrators)."""
        ...

    def __call__(
        self,
        t: float,
        q: NDArray[np.float64],
        u: NDArray[np.float64],
        sensors: Sensors,
    ) -> NDArray[np.float64]:
        ...
