"""The compiled per-sample teleoperation loop (IMPACT, Smith-only, plain PERR).

One sample ``t_k = k Ts``:

1. master reads ``q_m[k]``, ``q_ref[k]`` and the newest received slave position ``y[k]``;
2. Smith: ``w = T̃_z{q_m}``, ``q_sp = w + y − w[k − d_L]`` (plain PERR: ``q_sp = y``);
3. estimator: ``ℰ = y − m[k − d_L]``, ``d̂ = F_z{ℰ}``, ``v = q_m − d̂``, ``m = T̃_z{v}``;
4. ``u_m = K_{m,z}{q_ref + q_sp − 2 q_m}`` (+ feedforward), ``τ_m = φ̂_m + u_m`` (ZOH); send ``v``;
5. slave reads ``q_s[k] = q_{s,plant}[k] + d[k]`` and the newest received ``r``;
   ``u_s = K_{s,z}{r − q_s}``, ``τ_s = φ̂_s + u_s`` (ZOH); send ``q_s``.

Plants: exact ZOH of the linear part (4.9)–(4.10); with Coulomb friction (4.5)–(4.6) the sample
is split into ``substeps`` exact-ZOH substeps with the friction force held per substep
(regularised ``τ_c tanh(q̇/v_reg)``). Everything runs in deviation coordinates from rest.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit
from numpy.typing import NDArray

from nsmb.teleop.channel import DelayModel, as_delay_model, delay_samples, receive_schedule
from nsmb.teleop.design import check_causality, check_estimator_order, estimator_filter
from nsmb.teleop.filters import estimate_step, sos_from_tf_discrete, sos_step, ss_step
from nsmb.teleop.models import (
    FrictionCompensation,
    Plant1DOF,
    check_eps,
    check_nominal,
    local_controller,
    sampled_data_loop_ss,
    tustin,
    tustin_ss,
    zoh_plant,
)
from nsmb.teleop.transfer import MODES

Array = NDArray[np.float64]


@dataclass(frozen=True)
class TeleopConfig:
    """One position-error teleoperation set-up with optional IMPACT (thesis Sec. 4.2–4.3).

    Attributes
    ----------
    master, slave : Plant1DOF
        "Real" devices (``tau_c`` = their true Coulomb friction).
    master_nominal, slave_nominal : Plant1DOF
        Nominal models of the local controllers (4.16)–(4.17) and of the IMPACT blocks.
    eps : float
        ε of W = (εs+1)² (4.15).
    Ts : float
        Controller sample time (s).
    T1, T2 : float or DelayModel
        Forward (master→slave) and backward delays.
    L : float or None
        Nominal one-way delay; the master-side models use the round trip ``d_L = round(2L/Ts)``.
        ``None`` → mean of T1 and T2.
    mode : {"impact", "smith", "plain"}
    A0, n, T0 :
        Estimator ``F = (εs+1)² A0/(T0 s+1)^n`` (4.28)–(4.30).
    model : {"tustin", "exact"}
        Discrete nominal loop ``T̃_z``: Tustin of 1/(εs+1)² (default, literal (4.20)) or the
        sampled-data exact loop ``K_{s,z} G̃_{s,zoh}/(1+K_{s,z} G̃_{s,zoh})`` (an option; the
        default is
        the Tustin image of ``1/(ε s + 1)²``, literal (4.20)).
    comp_m, comp_s : FrictionCompensation
        Coulomb compensation (4.52)–(4.53); zero by default.
    feedforward : bool
        Master feedforward ``J̃_m q̈_ref + B̃_m q̇_ref`` (the thesis mentions feedforward without
        values; off
        by default).
    substeps : int
        Plant substeps per sample when a device has Coulomb friction.
    v_reg : float
        Velocity scale of the regularised true Coulomb friction (m/s or rad/s).
    dhat_max : float
        Saturation ``|d̂| ≤ d̂_max`` of the estimate (against force wind-up in contact; ``inf`` =
        off).
    """

    master: Plant1DOF
    slave: Plant1DOF
    master_nominal: Plant1DOF
    slave_nominal: Plant1DOF
    eps: float
    Ts: float = 1e-3
    T1: float | DelayModel = 0.0
    T2: float | DelayModel = 0.0
    L: float | None = None
    mode: str = "impact"
    A0: tuple = (1.0,)
    n: int = 3
    T0: float = 2.0
    model: str = "tustin"
    comp_m: FrictionCompensation = field(default_factory=FrictionCompensation)
    comp_s: FrictionCompensation = field(default_factory=FrictionCompensation)
    feedforward: bool = False
    substeps: int = 10
    v_reg: float = 1e-4
    dhat_max: float = np.inf

    def __post_init__(self) -> None:
        check_eps(self.eps)
        check_nominal(self.master_nominal, "master_nominal")
        check_nominal(self.slave_nominal, "slave_nominal")
        if not (np.isfinite(self.Ts) and self.Ts > 0):
            raise ValueError(f"Ts must be positive, got {self.Ts!r}")
        as_delay_model(self.T1)
        as_delay_model(self.T2)
        if self.L is not None and (not np.isfinite(self.L) or self.L < 0):
            raise ValueError(f"L must be a finite non-negative delay in seconds, got {self.L!r}")
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        check_estimator_order(self.n, self.T0)
        check_causality(np.asarray(self.A0, float), self.n)
        if self.model not in ("tustin", "exact"):
            raise ValueError(f"model must be 'tustin' or 'exact', got {self.model!r}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {self.substeps!r}")
        if not (self.v_reg > 0):
            raise ValueError(f"v_reg must be positive, got {self.v_reg!r}")
        if not (self.dhat_max > 0):
            raise ValueError(f"dhat_max must be positive, got {self.dhat_max!r}")

    @property
    def L_nominal(self) -> float:
        """The nominal one-way delay used by the master-side models."""
        if self.L is not None:
            return float(self.L)
        return 0.5 * (as_delay_model(self.T1).nominal + as_delay_model(self.T2).nominal)

    @property
    def d_L(self) -> int:
        """Round-trip model delay in samples ``round(2L/Ts)`` (≥ 1 keeps the loop causal)."""
        return max(1, delay_samples(2.0 * self.L_nominal, self.Ts, "2L"))

    def with_(self, **kw) -> TeleopConfig:
        """A modified copy."""
        return replace(self, **kw)


@dataclass(frozen=True)
class Realization:
    """Discrete operators of a :class:`TeleopConfig` (all SOS / ZOH matrices)."""

    Km: Array
    Ks: Array
    TA: Array
    TB: Array
    TC: Array
    TD: float
    F: Array
    Adm: Array
    bdm: Array
    Ads: Array
    bds: Array
    n_sub_m: int
    n_sub_s: int


def realize(cfg: TeleopConfig) -> Realization:
    """Discretise controllers (Tustin), ``T̃_z``, ``F_z`` (SOS) and the plants (exact ZOH)."""
    Ts, eps = cfg.Ts, cfg.eps
    mn, sn = cfg.master_nominal, cfg.slave_nominal
    Km = sos_from_tf_discrete(*tustin(*local_controller(mn.J, mn.B, mn.C, eps), Ts))
    Ks = sos_from_tf_discrete(*tustin(*local_controller(sn.J, sn.B, sn.C, eps), Ts))
    if cfg.model == "tustin":
        TA, TB, TC, TD = tustin_ss(np.array([1.0]), np.array([eps**2, 2 * eps, 1.0]), Ts)
    else:
        TA, TB, TC, TD = sampled_data_loop_ss(sn, eps, Ts)
    F = estimator_filter(eps, np.asarray(cfg.A0, float), cfg.n, cfg.T0, Ts)
    nsm = cfg.substeps if cfg.master.tau_c > 0 else 1
    nss = cfg.substeps if cfg.slave.tau_c > 0 else 1
    Adm, bdm = zoh_plant(cfg.master, Ts / nsm)
    Ads, bds = zoh_plant(cfg.slave, Ts / nss)
    return Realization(Km, Ks, TA, TB, TC, TD, F, Adm, bdm, Ads, bds, nsm, nss)


@dataclass
class TeleopResult:
    """Sampled signals of one run (deviation coordinates plus ``offset``).

    Attributes
    ----------
    t, qref, qref_delayed : ndarray
        Time, reference and the reference delayed by the nominal forward delay T1.
    qm, qs, qs_plant : ndarray
        Master position, measured slave position (incl. output disturbance), plant position.
    vm, vs : ndarray
        Device velocities.
    v, dhat, mismatch : ndarray
        Command sent to the slave, disturbance estimate d̂, model mismatch ℰ.
    tau_m, tau_s : ndarray
        Actuation (held over each sample).
    d : ndarray
        Output disturbance.
    config : TeleopConfig
    wall_s : float
        Measured wall time of the sample loop (s).
    status : str
        ``"ok"``, or ``"non-finite at t=…"``: the loop stopped at the first sample whose
        positions or actuation were not finite; the samples after it are NaN (not simulated).
    compile_s : float or None
        Measured wall time of the zero-sample call that loads the loop's compiled kernel
        from numba's cache, or compiles it, before the timed loop (s); ``None`` for a loop
        written in Python, which compiles nothing of its own.
    """

    t: Array
    qref: Array
    qref_delayed: Array
    qm: Array
    qs: Array
    qs_plant: Array
    vm: Array
    vs: Array
    v: Array
    dhat: Array
    mismatch: Array
    tau_m: Array
    tau_s: Array
    d: Array
    config: TeleopConfig
    wall_s: float
    status: str
    compile_s: float | None = None

    @property
    def ok(self) -> bool:
        """The loop ran to the end with finite signals."""
        return self.status == "ok"

    def window(self, t0: float, t1: float = np.inf) -> NDArray[np.bool_]:
        """Boolean mask of samples with ``t0 ≤ t ≤ t1``."""
        return (self.t >= t0 - 1e-12) & (self.t <= t1 + 1e-12)

    def slave_error(self) -> Array:
        """``q_ref(t − T1) − q_s`` (measured slave position)."""
        return self.qref_delayed - self.qs

    def master_error(self) -> Array:
        """``q_ref − q_m``."""
        return self.qref - self.qm

    def metrics(self, t0: float = 0.0) -> dict[str, float]:
        """Max abs error, averaged IAE/ISE and max |τ| from ``t0`` ("averaged" read as
        ``(1/t_f)∫|e| dt``, ``(1/t_f)∫e² dt``: the thesis does not define them)."""
        m = self.window(t0)
        tf = self.t[m][-1] - self.t[m][0] if m.sum() > 1 else 1.0
        out = {}
        for side, e, tau in (("master", self.master_error(), self.tau_m),
                             ("slave", self.slave_error(), self.tau_s)):
            ew = e[m]
            out[f"{side}_max_abs_error"] = float(np.max(np.abs(ew)))
            out[f"{side}_iae"] = float(np.trapezoid(np.abs(ew), self.t[m]) / tf)
            out[f"{side}_ise"] = float(np.trapezoid(ew**2, self.t[m]) / tf)
            out[f"{side}_max_abs_input"] = float(np.max(np.abs(tau[m])))
        return out


@njit(cache=True)
def _plant_advance(x, Ad, bd, tau, n_sub, tau_c, v_reg):
    """Advance one sample: ``n_sub`` exact-ZOH substeps, Coulomb friction held per substep."""
    for _ in range(n_sub):
        f = tau
        if tau_c > 0.0:
            f -= tau_c * np.tanh(x[1] / v_reg)
        x0 = Ad[0, 0] * x[0] + Ad[0, 1] * x[1] + bd[0] * f
        x1 = Ad[1, 0] * x[0] + Ad[1, 1] * x[1] + bd[1] * f
        x[0] = x0
        x[1] = x1


@njit(cache=True)
def _loop(qref, qref_d, qref_dd, dist, recv_s, recv_m, d_L, Km, Ks, TA, TB, TC, TD, F,
          use_smith, use_est, Adm, bdm, Ads, bds, n_sub_m, n_sub_s, tauc_m, tauc_s, v_reg,
          cm_tau, cm_alpha, cs_tau, cs_alpha, ff, Jm_n, Bm_n, dhat_max,
          qm, vm, qsp_, vs, qs, v, dhat, mis, tau_m, tau_s, w_hist, m_hist):
    n = qref.shape[0]
    zKm = np.zeros((Km.shape[0], 2))
    zKs = np.zeros((Ks.shape[0], 2))
    xT1 = np.zeros(TA.shape[0])
    xT2 = np.zeros(TA.shape[0])
    tmp = np.zeros(TA.shape[0])
    zF = np.zeros((F.shape[0], 2))
    xm = np.zeros(2)
    xs = np.zeros(2)
    for k in range(n):
        qm[k] = xm[0]
        vm[k] = xm[1]
        qsp_[k] = xs[0]
        vs[k] = xs[1]
        qs[k] = xs[0] + dist[k]
        # --- master side
        y = qs[recv_m[k]] if recv_m[k] >= 0 else 0.0
        w = ss_step(TA, TB, TC, TD, xT1, tmp, qm[k])
        w_hist[k] = w
        w_del = w_hist[k - d_L] if k >= d_L else 0.0
        qsp = w + y - w_del if use_smith else y
        m_del = m_hist[k - d_L] if k >= d_L else 0.0
        mis[k] = y - m_del
        dh = estimate_step(F, zF, mis[k], dhat_max) if use_est else 0.0
        dhat[k] = dh
        v[k] = qm[k] - dh
        m_hist[k] = ss_step(TA, TB, TC, TD, xT2, tmp, v[k])
        um = sos_step(Km, zKm, qref[k] + qsp - 2.0 * qm[k])
        if ff:
            um += Jm_n * qref_dd[k] + Bm_n * qref_d[k]
        tm = um + cm_tau * np.tanh(cm_alpha * vm[k])
        # --- slave side
        r = v[recv_s[k]] if recv_s[k] >= 0 else 0.0
        us = sos_step(Ks, zKs, r - qs[k])
        tsl = us + cs_tau * np.tanh(cs_alpha * vs[k])
        tau_m[k] = tm
        tau_s[k] = tsl
        if not (np.isfinite(tm) and np.isfinite(tsl) and np.isfinite(qm[k])
                and np.isfinite(qs[k])):
            return k
        _plant_advance(xm, Adm, bdm, tm, n_sub_m, tauc_m, v_reg)
        _plant_advance(xs, Ads, bds, tsl, n_sub_s, tauc_s, v_reg)
    return n


def loop_status(stop: int, n: int, Ts: float, arrays) -> str:
    """``"ok"`` if a sample loop ran all ``n`` samples, else the flag of its stop at sample
    ``stop`` (first non-finite sample); the unsimulated samples of ``arrays`` become NaN."""
    if stop >= n:
        return "ok"
    for a in arrays:
        a[stop + 1:] = np.nan
    return f"non-finite at t={stop * Ts:.6g} (sample {stop} of {n})"


def timed_loop(loop: Callable[[int], int], n: int) -> tuple[int, float, float]:
    """Run a compiled sample loop ``loop(k)`` (the first ``k`` samples; returns where it
    stopped) over ``n`` samples, its kernel loaded first.

    ``loop(0)`` simulates nothing: it loads the kernel from numba's cache (or compiles it),
    so the timed ``loop(n)`` holds the samples alone. Returns ``(stop, compile_s, wall_s)``.
    """
    c0 = time.perf_counter()
    loop(0)
    t0 = time.perf_counter()
    stop = loop(n)
    wall = time.perf_counter() - t0
    return stop, t0 - c0, wall


def _derivative(x: Array, Ts: float) -> Array:
    return np.gradient(x, Ts) if len(x) > 2 else np.zeros_like(x)


def simulate_teleop(
    cfg: TeleopConfig,
    qref: Array,
    d: Array | None = None,
    *,
    offset: float = 0.0,
    qref_d: Array | None = None,
    qref_dd: Array | None = None,
) -> TeleopResult:
    """Run the per-sample loop over the sampled reference ``qref``.

    Parameters
    ----------
    cfg : TeleopConfig
    qref : ndarray
        Reference at ``t_k = k Ts`` (absolute; ``offset`` is subtracted for the linear loop).
    d : ndarray, optional
        Output disturbance added to the measured slave position.
    offset : float
        Initial position p0 of both devices (the linear controllers run in deviation coordinates).
    qref_d, qref_dd : ndarray, optional
        Reference derivatives for the feedforward (numerical derivative if omitted).

    Returns
    -------
    TeleopResult
    """
    qref = np.ascontiguousarray(qref, float)
    n = len(qref)
    if n < 2:
        raise ValueError(f"qref must have at least 2 samples, got {n}")
    d = np.zeros(n) if d is None else np.ascontiguousarray(d, float)
    if d.shape != qref.shape:
        raise ValueError(f"d must have the shape of qref {qref.shape}, got {d.shape}")
    if not (np.all(np.isfinite(qref)) and np.all(np.isfinite(d))):
        raise ValueError("qref and d must be finite")
    Ts = cfg.Ts
    qr = qref - offset
    qd = _derivative(qr, Ts) if qref_d is None else np.ascontiguousarray(qref_d, float)
    qdd = _derivative(qd, Ts) if qref_dd is None else np.ascontiguousarray(qref_dd, float)
    m1, m2 = as_delay_model(cfg.T1), as_delay_model(cfg.T2)
    recv_s = receive_schedule(*m1.per_packet(n, Ts))
    recv_m = receive_schedule(*m2.per_packet(n, Ts))
    R = realize(cfg)
    out = {k: np.zeros(n) for k in ("qm", "vm", "qsp", "vs", "qs", "v", "dhat", "mis",
                                    "tau_m", "tau_s", "w", "m")}

    def loop(k: int) -> int:  # the first k samples; the outputs in the order of ``out``
        return _loop(qr[:k], qd[:k], qdd[:k], d[:k], recv_s[:k], recv_m[:k], cfg.d_L, R.Km,
                     R.Ks, R.TA, R.TB, R.TC, R.TD, R.F, cfg.mode != "plain",
                     cfg.mode == "impact", R.Adm, R.bdm, R.Ads, R.bds, R.n_sub_m, R.n_sub_s,
                     cfg.master.tau_c, cfg.slave.tau_c, cfg.v_reg, cfg.comp_m.tau_c_hat,
                     cfg.comp_m.alpha, cfg.comp_s.tau_c_hat, cfg.comp_s.alpha,
                     bool(cfg.feedforward), cfg.master_nominal.J, cfg.master_nominal.B,
                     float(cfg.dhat_max), *(a[:k] for a in out.values()))

    stop, compile_s, wall = timed_loop(loop, n)
    status = loop_status(stop, n, Ts, out.values())
    t = np.arange(n) * Ts
    dT1 = int(round(m1.nominal / Ts))
    qdel = np.concatenate([np.full(min(dT1, n), qr[0]), qr[: n - dT1]]) if dT1 > 0 else qr.copy()
    return TeleopResult(
        t=t, qref=qref.copy(), qref_delayed=qdel + offset, qm=out["qm"] + offset,
        qs=out["qs"] + offset, qs_plant=out["qsp"] + offset, vm=out["vm"], vs=out["vs"],
        v=out["v"] + offset, dhat=out["dhat"], mismatch=out["mis"], tau_m=out["tau_m"],
        tau_s=out["tau_s"], d=d.copy(), config=cfg, wall_s=wall, status=status,
        compile_s=compile_s,
    )
