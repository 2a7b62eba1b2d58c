"""1-D sign test of the internal-force impedance (the literal (3.61) diverges,
the corrected sign converges).

Two point-mass "robots" rigidly hold a rigid object between them (x_1 = x_o − d, x_2 = x_o + d)
and squeeze it. Each robot runs the 1-D cascade of §3.3: inverse dynamics τ_i = h_s,i + m_i u_i
with u_i = ẍ_ir + K_v(ẋ_ir − ẋ_i) + K_p(x_ir − x_i) (3.42), (3.49), and the internal-force impedance
D_i Δẍ̃_i + B_i Δẋ̃_i + S_i Δx̃_i = Δh_Ii, Δx̃_i = x_id − x_ir (3.61), with D_i = m_i (3.133),
S_i = S_0 m_i, B_i = 2 B_0 √S_0 m_i (3.134)–(3.135). The closed chain is solved exactly
(rigid grasp: one common acceleration); wrist sensors follow τ_f ḣ_s = h − h_s.

``sign="normative"`` uses Δh_Ii = h_Ii − h_Iid (h applied to the object); ``sign="thesis"`` the
literal (3.61), Δh_Ii = h_Iid − h_Ii, which is positive feedback.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SqueezeResult:
    t: Array
    h_I1: Array  # internal force on the object from robot 1 (N, + = towards the object)
    imp_err: Array  # Δx̃_1, Δx̃_2 (m), shape (n, 2)
    x_o: Array
    diverged: bool


def simulate_squeeze_1d(
    sign: str = "normative",
    *,
    f_d: float = 5.0,
    m_r: float = 1.0,
    m_o: float = 0.1,
    Kp: float = 2500.0,
    Kv: float = 100.0,
    S0: float = 100.0,
    B0: float = 1.0,
    tau_f: float = 1e-3,
    h: float = 1e-4,
    t_final: float = 2.0,
    blowup: float = 1e3,
) -> SqueezeResult:
    """Simulate the 1-D squeeze from rest with zero initial force; stop if |h_I| > ``blowup``."""
    if sign not in ("normative", "thesis"):
        raise ValueError(f"sign must be 'normative' or 'thesis', got {sign!r}")
    for name, v in (
        ("m_r", m_r),
        ("m_o", m_o),
        ("Kp", Kp),
        ("Kv", Kv),
        ("S0", S0),
        ("B0", B0),
        ("tau_f", tau_f),
        ("h", h),
    ):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be > 0, got {v}")
    s = 1.0 if sign == "normative" else -1.0
    D, S, B = m_r, S0 * m_r, 2.0 * B0 * np.sqrt(S0) * m_r
    n = int(round(t_final / h))
    x_o, v_o = 0.0, 0.0
    d = 0.1
    x_od = 0.0
    # references (x_ir), their rates; impedance error Δx̃ = x_id − x_ir
    xr = np.array([-d, d])
    vr = np.zeros(2)
    h_s = np.zeros(2)
    h_Id = np.array([f_d, -f_d])
    ts, hI, ee, xo = np.empty(n), np.empty(n), np.empty((n, 2)), np.empty(n)
    diverged = False
    k_used = n
    for k in range(n):
        t = k * h
        x = np.array([x_o - d, x_o + d])
        v = np.array([v_o, v_o])
        x_id = np.array([x_od - d, x_od + d])
        mean = 0.5 * (h_s[0] + h_s[1])
        h_I = h_s - mean
        dh = s * (h_I - h_Id)
        e, ed = x_id - xr, -vr
        edd = (dh - B * ed - S * e) / D
        ar = -edd  # ẍ_id = 0
        u = ar + Kv * (vr - v) + Kp * (xr - x)
        tau = h_s + m_r * u
        a = (tau[0] + tau[1]) / (2 * m_r + m_o)
        h_act = tau - m_r * a
        ts[k], hI[k], ee[k], xo[k] = t, 0.5 * (h_act[0] - h_act[1]), e, x_o
        if not np.isfinite(hI[k]) or abs(hI[k]) > blowup:
            diverged, k_used = True, k + 1
            break
        h_s = h_s + min(h / tau_f, 1.0) * (h_act - h_s)
        v_o += h * a
        x_o += h * v_o
        vr = vr + h * ar
        xr = xr + h * vr
    return SqueezeResult(ts[:k_used], hI[:k_used], ee[:k_used], xo[:k_used], diverged)
