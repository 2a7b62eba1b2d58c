"""Input validation shared by the robot models (bad input -> ``ValueError`` naming it)."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray


@njit(cache=True)
def _all_finite(x):
    """``np.isfinite(x).all()`` for a 1-D float array, without numpy's per-call overhead."""
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return False
    return True


def as_vector(name: str, value: ArrayLike, n: int | None = None, *, nonneg: bool = False,
              positive: bool = False) -> NDArray[np.float64]:
    """Return ``value`` as a read-only float vector, raising ``ValueError`` naming ``name``.

    Parameters
    ----------
    name : str
        Parameter name used in the error message.
    value : array_like
        The candidate vector.
    n : int, optional
        Required length.
    nonneg, positive : bool
        Require every entry ``>= 0`` / ``> 0``.
    """
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric vector, got {value!r}") from exc
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"{name} must have length {n}, got {arr.shape[0]}: {arr.tolist()}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    if nonneg and np.any(arr < 0):
        raise ValueError(f"{name} must be >= 0, got {arr.tolist()}")
    if positive and np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def as_array(name: str, value: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Return ``value`` as a read-only float array of the given shape (finite entries)."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def state_vector(name: str, value: ArrayLike, n: int) -> NDArray[np.float64]:
    """A writable contiguous float copy of a joint-space vector of length ``n`` (finite)."""
    arr = np.ascontiguousarray(value, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")
    if not _all_finite(arr):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def check_inertia_tensor(name: str, inertia: NDArray[np.float64], *,
                         triangle: bool = True, rtol: float = 1e-9) -> None:
    """Check that a 3x3 centroidal inertia tensor is physical.

    A rigid body's inertia tensor is symmetric positive semi-definite and its
    principal moments satisfy the triangle inequalities
    ``I1 + I2 >= I3`` (cyclically).

    Parameters
    ----------
    name : str
        Name used in the error message.
    inertia : ndarray, shape (3, 3)
    triangle : bool
        Also require the triangle inequalities (off for lumped published data sets such
        as the Puma 560, whose link-3 moments violate them).
    rtol : float
        Relative tolerance, scaled by the largest moment.
    """
    scale = max(float(np.max(np.abs(inertia))), 1e-300)
    if not np.allclose(inertia, inertia.T, rtol=0.0, atol=rtol * scale):
        raise ValueError(f"{name} must be symmetric, got {inertia.tolist()}")
    eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if eig[0] < -rtol * scale:
        raise ValueError(
            f"{name} must be positive semi-definite, got principal moments {eig.tolist()}")
    if triangle:
        a, b, c = eig  # ascending: the binding inequality is a + b >= c
        if a + b < c - rtol * scale:
            raise ValueError(
                f"{name} violates the triangle inequality of principal moments "
                f"({a:.6g} + {b:.6g} < {c:.6g}); not a rigid body's inertia")
