"""Plant, local-controller and friction-compensation models of thesis Sec. 4.3.2.

Polynomials are numpy arrays, highest power first (the ``scipy.signal`` convention). Only
low-order polynomials (degree ≤ 3) are ever formed here; the high-order estimator filter is
built from poles and zeros in :mod:`nsmb.teleop.filters`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm
from scipy.signal import cont2discrete

Poly = NDArray[np.float64]


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")
    return value


def _check_nonnegative(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value < 0.0:
        raise ValueError(f"{name} must be a finite non-negative number, got {value!r}")
    return value


@dataclass(frozen=True)
class Plant1DOF:
    """Linear part of one teleoperation device, (4.3)–(4.6), (4.9)–(4.10).

    ``J q̈ + τ_c sgn(q̇) + B q̇ + C q = τ``; with exact Coulomb compensation the device is
    ``G(s) = 1 / (J s² + B s + C)``.

    Attributes
    ----------
    J : float
        Inertia (kg m² or kg), > 0.
    B : float
        Viscous friction (N m s/rad or N s/m), ≥ 0.
    C : float
        Stiffness, ≥ 0 (zero for every model of the thesis).
    tau_c : float
        Coulomb friction level τ_c of (4.5)–(4.6), ≥ 0.
    """

    J: float
    B: float
    C: float = 0.0
    tau_c: float = 0.0

    def __post_init__(self) -> None:
        _check_positive("J", self.J)
        _check_nonnegative("B", self.B)
        _check_nonnegative("C", self.C)
        _check_nonnegative("tau_c", self.tau_c)

    @property
    def den(self) -> Poly:
        """Denominator ``[J, B, C]`` of G(s) (numerator is 1)."""
        return np.array([self.J, self.B, self.C], dtype=float)

    def freqresp(self, s: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """G(s) evaluated at the complex points ``s``."""
        return 1.0 / (self.J * s**2 + self.B * s + self.C)

    def scaled(self, inertia: float = 1.0, damping: float = 1.0) -> Plant1DOF:
        """A perturbed copy (e.g. the 50 % nominal models of Table 4.2)."""
        return Plant1DOF(self.J * inertia, self.B * damping, self.C, self.tau_c)


def check_nominal(plant: Plant1DOF, name: str = "nominal") -> Plant1DOF:
    """Reject nominal models that model inversion (4.13)–(4.14) cannot use.

    The inversion cancels the poles of the nominal model, so they must be stable: ``B̃ > 0``
    (with ``C̃ = 0`` the pole at the origin is cancelled by the ``s`` of ``W − 1``; a double
    integrator would leave an unstable hidden mode).

    Raises
    ------
    ValueError
        If ``B̃ ≤ 0``.
    """
    if plant.B <= 0.0:
        raise ValueError(
            f"{name} model is not stable (B={plant.B!r}); model inversion (4.13) needs B > 0"
        )
    return plant


def check_eps(eps: float) -> float:
    """Validate the single tuning parameter ε > 0 of W(s) = (εs+1)² (4.15)."""
    return _check_positive("eps", eps)


def local_controller(J_n: float, B_n: float, C_n: float, eps: float) -> tuple[Poly, Poly]:
    """Local controller by model inversion and pole placement, (4.13)–(4.19).

    ``K(s) = 1/(W(s) − 1) · 1/G̃(s)`` with ``W = (εs+1)²``:
    (4.18) ``(J̃ s + B̃)/(ε² s + 2ε)`` for ``C̃ = 0`` and
    (4.19) ``(J̃ s² + B̃ s + C̃)/(s (ε² s + 2ε))`` otherwise.

    Returns
    -------
    num, den : ndarray
        Polynomials of K(s).
    """
    check_eps(eps)
    nominal = check_nominal(Plant1DOF(J_n, B_n, C_n))
    if nominal.C == 0.0:
        return np.array([nominal.J, nominal.B]), np.array([eps**2, 2.0 * eps])
    return np.array([nominal.J, nominal.B, nominal.C]), np.array([eps**2, 2.0 * eps, 0.0])


def freqresp_tf(num: Poly, den: Poly, s: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Evaluate a (low-order) rational function at complex points."""
    return np.polyval(num, s) / np.polyval(den, s)


def tustin(num: Poly, den: Poly, Ts: float) -> tuple[Poly, Poly]:
    """Tustin (bilinear) discretisation without prewarping (the thesis mentions none).

    Returns discrete ``(num_z, den_z)`` in powers of ``z^{-1}`` with ``den_z[0] = 1``.
    """
    _check_positive("Ts", Ts)
    numd, dend, _ = cont2discrete((np.asarray(num, float), np.asarray(den, float)), Ts,
                                  method="bilinear")
    numd = np.atleast_1d(np.squeeze(numd))
    return numd / dend[0], dend / dend[0]


def plant_state_space(plant: Plant1DOF) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Continuous state space ``ẋ = A x + b τ`` with ``x = (q, q̇)`` of the linear part."""
    A = np.array([[0.0, 1.0], [-plant.C / plant.J, -plant.B / plant.J]])
    b = np.array([0.0, 1.0 / plant.J])
    return A, b


def zoh_plant(plant: Plant1DOF, h: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact zero-order-hold discretisation ``x⁺ = Ad x + bd τ`` over ``h`` (matrix exponential)."""
    _check_positive("h", h)
    A, b = plant_state_space(plant)
    M = np.zeros((3, 3))
    M[:2, :2] = A
    M[:2, 2] = b
    E = expm(M * h)
    return E[:2, :2].copy(), E[:2, 2].copy()


def zoh_plant_tf(plant: Plant1DOF, Ts: float) -> tuple[Poly, Poly]:
    """ZOH-equivalent discrete transfer function of G (input τ, output q), powers of z^{-1}."""
    Ad, bd = zoh_plant(plant, Ts)
    c = np.array([1.0, 0.0])
    # G(z) = c (zI − Ad)^{-1} bd = (c adj(zI−Ad) bd)/det(zI−Ad), second order
    den = np.array([1.0, -np.trace(Ad), np.linalg.det(Ad)])
    # numerator: c adj(zI − Ad) bd = z (c bd) + c (adj(−Ad)) bd
    adj_neg = np.array([[-Ad[1, 1], Ad[0, 1]], [Ad[1, 0], -Ad[0, 0]]])
    num = np.array([0.0, c @ bd, c @ adj_neg @ bd])
    return num, den


def sampled_data_loop(
    plant_nominal: Plant1DOF, eps: float, Ts: float
) -> tuple[Poly, Poly]:
    """Sampled-data exact nominal slave loop ``K_z G̃_zoh/(1 + K_z G̃_zoh)`` (an option beside
    the Tustin image of ``1/(ε s + 1)²``).

    ``K_z`` is the Tustin image of (4.18)/(4.19), ``G̃_zoh`` the exact ZOH plant. Third/fourth
    order, formed as polynomials (low order, well conditioned).
    """
    kn, kd = tustin(*local_controller(plant_nominal.J, plant_nominal.B, plant_nominal.C, eps), Ts)
    gn, gd = zoh_plant_tf(plant_nominal, Ts)
    # powers of z^{-1}: convolve (np.polymul would trim the leading zero = the ZOH delay)
    num = np.convolve(kn, gn)
    den = np.convolve(kd, gd) + num
    return num / den[0], den / den[0]


def tustin_ss(num: Poly, den: Poly, Ts: float):
    """Tustin image of a low-order continuous transfer function as a discrete state space.

    Returns ``(A, B, C, D)`` with ``B``, ``C`` 1-D and ``D`` a float.
    """
    from scipy.signal import tf2ss

    A, B, C, D = tf2ss(np.asarray(num, float), np.asarray(den, float))
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, D), Ts, method="bilinear")
    return Ad, Bd[:, 0].copy(), Cd[0].copy(), float(Dd[0, 0])


def sampled_data_loop_ss(plant_nominal: Plant1DOF, eps: float, Ts: float):
    """State space of the sampled-data nominal loop ``K_z G̃_zoh/(1 + K_z G̃_zoh)``.

    Built from the same matrices the simulation uses (ZOH plant, Tustin controller), so with
    exact models the IMC mismatch ℰ vanishes to round-off (check 4). States ``(q, q̇, x_K)``.
    """
    Ak, Bk, Ck, Dk = tustin_ss(*local_controller(plant_nominal.J, plant_nominal.B,
                                                 plant_nominal.C, eps), Ts)
    Ad, bd = zoh_plant(plant_nominal, Ts)
    c = np.array([1.0, 0.0])
    nk = Ak.shape[0]
    A = np.zeros((2 + nk, 2 + nk))
    A[:2, :2] = Ad - np.outer(bd, c) * Dk
    A[:2, 2:] = np.outer(bd, Ck)
    A[2:, :2] = -np.outer(Bk, c)
    A[2:, 2:] = Ak
    B = np.concatenate([bd * Dk, Bk])
    C = np.concatenate([c, np.zeros(nk)])
    return A, B, C, 0.0


def coulomb_compensation(qdot: float, tau_c_hat: float, alpha: float) -> float:
    """Smooth Coulomb compensation ``τ̂_c tanh(α q̇)`` of (4.52)–(4.53)."""
    return tau_c_hat * np.tanh(alpha * qdot)


@dataclass(frozen=True)
class FrictionCompensation:
    """Compensation term φ̂(q, q̇) of Fig. 4.6: ``τ̂_c tanh(α q̇)`` (+ ĝ(q) ≡ 0), (4.52)–(4.53).

    The thesis values are α = 50, τ̂_c,m = 1, τ̂_c,s = 0.6 ((4.52)–(4.53)).
    """

    tau_c_hat: float = 0.0
    alpha: float = 50.0

    def __post_init__(self) -> None:
        _check_nonnegative("tau_c_hat", self.tau_c_hat)
        _check_positive("alpha", self.alpha)

    def __call__(self, qdot: float) -> float:
        return coulomb_compensation(qdot, self.tau_c_hat, self.alpha)
