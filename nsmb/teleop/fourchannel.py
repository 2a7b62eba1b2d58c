"""The common bilateral template (position form of the Lawrence / Hashtrudi-Zaad–Salcudean
four-channel scheme; the thesis describes the architectures of Sec. 4.2 only qualitatively).

``Z_m Q_m = F_h + U_m``, ``Z_s Q_s = U_s − F_e`` with ``Z_i = J_i s² + B_i s + C_i`` and

``U_m = −C_m Q_m + C_4 e^{−T2 s} Q_s − C_2 e^{−T2 s} F_e + C_6 F_h``,
``U_s = −C_s Q_s + C_1 e^{−T1 s} Q_m + C_3 e^{−T1 s} F_h − C_5 F_e``,

environment ``F_e = Z_e Q_s``. Architectures are coefficient sets (callables of ``s``):
position error (4.1)–(4.2), kinesthetic force feedback (P–F) and Lawrence's transparency-optimised
four-channel scheme. Frequency-domain only: the transparent coefficients contain ``Z_i`` (they
need accelerations), so the per-sample loops of this package realise PERR/IMPACT only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from nsmb.teleop.design import check_delay
from nsmb.teleop.models import Plant1DOF, freqresp_tf, local_controller

Cplx = NDArray[np.complex128]
TF = Callable[[Cplx], Cplx]


def _zero(s: Cplx) -> Cplx:
    return np.zeros_like(s)


@dataclass(frozen=True)
class Architecture:
    """Coefficients ``C_m, C_s, C_1 … C_6`` of the template (callables of ``s``)."""

    name: str
    C_m: TF = field(default=_zero)
    C_s: TF = field(default=_zero)
    C1: TF = field(default=_zero)
    C2: TF = field(default=_zero)
    C3: TF = field(default=_zero)
    C4: TF = field(default=_zero)
    C5: TF = field(default=_zero)
    C6: TF = field(default=_zero)


def _tf(num, den) -> TF:
    return lambda s: freqresp_tf(num, den, s)


def perr(master_nominal: Plant1DOF, slave_nominal: Plant1DOF, eps: float) -> Architecture:
    """Position error (4.1)–(4.2): ``C_m = C_4 = K_m``, ``C_1 = C_s = K_s`` ((4.18)/(4.19))."""
    Km = _tf(*local_controller(master_nominal.J, master_nominal.B, master_nominal.C, eps))
    Ks = _tf(*local_controller(slave_nominal.J, slave_nominal.B, slave_nominal.C, eps))
    return Architecture("P-P", C_m=Km, C4=Km, C1=Ks, C_s=Ks)


def kinesthetic(slave_nominal: Plant1DOF, eps: float, k_f: float) -> Architecture:
    """Kinesthetic force feedback (P–F): slave position loop ``C_1 = C_s = K_s``, ``C_2 = k_f``."""
    if not (np.isfinite(k_f) and k_f >= 0):
        raise ValueError(f"k_f must be a non-negative number, got {k_f!r}")
    Ks = _tf(*local_controller(slave_nominal.J, slave_nominal.B, slave_nominal.C, eps))
    return Architecture("P-F", C1=Ks, C_s=Ks, C2=lambda s: np.full_like(s, k_f))


def transparent(master: Plant1DOF, slave: Plant1DOF, C_m: TF, C_s: TF, C5: float = 0.0,
                C6: float = 0.0) -> Architecture:
    """Lawrence's transparency-optimised scheme with local force feedback (Hashtrudi-Zaad–
    Salcudean): ``C_1 = Z_s + C_s``, ``C_4 = Z_m + C_m``, ``C_2 = 1 + C_6``, ``C_3 = 1 + C_5``.

    Delay-free it is transparent (``Z_t = Z_e``) for every ``Z_e ≠ 0``; in free motion
    (``Z_e = 0``) the position channels cancel and the loop is singular."""
    return Architecture(
        "4-channel", C_m=C_m, C_s=C_s,
        C1=lambda s: 1.0 / slave.freqresp(s) + C_s(s),
        C4=lambda s: 1.0 / master.freqresp(s) + C_m(s),
        C2=lambda s: np.full_like(s, 1.0 + C6), C3=lambda s: np.full_like(s, 1.0 + C5),
        C5=lambda s: np.full_like(s, C5), C6=lambda s: np.full_like(s, C6))


def responses(s: Cplx, arch: Architecture, master: Plant1DOF, slave: Plant1DOF, Ze: TF,
              T1: float = 0.0, T2: float = 0.0) -> dict[str, Cplx]:
    """Solve the template with the operator as a force source ``F_h``.

    Returns
    -------
    dict
        ``"Qm/Fh"``, ``"Qs/Fh"``, ``"Fe/Fh"`` and the transmitted impedance ``"Z_t" = F_h/Q_m``
        (transparency: ``Z_t = Z_e`` and ``Q_s = Q_m``).
    """
    check_delay("T1", T1)
    check_delay("T2", T2)
    s = np.atleast_1d(np.asarray(s, complex))
    Zm, Zs, ze = 1.0 / master.freqresp(s), 1.0 / slave.freqresp(s), Ze(s)
    e1, e2 = np.exp(-T1 * s), np.exp(-T2 * s)
    c = {k: getattr(arch, k)(s) for k in ("C_m", "C_s", "C1", "C2", "C3", "C4", "C5", "C6")}
    # unknowns (Q_m, Q_s) with F_h = 1, F_e = Z_e Q_s
    a11 = Zm + c["C_m"]
    a12 = -(c["C4"] * e2 - c["C2"] * e2 * ze)
    b1 = 1.0 + c["C6"]
    a21 = -c["C1"] * e1
    a22 = Zs + c["C_s"] + (1.0 + c["C5"]) * ze
    b2 = c["C3"] * e1
    det = a11 * a22 - a12 * a21
    qm = (b1 * a22 - a12 * b2) / det
    qs = (a11 * b2 - a21 * b1) / det
    return {"Qm/Fh": qm, "Qs/Fh": qs, "Fe/Fh": ze * qs, "Z_t": 1.0 / qm}
