"""Discrete filters as cascades of second-order sections (a direct-form
realisation of ``(T0 s + 1)^n`` is unstable by round-off: its poles map to ``z ≈ 1``).

Every discrete operator of the teleoperation loop (local controllers, the nominal loop
``T̃_z``, the estimator ``F_z``) is stored as an ``(n_sections, 6)`` SOS array
``[b0, b1, b2, 1, a1, a2]`` and run with the transposed direct form II kernel
:func:`sos_step`. The estimator's n-fold pole at ``−1/T0`` maps to ``z ≈ 1``; expanding
``(T0 s + 1)^n`` into one polynomial puts computed poles outside the unit circle
(``|z| = 1.00077`` for n = 5, T0 = 3 s, Ts = 1 ms), so high-order filters are only ever
built from zeros, poles and gain.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.signal import bilinear_zpk, tf2sos, zpk2sos


@njit(cache=True)
def sos_step(sos: np.ndarray, zi: np.ndarray, x: float) -> float:
    """One sample through an SOS cascade (transposed direct form II), state ``zi`` in place.

    Parameters
    ----------
    sos : ndarray, shape (n_sections, 6)
        Sections ``[b0, b1, b2, a0 = 1, a1, a2]``.
    zi : ndarray, shape (n_sections, 2)
        Section states, updated in place.
    x : float
        Input sample.

    Returns
    -------
    float
        Output sample.
    """
    y = x
    for i in range(sos.shape[0]):
        xi = y
        y = sos[i, 0] * xi + zi[i, 0]
        zi[i, 0] = sos[i, 1] * xi - sos[i, 4] * y + zi[i, 1]
        zi[i, 1] = sos[i, 2] * xi - sos[i, 5] * y
    return y


@njit(cache=True)
def estimate_step(F: np.ndarray, zF: np.ndarray, mismatch: float, dhat_max: float) -> float:
    """One sample of IMPACT's disturbance estimate ``d̂ = F_z{ℰ}`` (thesis (4.28)–(4.30)) from
    the mismatch ``ℰ = y − m[k − d_L]``, clipped to ``±dhat_max``; state ``zF`` in place."""
    dh = sos_step(F, zF, mismatch)
    if dh > dhat_max:
        return dhat_max
    if dh < -dhat_max:
        return -dhat_max
    return dh


@njit(cache=True)
def ss_step(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: float, x: np.ndarray,
            tmp: np.ndarray, u: float) -> float:
    """One sample of a SISO discrete state-space filter ``x⁺ = A x + B u``, ``y = C x + D u``.

    ``x`` is updated in place; ``tmp`` is scratch of the same length.
    """
    n = x.shape[0]
    y = D * u
    for i in range(n):
        y += C[i] * x[i]
    for i in range(n):
        acc = B[i] * u
        for j in range(n):
            acc += A[i, j] * x[j]
        tmp[i] = acc
    for i in range(n):
        x[i] = tmp[i]
    return y


def _balance(sos: NDArray[np.float64]) -> NDArray[np.float64]:
    """Spread the overall gain evenly over the sections (keeps intermediate signals O(1))."""
    sos = sos.copy()
    mags = np.max(np.abs(sos[:, :3]), axis=1)
    if np.any(mags == 0.0):
        return sos
    total = np.exp(np.mean(np.log(mags)))
    sos[:, :3] *= (total / mags)[:, None]
    return sos


def sos_from_zpk_continuous(
    zeros: NDArray, poles: NDArray, gain: float, Ts: float
) -> NDArray[np.float64]:
    """Tustin image of a continuous zpk model, as balanced second-order sections."""
    zd, pd, kd = bilinear_zpk(np.asarray(zeros, complex), np.asarray(poles, complex),
                              float(gain), 1.0 / Ts)
    return _balance(zpk2sos(zd, pd, kd))


def sos_from_tf_discrete(num: NDArray, den: NDArray) -> NDArray[np.float64]:
    """SOS of a low-order discrete transfer function in powers of ``z^{-1}``."""
    num = np.atleast_1d(np.asarray(num, float))
    den = np.atleast_1d(np.asarray(den, float))
    if den[0] == 0.0:
        raise ValueError(f"den[0] must be nonzero (causal filter), got {den!r}")
    # pure delays z^{-k} (leading zeros of num) become separate sections; scipy's zpk2sos
    # would otherwise pad zeros at the origin and silently drop the delay
    k = 0
    while k < len(num) - 1 and num[k] == 0.0:
        k += 1
    if k > 0:
        delay = np.array([[0.0, 1.0, 0.0, 1.0, 0.0, 0.0]] * k)
        return np.vstack([sos_from_tf_discrete(num[k:], den), delay])
    n = max(len(num), len(den))
    num = np.concatenate([num, np.zeros(n - len(num))])
    den = np.concatenate([den, np.zeros(n - len(den))])
    if n == 1:
        return np.array([[num[0] / den[0], 0.0, 0.0, 1.0, 0.0, 0.0]])
    return tf2sos(num, den)


def sos_poles(sos: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Poles of an SOS cascade (roots of each section's denominator)."""
    out = []
    for sec in sos:
        a = np.trim_zeros(sec[3:], "b")
        if len(a) > 1:
            out.extend(np.roots(a))
    return np.array(out, dtype=complex)


def sos_freqresp(sos: NDArray[np.float64], omega: NDArray, Ts: float) -> NDArray[np.complex128]:
    """Frequency response ``H(e^{jωTs})`` of an SOS cascade."""
    zinv = np.exp(-1j * np.asarray(omega, float) * Ts)
    H = np.ones_like(zinv)
    for sec in sos:
        num = sec[0] + sec[1] * zinv + sec[2] * zinv**2
        H *= num / (sec[3] + sec[4] * zinv + sec[5] * zinv**2)
    return H


class SosFilter:
    """A stateful SOS filter for per-sample use (wraps :func:`sos_step`).

    Parameters
    ----------
    sos : ndarray, shape (n_sections, 6)
    """

    def __init__(self, sos: NDArray[np.float64]) -> None:
        self.sos = np.ascontiguousarray(sos, dtype=float)
        self.zi = np.zeros((self.sos.shape[0], 2))

    def reset(self) -> None:
        """Zero the section states (filter at rest)."""
        self.zi[:] = 0.0

    def step(self, x: float) -> float:
        """Filter one sample."""
        return sos_step(self.sos, self.zi, float(x))

    def poles(self) -> NDArray[np.complex128]:
        """Poles of the realised filter."""
        return sos_poles(self.sos)
