"""Robust-stability analysis of thesis Sec. 4.3.3, (4.39)–(4.47).

Additive uncertainty on the delayed slave loop, ``G^d_scl = T̃ e^{−2Ls} + l_a`` (4.39)–(4.40);
sufficient condition (4.41) ``|l_a(jω)| < β(ω)`` with β of (4.45). Equivalently ``β = 1/|Q_e|``
with ``Q_e = W (C − A0 (Γ + E))/(Γ C)`` the IMC gain from the model mismatch ℰ to the command V,
so the uncertainty loop is ``Λ(jω) = −Q_e l_a`` and (4.41) is the small-gain form of the Nyquist
criterion on it (:func:`nyquist_loop`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nsmb.teleop.design import check_delay, check_estimator_order
from nsmb.teleop.models import Plant1DOF, check_eps, check_nominal, freqresp_tf, local_controller
from nsmb.teleop.transfer import Gamma, W

Cplx = NDArray[np.complex128]


def default_grid(w_min: float = 1e-4, w_max: float = 1e3, per_decade: int = 2000) -> NDArray:
    """Log frequency grid (rad/s), ≥ 2000 points/decade to resolve the delay ripples."""
    if not (0 < w_min < w_max):
        raise ValueError(f"need 0 < w_min < w_max, got {w_min!r}, {w_max!r}")
    n = int(np.ceil(np.log10(w_max / w_min) * per_decade)) + 1
    return np.logspace(np.log10(w_min), np.log10(w_max), n)


def beta(omega: NDArray, eps: float, L: float, n: int, T0: float, A0) -> NDArray[np.float64]:
    """β(ω) of (4.45): ``|Γ/(εjω+1)²| · |C/(C − A0 (Γ + e^{−2Ljω}))|``."""
    check_eps(eps)
    check_delay("L", L)
    n, T0 = check_estimator_order(n, T0)
    s = 1j * np.asarray(omega, float)
    C = (T0 * s + 1.0) ** n
    G = Gamma(s, eps)
    return np.abs(G / W(s, eps)) * np.abs(C / (C - np.polyval(A0, s) * (G + np.exp(-2 * L * s))))


def q_e(omega: NDArray, eps: float, L: float, n: int, T0: float, A0) -> Cplx:
    """IMC gain ``Q_e = W (C − A0(Γ+E))/(Γ C)`` from ℰ to V; ``β = 1/|Q_e|`` (equivalent to
    (4.45))."""
    s = 1j * np.asarray(omega, float)
    C = (T0 * s + 1.0) ** n
    G = Gamma(s, eps)
    return W(s, eps) * (C - np.polyval(A0, s) * (G + np.exp(-2 * L * s))) / (G * C)


def additive_uncertainty(
    omega: NDArray, plant: Plant1DOF, nominal: Plant1DOF, eps: float, Td: float, L: float
) -> Cplx:
    """``l_a(jω) = K_s G_s/(1 + K_s G_s) e^{−2T_d jω} − e^{−2Ljω}/(εjω+1)²`` (4.39)–(4.40).

    ``K_s`` is designed on ``nominal`` (4.14); ``plant`` is the "real" slave of the case.
    """
    check_eps(eps)
    check_nominal(nominal)
    check_delay("Td", Td)
    check_delay("L", L)
    s = 1j * np.asarray(omega, float)
    K = freqresp_tf(*local_controller(nominal.J, nominal.B, nominal.C, eps), s)
    KG = K * plant.freqresp(s)
    return KG / (1.0 + KG) * np.exp(-2 * Td * s) - np.exp(-2 * L * s) / W(s, eps)


@dataclass(frozen=True)
class Margin:
    """Result of :func:`robustness_margin`.

    Attributes
    ----------
    ratio : float
        ``min_ω β(ω)/|l_a(jω)|``; > 1 means the sufficient condition (4.41) holds on the grid.
    omega : float
        Arg-min (rad/s).
    holds : bool
        ``ratio > 1``.
    """

    ratio: float
    omega: float
    holds: bool


def robustness_margin(
    omega: NDArray,
    plant: Plant1DOF,
    nominal: Plant1DOF,
    eps: float,
    Td: float,
    L: float,
    n: int,
    T0: float,
    A0,
) -> Margin:
    """``min_ω β/|l_a|`` and its arg-min on the grid ``omega``."""
    b = beta(omega, eps, L, n, T0, A0)
    la = np.abs(additive_uncertainty(omega, plant, nominal, eps, Td, L))
    with np.errstate(divide="ignore"):
        r = np.where(la > 0, b / la, np.inf)
    i = int(np.argmin(r))
    return Margin(float(r[i]), float(np.asarray(omega)[i]), bool(r[i] > 1.0))


def nyquist_loop(
    omega: NDArray,
    plant: Plant1DOF,
    nominal: Plant1DOF,
    eps: float,
    Td: float,
    L: float,
    n: int,
    T0: float,
    A0,
) -> Cplx:
    """Uncertainty loop ``Λ(jω) = −Q_e(jω) l_a(jω)`` whose Nyquist plot decides stability.

    The mismatch obeys ``ℰ = l_a V`` and the master side gives ``V = (W/Γ) Q_ref + Q_e ℰ``, so
    the loop is positive feedback through ``Q_e l_a``; written in the negative-feedback
    convention the characteristic function is ``1 + Λ``. With ``Q_e`` and ``l_a`` stable
    (nominal design and actual slave loop stable) the closed loop is stable iff Λ does not
    encircle −1; (4.41) is the sufficient small-gain form ``|Λ| < 1``.
    """
    return -q_e(omega, eps, L, n, T0, A0) * additive_uncertainty(omega, plant, nominal, eps, Td, L)


def encirclements(loop_pos: Cplx) -> int:
    """Net clockwise encirclements of −1 by ``Λ(jω)`` for ω from −∞ to ∞.

    ``loop_pos`` must be sampled on a dense positive-frequency grid from ω ≈ 0 to a frequency
    where ``|Λ|`` is small; the negative half is the complex conjugate.
    """
    curve = np.concatenate([np.conj(loop_pos[::-1]), loop_pos]) + 1.0
    ang = np.unwrap(np.angle(curve))
    return int(-np.round((ang[-1] - ang[0]) / (2 * np.pi)))


def robustness_figure(omega, la, betas: dict, title: str = ""):
    """Thesis-style Figs. 4.10/4.11/4.14/4.15: |l_a| and β curves versus ω (log–log)."""
    from nsmb.teleop.plots import new_figure

    fig = new_figure(1, 1, (6.4, 4.2))
    ax = fig.axes[0]
    ax.loglog(omega, np.abs(la), "k-", lw=1.0, label=r"$|l_a(j\omega)|$")
    for style, (label, b) in zip(["--", "-.", ":", "-"], betas.items(), strict=False):
        ax.loglog(omega, b, style, lw=1.2, label=label)
    ax.set_xlabel(r"$\omega$ [rad/s]")
    ax.set_ylabel("magnitude")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig


def nyquist_figure(loop, title: str = ""):
    """Nyquist plot of Λ(jω) with the unit circle of the small-gain condition."""
    from nsmb.teleop.plots import new_figure

    fig = new_figure(1, 1, (5.0, 5.0))
    ax = fig.axes[0]
    ax.plot(loop.real, loop.imag, "b-", lw=1.0, label=r"$\Lambda(j\omega)$, $\omega>0$")
    ax.plot(loop.real, -loop.imag, "b:", lw=0.8, label=r"$\omega<0$")
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(th), np.sin(th), "k--", lw=0.8, label="|Λ| = 1")
    ax.plot([-1], [0], "rx", ms=8)
    ax.set_aspect("equal")
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    return fig
