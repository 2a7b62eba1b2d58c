"""Dense Cholesky factor and solve (in place, no allocation) for the spatial step's small
SPD systems: the mass matrix ``M(q_M)`` and the weld Delassus block (:mod:`nsmb.spatial.step`,
:mod:`nsmb.spatial.projection`)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def cholesky(A, L, n):
    """Lower Cholesky factor of ``A[:n, :n]`` into ``L``; False if not positive definite."""
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
        for i in range(j):
            L[i, j] = 0.0
    return True


@njit(cache=True)
def cholesky_solve(L, x, n):
    """``x ← A⁻¹ x`` with ``A = L Lᵀ`` (in place)."""
    for i in range(n):
        v = x[i]
        for k in range(i):
            v -= L[i, k] * x[k]
        x[i] = v / L[i, i]
    for i in range(n - 1, -1, -1):
        v = x[i]
        for k in range(i + 1, n):
            v -= L[k, i] * x[k]
        x[i] = v / L[i, i]
