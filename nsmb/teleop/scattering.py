"""Wave-variable (scattering) baseline for the comparison of Sec. 4.5.2 (the standard
Niemeyer–Slotine form: the structure of the thesis's ref. [97] is not in the text).

The filtered wave-variable scheme of Miyoshi et al. [97] is not written out in the thesis; this is
the standard Niemeyer–Slotine form with the Table 4.2 values, ``G_cm = G_cs = 1`` (the roles of
ϖ and a are unknown and not used):

* devices as velocity responses ``q̇_m = k_m/(s+b_m) (f_h − f_m)``, ``q̇_s = k_s/(s+b_s) f_s``;
* operator ``f_h = K_h (q_ref − q_m) + D_h (q̇_ref − q̇_m)``;
* master ``f_m = b q̇_m − √(2b) v_m``, sends ``u_m = √(2b) q̇_m − v_m``;
* slave receives ``u_s = W_s{u_m(t − T1)}``, ``q̇_sd = (√(2b) u_s − f_s)/b``,
  ``f_s = k_p (q_sd − q_s) + k_d (q̇_sd − q̇_s)``, sends ``v_s = u_s − √(2/b) f_s``;
* master receives ``v_m = W_m{v_s(t − T2)}``.

The waves are sampled every ``Ts`` and held; each side's continuous dynamics (device, operator
and, on the slave, the stiff local PD with ``k_d k_s ≈ 2·10³ s⁻¹`` that a 1 ms sampled PD could
not hold) are integrated exactly over the sample (ZOH of the wave inputs).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.linalg import expm

from nsmb.teleop.channel import DelayModel, as_delay_model, receive_schedule
from nsmb.teleop.design import check_delay
from nsmb.teleop.filters import sos_from_tf_discrete, sos_step
from nsmb.teleop.models import tustin
from nsmb.teleop.simulate import TeleopResult, loop_status, timed_loop


@dataclass(frozen=True)
class ScatteringConfig:
    """Table 4.2 scattering column.

    Attributes
    ----------
    k_m, b_m, k_s, b_s : float
        Device velocity responses k/(s + b) (from (4.54)/(4.55)).
    K_h, D_h : float
        Operator impedance.
    k_p, k_d : float
        Slave local PD on the wave-derived desired motion.
    b : float
        Wave impedance (scattering parameter).
    ws_tau : float
        Slave wave filter ``W_s = 1/(ws_tau s + 1)²`` (``W_m = 1``).
    T1, T2 : float or DelayModel
        Channel delays.
    Ts : float
        Sample time.
    """

    k_m: float = 0.0641
    b_m: float = 1.005
    k_s: float = 0.1013
    b_s: float = 0.2325
    K_h: float = 600.0
    D_h: float = 90.0
    k_p: float = 250000.0
    k_d: float = 20000.0
    b: float = 20.0
    ws_tau: float = 0.02
    T1: float | DelayModel = 0.2
    T2: float | DelayModel = 0.2
    Ts: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("k_m", "k_s", "K_h", "b", "Ts"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be positive, got {v!r}")
        for name in ("b_m", "b_s", "D_h", "k_p", "k_d", "ws_tau"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be >= 0, got {v!r}")
        for name in ("T1", "T2"):
            m = as_delay_model(getattr(self, name))
            check_delay(name, m.T)


def _zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = expm(M * h)
    return E[:n, :n].copy(), E[:n, n:].copy()


def _matrices(c: ScatteringConfig):
    rb = np.sqrt(2.0 * c.b)
    # master: x = (q_m, v_m); inputs (q_ref, qd_ref, v_wave)
    Am = np.array([[0.0, 1.0],
                   [-c.k_m * c.K_h, -c.b_m - c.k_m * (c.D_h + c.b)]])
    Bm = np.array([[0.0, 0.0, 0.0],
                   [c.k_m * c.K_h, c.k_m * c.D_h, c.k_m * rb]])
    # slave: x = (q_s, v_s, q_sd); input u_s.  q̇_sd = (rb u − k_p(q_sd − q_s) + k_d v_s)/(b + k_d)
    g = 1.0 / (c.b + c.k_d)
    dqsd = np.array([c.k_p * g, c.k_d * g, -c.k_p * g])  # coefficients on (q_s, v_s, q_sd)
    dqsd_u = rb * g
    # f_s = k_p (q_sd − q_s) + k_d (q̇_sd − v_s)
    fs = np.array([-c.k_p, -c.k_d, c.k_p]) + c.k_d * dqsd
    fs_u = c.k_d * dqsd_u
    As = np.array([[0.0, 1.0, 0.0],
                   [c.k_s * fs[0], -c.b_s + c.k_s * fs[1], c.k_s * fs[2]],
                   dqsd])
    Bs = np.array([[0.0], [c.k_s * fs_u], [dqsd_u]])
    Adm, Bdm = _zoh(Am, Bm, c.Ts)
    Ads, Bds = _zoh(As, Bs, c.Ts)
    return Adm, Bdm, Ads, Bds[:, 0].copy(), fs, fs_u, rb


@njit(cache=True)
def _loop(qref, qref_d, recv_s, recv_m, Adm, Bdm, Ads, Bds, fs, fs_u, rb, b, Ws, Km_h, Dm_h,
          qm, vm, qs, vs, um_hist, vs_hist, f_m, f_s):
    n = qref.shape[0]
    zW = np.zeros((Ws.shape[0], 2))
    xm = np.zeros(2)
    xs = np.zeros(3)
    for k in range(n):
        qm[k], vm[k] = xm[0], xm[1]
        qs[k], vs[k] = xs[0], xs[1]
        vw = vs_hist[recv_m[k]] if recv_m[k] >= 0 else 0.0  # W_m = 1
        um_hist[k] = rb * xm[1] - vw
        f_m[k] = b * xm[1] - rb * vw
        u_raw = um_hist[recv_s[k]] if recv_s[k] >= 0 else 0.0
        us = sos_step(Ws, zW, u_raw)
        f_s[k] = fs[0] * xs[0] + fs[1] * xs[1] + fs[2] * xs[2] + fs_u * us
        vs_hist[k] = us - np.sqrt(2.0 / b) * f_s[k]
        # advance both sides over the sample with held inputs
        m0 = Adm[0, 0] * xm[0] + Adm[0, 1] * xm[1]
        m1 = Adm[1, 0] * xm[0] + Adm[1, 1] * xm[1]
        m0 += Bdm[0, 0] * qref[k] + Bdm[0, 1] * qref_d[k] + Bdm[0, 2] * vw
        m1 += Bdm[1, 0] * qref[k] + Bdm[1, 1] * qref_d[k] + Bdm[1, 2] * vw
        xm[0], xm[1] = m0, m1
        s0 = Ads[0, 0] * xs[0] + Ads[0, 1] * xs[1] + Ads[0, 2] * xs[2] + Bds[0] * us
        s1 = Ads[1, 0] * xs[0] + Ads[1, 1] * xs[1] + Ads[1, 2] * xs[2] + Bds[1] * us
        s2 = Ads[2, 0] * xs[0] + Ads[2, 1] * xs[1] + Ads[2, 2] * xs[2] + Bds[2] * us
        xs[0], xs[1], xs[2] = s0, s1, s2
        if not (np.isfinite(f_m[k]) and np.isfinite(f_s[k]) and np.isfinite(xm[0])
                and np.isfinite(xs[0])):
            return k
    return n


def simulate_scattering(
    cfg: ScatteringConfig, qref: np.ndarray, qref_d: np.ndarray, *, offset: float = 0.0
) -> TeleopResult:
    """Run the wave-variable baseline on a sampled reference (deviation coordinates + offset).

    ``tau_m``/``tau_s`` of the result hold the wave-side forces ``f_m``/``f_s``.
    """
    qref = np.ascontiguousarray(qref, float)
    qref_d = np.ascontiguousarray(qref_d, float)
    if qref.shape != qref_d.shape or qref.ndim != 1 or len(qref) < 2:
        raise ValueError("qref and qref_d must be 1-D arrays of the same length >= 2")
    n = len(qref)
    m1, m2 = as_delay_model(cfg.T1), as_delay_model(cfg.T2)
    recv_s = receive_schedule(*m1.per_packet(n, cfg.Ts))
    recv_m = receive_schedule(*m2.per_packet(n, cfg.Ts))
    # the master evaluates before the slave in a sample: a zero backward delay would be an
    # algebraic loop through the waves, so the backward path has at least one sample
    recv_m = np.minimum(recv_m, np.arange(n) - 1)
    Adm, Bdm, Ads, Bds, fs, fs_u, rb = _matrices(cfg)
    if cfg.ws_tau > 0:
        Ws = sos_from_tf_discrete(*tustin(np.array([1.0]),
                                          np.array([cfg.ws_tau**2, 2 * cfg.ws_tau, 1.0]), cfg.Ts))
    else:
        Ws = np.array([[1.0, 0, 0, 1.0, 0, 0]])
    arrs = {k: np.zeros(n) for k in ("qm", "vm", "qs", "vs", "um", "vsw", "fm", "fs")}
    qr = qref - offset

    def loop(k: int) -> int:  # the first k samples; the outputs in the order of ``arrs``
        return _loop(qr[:k], qref_d[:k], recv_s[:k], recv_m[:k], Adm, Bdm, Ads, Bds, fs, fs_u,
                     rb, cfg.b, Ws, cfg.K_h, cfg.D_h, *(a[:k] for a in arrs.values()))

    stop, compile_s, wall = timed_loop(loop, n)
    status = loop_status(stop, n, cfg.Ts, arrs.values())
    dT1 = int(round(m1.nominal / cfg.Ts))
    qdel = np.concatenate([np.full(min(dT1, n), qref[0]), qref[: n - dT1]]) if dT1 else qref.copy()
    z = np.zeros(n)
    return TeleopResult(
        t=np.arange(n) * cfg.Ts, qref=qref.copy(), qref_delayed=qdel, qm=arrs["qm"] + offset,
        qs=arrs["qs"] + offset, qs_plant=arrs["qs"] + offset, vm=arrs["vm"], vs=arrs["vs"],
        v=arrs["um"], dhat=z, mismatch=z.copy(), tau_m=arrs["fm"], tau_s=arrs["fs"], d=z.copy(),
        config=cfg, wall_s=wall, status=status, compile_s=compile_s,
    )
