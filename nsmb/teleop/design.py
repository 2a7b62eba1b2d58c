"""Disturbance-estimator design of thesis Sec. 4.3.2, (4.25)–(4.38).

The estimator is ``F(s) = A(s)/(R(s) C(s)) = (εs+1)² A0(s)/(T0 s+1)^n`` ((4.28)–(4.30)) with
``A0`` chosen so that the disturbance class is absorbed:

* ``"step"``/``"ramp"``: ``A0 = 1`` ((4.32));
* ``"parabola"``: ``A0 = (n T0 + 2L) s + 1`` ((4.33)–(4.34));
* ``"diophantine"``: the truncated-Taylor Diophantine equation (4.36)–(4.37) for an absorption
  polynomial Φ (e.g. ``(s²+ω1²)(s²+ω2²)`` for sinusoids, (4.50)–(4.51));
* ``"interpolate"``: the exact alternative ``A0(s_i) = C(s_i) e^{2L s_i}`` at the roots of Φ.
"""

from __future__ import annotations

from math import factorial

import numpy as np
from numpy.typing import NDArray

from nsmb.teleop.filters import sos_from_zpk_continuous
from nsmb.teleop.models import check_eps

Poly = NDArray[np.float64]

A0_KINDS = ("step", "ramp", "parabola", "diophantine", "interpolate")


def check_estimator_order(n: int, T0: float) -> tuple[int, float]:
    """Validate ``C(s) = (T0 s + 1)^n``: integer n ≥ 1 and T0 > 0 (stable C, (4.29))."""
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    T0 = float(T0)
    if not np.isfinite(T0) or T0 <= 0.0:
        raise ValueError(f"T0 must be a finite positive number (stable C(s)), got {T0!r}")
    return int(n), T0


def check_delay(name: str, value: float) -> float:
    """Validate a delay in seconds (finite, ≥ 0)."""
    value = float(value)
    if not np.isfinite(value) or value < 0.0:
        raise ValueError(f"{name} must be a finite non-negative delay in seconds, got {value!r}")
    return value


def c_polynomial(n: int, T0: float) -> Poly:
    """Expanded ``C(s) = (T0 s + 1)^n`` — for design equations only, never for filtering."""
    n, T0 = check_estimator_order(n, T0)
    out = np.array([1.0])
    for _ in range(n):
        out = np.polymul(out, [T0, 1.0])
    return out


def sinusoid_phi(omegas: list[float] | NDArray) -> Poly:
    """Absorption polynomial ``Φ = Π (s² + ω_i²)`` for sinusoids of frequencies ω_i (4.50)."""
    phi = np.array([1.0])
    for w in np.atleast_1d(np.asarray(omegas, float)):
        if not np.isfinite(w) or w <= 0.0:
            raise ValueError(f"sinusoid frequencies must be positive, got {w!r}")
        phi = np.polymul(phi, [1.0, 0.0, w * w])
    return phi


def _diophantine(phi: Poly, n: int, T0: float, L: float, N: int) -> tuple[Poly, Poly]:
    """Solve (4.37) ``A0 Σ_{k≤N} (−2Ls)^k/k! + B Φ = C`` by equating coefficients.

    Degrees (the ones that reproduce (4.51); the thesis does not state them):
    ``deg A0 = deg Φ − 1``, ``deg B = deg A0 + N − deg Φ``.
    """
    p = len(phi) - 1
    if p < 1:
        raise ValueError(f"Phi must have degree >= 1, got {phi!r}")
    if N < 1 or int(N) != N:
        raise ValueError(f"Taylor order N must be an integer >= 1, got {N!r}")
    da = p - 1
    db = da + N - p
    if db < 0:
        raise ValueError(f"Taylor order N={N} too small for deg Phi={p} (need N >= 1)")
    n_eq = p + N  # coefficients of s^0 .. s^(p+N-1)
    C = c_polynomial(n, T0)
    if len(C) - 1 > n_eq - 1:
        raise ValueError(f"deg C = {n} exceeds the Diophantine degree {n_eq - 1}; raise N")
    taylor_asc = np.array([(-2.0 * L) ** k / factorial(k) for k in range(N + 1)])
    phi_asc = phi[::-1]
    M = np.zeros((n_eq, n_eq))
    for j in range(da + 1):  # unknown a_j (coefficient of s^j in A0)
        M[j : j + N + 1, j] += taylor_asc
    for j in range(db + 1):  # unknown b_j
        M[j : j + p + 1, da + 1 + j] += phi_asc
    rhs = np.zeros(n_eq)
    rhs[: len(C)] = C[::-1]
    x = np.linalg.solve(M, rhs)
    return x[: da + 1][::-1].copy(), x[da + 1 :][::-1].copy()


def _interpolate(phi: Poly, n: int, T0: float, L: float) -> Poly:
    """Exact ``A0(s_i) = C(s_i) e^{2 L s_i}`` at the roots of Φ (real coefficients)."""
    roots = np.roots(phi)
    p = len(roots)
    rows, rhs = [], []
    used = []
    for r in roots:
        if any(abs(r - u) < 1e-9 * max(1.0, abs(r)) or abs(r - np.conj(u)) < 1e-9 * max(1.0, abs(r))
               for u in used):
            continue
        used.append(r)
        target = (T0 * r + 1.0) ** n * np.exp(2.0 * L * r)
        powers = np.array([r**j for j in range(p)])
        if abs(r.imag) > 1e-12:
            rows += [powers.real, powers.imag]
            rhs += [target.real, target.imag]
        else:
            rows.append(powers.real)
            rhs.append(target.real)
    M = np.array(rows)
    if M.shape != (p, p):
        raise ValueError("Phi must have distinct roots for the interpolation design")
    a_asc = np.linalg.solve(M, np.array(rhs))
    return a_asc[::-1].copy()


def a0_polynomial(
    kind: str,
    *,
    n: int,
    T0: float,
    L: float,
    phi: Poly | None = None,
    N: int = 4,
) -> Poly:
    """Design ``A0(s)`` of the disturbance estimator (4.30)–(4.37).

    Parameters
    ----------
    kind : {"step", "ramp", "parabola", "diophantine", "interpolate"}
    n, T0 : int, float
        ``C(s) = (T0 s + 1)^n``.
    L : float
        Nominal one-way delay (the design uses the nominal round trip 2L, which (4.51)
        confirms).
    phi : ndarray, optional
        Absorption polynomial Φ for ``"diophantine"``/``"interpolate"``.
    N : int
        Taylor order of (4.36).

    Returns
    -------
    ndarray
        A0 coefficients, highest power first. Causality (4.38) is checked.
    """
    n, T0 = check_estimator_order(n, T0)
    L = check_delay("L", L)
    if kind in ("step", "ramp"):
        A0 = np.array([1.0])
    elif kind == "parabola":
        A0 = np.array([n * T0 + 2.0 * L, 1.0])
    elif kind in ("diophantine", "interpolate"):
        if phi is None:
            raise ValueError(f"kind={kind!r} needs the absorption polynomial phi")
        phi = np.asarray(phi, float)
        A0 = _diophantine(phi, n, T0, L, N)[0] if kind == "diophantine" else _interpolate(
            phi, n, T0, L)
    else:
        raise ValueError(f"kind must be one of {A0_KINDS}, got {kind!r}")
    check_causality(A0, n)
    return A0


def diophantine_b(phi: Poly, n: int, T0: float, L: float, N: int = 4) -> Poly:
    """The cofactor B(s) of (4.37) (for reporting)."""
    return _diophantine(np.asarray(phi, float), n, T0, L, N)[1]


def check_causality(A0: Poly, n: int) -> None:
    """(4.38): ``deg A = 2 + deg A0 ≤ deg C = n``."""
    A0 = np.trim_zeros(np.atleast_1d(np.asarray(A0, float)), "f")
    if len(A0) == 0:
        raise ValueError("A0 must be a nonzero polynomial")
    if 2 + len(A0) - 1 > n:
        raise ValueError(
            f"estimator not causal: deg A = 2 + deg A0 = {1 + len(A0)} > deg C = n = {n} (4.38)"
        )


def estimator_zpk(eps: float, A0: Poly, n: int, T0: float) -> tuple[NDArray, NDArray, float]:
    """Zeros, poles and gain of ``F(s) = (εs+1)² A0(s)/(T0 s+1)^n`` (4.28)–(4.30)."""
    check_eps(eps)
    n, T0 = check_estimator_order(n, T0)
    A0 = np.trim_zeros(np.atleast_1d(np.asarray(A0, float)), "f")
    check_causality(A0, n)
    zeros = np.concatenate([[-1.0 / eps, -1.0 / eps], np.roots(A0) if len(A0) > 1 else []])
    poles = np.full(n, -1.0 / T0)
    gain = eps**2 * A0[0] / T0**n
    return zeros.astype(complex), poles.astype(complex), float(gain)


def estimator_freqresp(
    s: NDArray[np.complex128], eps: float, A0: Poly, n: int, T0: float
) -> NDArray[np.complex128]:
    """F(s) evaluated without expanding ``(T0 s + 1)^n``."""
    return (eps * s + 1.0) ** 2 * np.polyval(A0, s) / (T0 * s + 1.0) ** n


def estimator_filter(eps: float, A0: Poly, n: int, T0: float, Ts: float) -> NDArray[np.float64]:
    """Tustin image ``F_z`` of the estimator as second-order sections, built from
    zeros, poles and gain (a direct form of ``(T0 s + 1)^n`` is unstable by round-off)."""
    z, p, k = estimator_zpk(eps, A0, n, T0)
    return sos_from_zpk_continuous(z, p, k, Ts)
