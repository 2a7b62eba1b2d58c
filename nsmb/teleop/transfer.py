"""Closed-loop transfer functions of IMPACT, thesis (4.21)–(4.24), (4.44).

Two independent routes:

* closed forms written from the thesis (:func:`N_closed`, :func:`qs_over_d_closed`,
  :func:`controller_map_closed`, :func:`qm_over_qref_closed`);
* :func:`structure_response`, which solves the linear signal equations of the block diagram
  reconstructed from the thesis's equations (Fig. 4.7 is not in the text) at each complex frequency
  with exact delays ``e^{-sT}``.

The tests compare them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nsmb.teleop.design import check_delay, check_estimator_order, estimator_freqresp
from nsmb.teleop.models import Plant1DOF, check_eps, check_nominal, freqresp_tf, local_controller

Cplx = NDArray[np.complex128]

MODES = ("impact", "smith", "plain")


def W(s: Cplx, eps: float) -> Cplx:
    """``W(s) = (εs+1)²`` (4.15)."""
    return (eps * s + 1.0) ** 2


def T_tilde(s: Cplx, eps: float) -> Cplx:
    """Nominal local loop ``T̃ = 1/(εs+1)²`` (4.20)."""
    return 1.0 / W(s, eps)


def Gamma(s: Cplx, eps: float) -> Cplx:
    """``Γ = W² + W − 1 = ε⁴s⁴ + 4ε³s³ + 7ε²s² + 6εs + 1`` (4.23)."""
    w = W(s, eps)
    return w * w + w - 1.0


def gamma_coefficients(eps: float) -> NDArray[np.float64]:
    """Coefficients ``[ε⁴, 4ε³, 7ε², 6ε, 1]`` of Γ (4.23)."""
    return np.array([eps**4, 4 * eps**3, 7 * eps**2, 6 * eps, 1.0])


def N_closed(s: Cplx, eps: float) -> Cplx:
    """``N = Q_s/Q_ref^d = 1/Γ`` (4.21)/(4.23)."""
    return 1.0 / Gamma(s, eps)


def qm_over_qref_closed(s: Cplx, eps: float) -> Cplx:
    """``Q_m/Q_ref = W/Γ`` (derived from the same signal flow; not printed in the thesis)."""
    return W(s, eps) / Gamma(s, eps)


def qs_over_d_closed(s: Cplx, eps: float, L: float, A0, n: int, T0: float) -> Cplx:
    """(4.22)/(4.24): ``(1 + N E)·εs(εs+2)/(εs+1)²·(1 − F T̃ E)``, ``E = e^{−2Ls}``."""
    E = np.exp(-2.0 * L * s)
    F = estimator_freqresp(s, eps, A0, n, T0)
    return (1.0 + N_closed(s, eps) * E) * eps * s * (eps * s + 2.0) / W(s, eps) * (
        1.0 - F * T_tilde(s, eps) * E
    )


def controller_map_closed(
    s: Cplx, eps: float, L: float, A0, n: int, T0: float
) -> tuple[Cplx, Cplx]:
    """(4.44): ``U = G_ff Q_ref − G_fb Q_s e^{−Ls}``; returns ``(G_ff, G_fb)``."""
    E = np.exp(-2.0 * L * s)
    C = (T0 * s + 1.0) ** n
    A0s = np.polyval(A0, s)
    G = Gamma(s, eps)
    X = W(s, eps) * C / (C - A0s * E)
    G_ff = X / (G + E)
    G_fb = -X * (C - A0s * (G + E)) / (C * (G + E))
    return G_ff, G_fb


@dataclass(frozen=True)
class LoopSpec:
    """Everything the frequency-domain solver needs.

    Attributes
    ----------
    master, slave : Plant1DOF
        The "real" devices G_m, G_s.
    master_nominal, slave_nominal : Plant1DOF
        Nominal models used by the local controllers (4.13)–(4.14).
    eps : float
        ε of W.
    T1, T2 : float
        Forward (master→slave) and backward delays (s).
    L : float
        Nominal one-way delay; the master-side model uses the round trip 2L.
    A0, n, T0 :
        Estimator (4.28)–(4.30).
    mode : {"impact", "smith", "plain"}
    """

    master: Plant1DOF
    slave: Plant1DOF
    master_nominal: Plant1DOF
    slave_nominal: Plant1DOF
    eps: float
    T1: float
    T2: float
    L: float
    A0: tuple = (1.0,)
    n: int = 3
    T0: float = 2.0
    mode: str = "impact"

    def __post_init__(self) -> None:
        check_eps(self.eps)
        check_nominal(self.master_nominal, "master_nominal")
        check_nominal(self.slave_nominal, "slave_nominal")
        for name in ("T1", "T2", "L"):
            check_delay(name, getattr(self, name))
        check_estimator_order(self.n, self.T0)
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")


# unknown ordering of the linear signal equations
_IDX = {k: i for i, k in enumerate(["Qm", "Qs", "V", "Y", "Qsp", "Eps", "Dhat", "Um", "Us"])}


def structure_response(s: Cplx, spec: LoopSpec) -> dict[str, Cplx]:
    """Solve the §5.2 signal equations at each ``s`` with exact delays.

    Returns
    -------
    dict
        Transfer functions ``"<signal>/Qref"`` and ``"<signal>/D"`` for every signal of the
        block diagram (``Qm, Qs, V, Y, Qsp, Eps, Dhat, Um, Us``), plus the master-side controller
        map ``"G_ff"``, ``"G_fb"`` of (4.43) (``V = G_ff Q_ref − G_fb Y``, master loop closed).
    """
    s = np.atleast_1d(np.asarray(s, complex))
    eps = spec.eps
    Km = freqresp_tf(*local_controller(spec.master_nominal.J, spec.master_nominal.B,
                                       spec.master_nominal.C, eps), s)
    Ks = freqresp_tf(*local_controller(spec.slave_nominal.J, spec.slave_nominal.B,
                                       spec.slave_nominal.C, eps), s)
    Gm = spec.master.freqresp(s)
    Gs = spec.slave.freqresp(s)
    Tt = T_tilde(s, eps)
    E = np.exp(-2.0 * spec.L * s)
    e1 = np.exp(-spec.T1 * s)
    e2 = np.exp(-spec.T2 * s)
    if spec.mode == "impact":
        F = estimator_freqresp(s, eps, np.asarray(spec.A0, float), spec.n, spec.T0)
    else:
        F = np.zeros_like(s)
    smith = spec.mode != "plain"
    n_u = len(_IDX)
    out: dict[str, Cplx] = {}
    names = list(_IDX)
    res_full = np.zeros((len(s), n_u, 2), complex)
    res_master = np.zeros((len(s), 2), complex)
    for k in range(len(s)):
        A = np.zeros((n_u, n_u), complex)
        b = np.zeros((n_u, 2), complex)  # columns: Qref, D
        r = iter(range(n_u))
        i = next(r)  # Qm = Gm Um
        A[i, _IDX["Qm"]] = 1.0
        A[i, _IDX["Um"]] = -Gm[k]
        i = next(r)  # Um = Km (Qref + Qsp - 2 Qm)
        A[i, _IDX["Um"]] = 1.0
        A[i, _IDX["Qsp"]] = -Km[k]
        A[i, _IDX["Qm"]] = 2.0 * Km[k]
        b[i, 0] = Km[k]
        i = next(r)  # Qsp = Tt Qm + Y - Tt E Qm   (plain: Qsp = Y)
        A[i, _IDX["Qsp"]] = 1.0
        A[i, _IDX["Y"]] = -1.0
        if smith:
            A[i, _IDX["Qm"]] = -(Tt[k] - Tt[k] * E[k])
        i = next(r)  # Eps = Y - Tt E V
        A[i, _IDX["Eps"]] = 1.0
        A[i, _IDX["Y"]] = -1.0
        A[i, _IDX["V"]] = Tt[k] * E[k]
        i = next(r)  # Dhat = F Eps
        A[i, _IDX["Dhat"]] = 1.0
        A[i, _IDX["Eps"]] = -F[k]
        i = next(r)  # V = Qm - Dhat
        A[i, _IDX["V"]] = 1.0
        A[i, _IDX["Qm"]] = -1.0
        A[i, _IDX["Dhat"]] = 1.0
        i = next(r)  # Us = Ks (e1 V - Qs)
        A[i, _IDX["Us"]] = 1.0
        A[i, _IDX["V"]] = -Ks[k] * e1[k]
        A[i, _IDX["Qs"]] = Ks[k]
        i = next(r)  # Qs = Gs Us + D
        A[i, _IDX["Qs"]] = 1.0
        A[i, _IDX["Us"]] = -Gs[k]
        b[i, 1] = 1.0
        i = next(r)  # Y = e2 Qs
        A[i, _IDX["Y"]] = 1.0
        A[i, _IDX["Qs"]] = -e2[k]
        res_full[k] = np.linalg.solve(A, b)
        # master side alone: replace the last equation by Y as an input (column 1 = Y)
        Am = A.copy()
        bm = np.zeros((n_u, 2), complex)
        bm[:, 0] = b[:, 0]
        Am[i, :] = 0.0
        Am[i, _IDX["Y"]] = 1.0
        bm[i, 1] = 1.0
        # decouple the slave equations from Y: they do not feed the master side
        res = np.linalg.solve(Am, bm)
        res_master[k] = res[_IDX["V"]]
    for nm in names:
        out[f"{nm}/Qref"] = res_full[:, _IDX[nm], 0]
        out[f"{nm}/D"] = res_full[:, _IDX[nm], 1]
    out["G_ff"] = res_master[:, 0]
    out["G_fb"] = -res_master[:, 1]
    return out
