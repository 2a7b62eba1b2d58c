"""``simulate(model, state0, ...) -> Trajectory``: the Moreau time-stepping loop.

Input is validated before any step (``ValueError`` naming the parameter; a stored trajectory above
:func:`nsmb.runlimits.memory_bound` is refused with the estimate). The steps run in compiled batches
(:func:`nsmb.engine.run_steps`) of about 0.1 s each, between which the progress bar advances and a
stop request (Ctrl-C / SIGTERM under ``nsmb``, :mod:`nsmb.interrupt`) ends the run with
``metadata["stopped_early"]`` set. With a Python controller the compiled loop calls it once per step
at the midpoint ``(t_M, q_M, u_A)`` (zero-order hold over the step) through ``numba.objmode``,
unless the controller offers one of the engine's compiled laws (``compiled_law()``,
:mod:`nsmb.actuation`), which the loop then evaluates itself with the same arguments. Solvers
``"prox"`` (default) and ``"lemke"`` run compiled, each with the other as fallback; any other
:func:`contact.solve` method (e.g. ``"osqp"``, ``"clarabel"``) runs through a Python loop around the
same compiled assembly.
"""

from __future__ import annotations

import math
import platform
import time
from typing import Any

import numpy as np

from nsmb import __version__, interrupt
from nsmb.actuation import ControlLaw, law_of
from nsmb.control.base import Sensors
from nsmb.engine import (
    CTRL_COMPILED,
    CTRL_NONE,
    CTRL_PYTHON,
    SCHEME_MIDPOINT,
    SCHEME_THETA,
    SOLVER_CAPTURE,
    SOLVER_EXTERNAL,
    SOLVER_LEMKE,
    SOLVER_PROX,
    Records,
    StepControl,
    StepOptions,
    run_steps,
)
from nsmb.events import RELEASE_MARGIN, detect_events
from nsmb.forces import flat_mass_matrix
from nsmb.hooks import CONTROLLER_SLOT as _CONTROLLER_SLOT
from nsmb.hooks import SOLVER_SLOT as _SOLVER_SLOT
from nsmb.model import Model, State
from nsmb.progress import COMPILE_MESSAGE, ProgressBar, Ticker
from nsmb.runlimits import check_memory
from nsmb.stepping import make_work
from nsmb.trajectory import Trajectory

COMPILED_SOLVERS = {"prox": SOLVER_PROX, "lemke": SOLVER_LEMKE}
EXTERNAL_SOLVERS = ("osqp", "osqp-desaxce", "clarabel", "clarabel-desaxce")
SCHEMES = {"midpoint": SCHEME_MIDPOINT, "theta": SCHEME_THETA}
#: default drift-correction gain of the bilateral rows: deadbeat at the midpoints (the weld
#: error propagates as ``g_B(q_M') = (1 − 2β) g_B(q_M) + O(h²)``; docs/engine.md "Bilateral")
BILATERAL_BETA = 0.5


#: steps of the batch window of a run storing every N-th state (at least N): its scratch rows
WINDOW_STEPS = 4096


def check_record_every(record_every: Any) -> int:
    """``record_every`` as an int >= 1; ``ValueError`` naming it otherwise."""
    if isinstance(record_every, bool) or not isinstance(record_every, int | np.integer) \
            or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    return int(record_every)


class _Record:
    """The arrays the compiled loop writes and the ones the run keeps.

    ``every == 1``: one set of full-length arrays, the loop writes them in place (rows =
    step indices). ``every > 1``: the loop writes a window of at most ``window`` steps
    (rows offset by ``kb``, the window's first step); :meth:`take` copies every step's
    solver record into full-length arrays, every N-th state and the per-contact rows of the
    steps starting there into the stored arrays, and keeps the gap minima of every step.
    """

    _CONTACT = ("LN", "LT", "GAP", "GN", "GT", "GNPRE")
    _SOLVER = ("RES", "ITS", "METH", "STAT", "NACT")

    def __init__(self, n: int, every: int, nu: int, nc: int, nb: int, nkv: int,
                 projection: bool, nf: int = 0, sparse: bool = False) -> None:
        self.n, self.every, self.projection, self.kb = n, every, projection, 0
        z = np.zeros
        self.RES = z(n)
        self.ITS, self.METH, self.STAT, self.NACT = (np.zeros(n, np.int64) for _ in range(4))
        self.PRES = z(n if projection else 1)
        self.PITS = np.zeros(n if projection else 1, np.int64)
        m = -(-n // every)  # stored steps
        self.Q, self.U = np.empty((m + 1, nu)), np.empty((m + 1, nu))
        for name in self._CONTACT:
            setattr(self, name, z((m, nc)))
        self.LB, self.KV, self.LF = z((m, nb)), z((m, nkv)), z((m, nf))
        self.PEN = z(n) if sparse else None  # the contact group's largest penetration
        self.nf = nf
        self.window: int | None = None
        if every == 1:
            return
        self.window = wn = max(1, min(n, max(every, WINDOW_STEPS)))
        self.wQ, self.wU = np.empty((wn + 1, nu)), np.empty((wn + 1, nu))
        self.w = {name: z((wn, nc)) for name in self._CONTACT}
        self.w.update(LB=z((wn, nb)), KV=z((wn, nkv)), LF=z((wn, nf)), RES=z(wn),
                      PRES=z(wn if projection else 1),
                      PITS=np.zeros(wn if projection else 1, np.int64),
                      **{k: np.zeros(wn, np.int64) for k in ("ITS", "METH", "STAT", "NACT")})
        self.w.update({"PEN": z(wn)} if sparse else {})
        self.min_gap = np.inf
        self.state_min = np.full(nc, np.inf)
        self.state_arg = np.full(nc, -1, dtype=np.int64)

    def rows(self, done: int, k1: int) -> tuple[int, int, int]:
        """``(k0, k1, kb)`` of the loop call for steps ``done .. k1-1``."""
        if self.every == 1:
            return done, k1, 0
        if done == 0:
            self.wQ[0], self.wU[0] = self.Q[0], self.U[0]
        self.kb = done
        return 0, k1 - done, done

    def arrays(self) -> Records:
        """The arrays the loop writes (the full ones, or the window)."""
        if self.every == 1:
            return Records(self.Q, self.U, self.LN, self.LT, self.LB, self.GAP, self.GN,
                           self.GT, self.GNPRE, self.KV, self.RES, self.ITS, self.METH,
                           self.STAT, self.NACT, self.PRES, self.PITS, LF=self.LF,
                           PEN=self.PEN)
        return Records(self.wQ, self.wU, **self.w)

    def state_u(self, k: int) -> np.ndarray:
        """The velocity row of step ``k``'s start as the loop sees it."""
        return self.U[k] if self.every == 1 else self.wU[k - self.kb]

    def take(self, done: int, last: int, fm) -> None:
        """Keep what the window holds of steps ``done .. last-1`` (states up to ``last``)."""
        if self.every == 1 or last <= done:
            return
        from nsmb.geometry import state_gap_minima

        b, N, w = last - done, self.every, self.w
        for name in self._SOLVER:
            getattr(self, name)[done:last] = w[name][:b]
        if self.projection:
            self.PRES[done:last], self.PITS[done:last] = w["PRES"][:b], w["PITS"][:b]
        if self.PEN is not None:
            self.PEN[done:last] = w["PEN"][:b]
        ks = np.arange(-(-done // N) * N, last, N)  # stored steps
        for name in (*self._CONTACT, "LB", "KV", "LF"):
            getattr(self, name)[ks // N] = w[name][ks - done]
        ss = np.arange(-(-(done + 1) // N) * N, last + 1, N)  # stored states
        self.Q[ss // N], self.U[ss // N] = self.wQ[ss - done], self.wU[ss - done]
        if w["GAP"].shape[1]:
            self.min_gap = min(self.min_gap, float(w["GAP"][:b].min()))
            first = 0 if done == 0 else 1
            gmin, arg = state_gap_minima(fm, self.wQ[first:b + 1])
            better = gmin < self.state_min
            self.state_min[better] = gmin[better]
            self.state_arg[better] = done + first + arg[better]
        self.wQ[0], self.wU[0] = self.wQ[b], self.wU[b]

    def result(self, n_done: int, t0: float, h: float) -> dict[str, Any]:
        """The :class:`Trajectory` arrays of a run of ``n_done`` steps."""
        N = self.every
        idx = np.arange(0, n_done + 1, N)
        if idx[-1] != n_done:  # the last state, kept in the window's first row
            idx = np.append(idx, n_done)
            self.Q[idx.size - 1], self.U[idx.size - 1] = self.wQ[0], self.wU[0]
        m = idx.size - 1
        out = {"t": t0 + h * idx, "q": self.Q[:m + 1], "u": self.U[:m + 1]}
        names = {"lambda_n": "LN", "lambda_t": "LT", "gap": "GAP", "gamma_n": "GN",
                 "gamma_t": "GT", "gamma_n_pre": "GNPRE", "lambda_b": "LB", "kv_force": "KV"}
        out.update({k: getattr(self, v)[:m] for k, v in names.items()})
        solver = {"residual": "RES", "iterations": "ITS", "method": "METH", "status": "STAT",
                  "n_active": "NACT"}
        out.update({k: getattr(self, v)[:n_done] for k, v in solver.items()})
        out["projection_residual"] = self.PRES[:n_done] if self.projection else None
        out["projection_iterations"] = self.PITS[:n_done] if self.projection else None
        out["lambda_f"] = self.LF[:m] if self.nf else None
        return out

    def gap_minima(self) -> dict[str, Any]:
        """``min_gap`` and ``min_gap_states`` (with its time index) over every step of a
        decimated run (``None`` without contacts)."""
        if not self.state_min.size or not np.isfinite(self.min_gap):
            return {"min_gap": None, "min_gap_states": None, "min_gap_states_step": None}
        i = int(np.argmin(self.state_min))
        return {"min_gap": self.min_gap, "min_gap_states": float(self.state_min[i]),
                "min_gap_states_step": int(self.state_arg[i])}


def _finite_pos(name: str, v: Any) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {v!r}") from None
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
    return x


def _check_beta(beta: Any) -> float:
    try:
        b = float(beta)
    except (TypeError, ValueError):
        raise ValueError(f"bilateral_beta must be a number in [0, 1], got {beta!r}") from None
    if isinstance(beta, bool) or not 0.0 <= b <= 1.0:
        raise ValueError(f"bilateral_beta must be a number in [0, 1], got {beta!r}")
    return b


def _check_inputs(model: Model, state0: State, h: float, t_final: float, solver: str,
                  tol: float, scheme: str, theta: float, controller: Any) -> int:
    if not isinstance(model, Model):
        raise ValueError(f"model must be an nsmb.model.Model, got {type(model).__name__}")
    if not isinstance(state0, State):
        raise ValueError(f"state0 must be an nsmb.model.State, got {type(state0).__name__}")
    _finite_pos("h", h)
    try:
        tf = float(t_final)
    except (TypeError, ValueError):
        raise ValueError(f"t_final must be a number, got {t_final!r}") from None
    if not (math.isfinite(tf) and tf >= 0.0):
        raise ValueError(f"t_final must be a finite number >= 0, got {t_final!r}")
    if solver not in COMPILED_SOLVERS and solver not in EXTERNAL_SOLVERS:
        known = sorted(COMPILED_SOLVERS) + list(EXTERNAL_SOLVERS)
        raise ValueError(f"solver must be one of {known}, got {solver!r}")
    _finite_pos("tol", tol)
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {sorted(SCHEMES)}, got {scheme!r}")
    if not (math.isfinite(theta) and 0.0 < theta <= 1.0):
        raise ValueError(f"theta must lie in (0, 1], got {theta!r}")
    if controller is not None and not isinstance(controller, ControlLaw) \
            and not (callable(controller) and hasattr(controller, "reset")):
        raise ValueError("controller must have reset() and __call__(t, q, u, sensors) or be "
                         f"an nsmb.actuation.ControlLaw, got {type(controller).__name__}")
    model.validate_state(state0)
    # a contact group: rigid bodies only, masses and inertias checked > 0 (no dense M)
    M0 = flat_mass_matrix(model.flatten(), state0.q) if model.group is None else np.eye(1)
    ev = np.linalg.eigvalsh(0.5 * (M0 + M0.T))
    if not (np.allclose(M0, M0.T) and ev.size and ev.min() > 0.0):
        raise ValueError(f"mass matrix M(q0) is not symmetric positive definite: "
                         f"eigenvalues {ev.tolist()}")
    # number of steps: t_final rounded to the step grid
    n = int(math.floor(tf / h + 1e-9))
    if abs(n * h - tf) > 1e-9 * max(1.0, tf):
        n = int(math.ceil(tf / h - 1e-9))
    return n


def simulate(model: Model, state0: State, *, h: float, t_final: float,
             controller: Any = None, solver: str = "prox", tol: float = 1e-9,
             max_iter: int = 10_000, max_pivots: int | None = None,
             scheme: str = "midpoint", theta: float = 0.5,
             bilateral_beta: float = BILATERAL_BETA, progress: bool = False,
             metadata: dict | None = None,
             slip_tol: float = 1e-6, impact_tol: float = 1e-6,
             gap_tol: float = 1e-9, compiled_controller: bool = True,
             projection: bool = False, projection_tol: float = 1e-10,
             projection_max_iter: int = 5, record_every: int = 1,
             sparse_options: dict | None = None) -> Trajectory:
    """Integrate ``model`` from ``state0`` with Moreau's scheme (thesis (3.39)–(3.41)).

    Parameters
    ----------
    model : Model
    state0 : State
    h : float
        Time step (s), > 0.
    t_final : float
        Duration (s), >= 0; the run has ``round(t_final / h)`` steps.
    controller : Controller, optional
        ``reset()`` and ``__call__(t, q, u, sensors) -> tau`` (n_u,), called once per step at
        the midpoint ``(t_M, q_M, u_A)`` and held (ZOH); ``sensors`` is a
        :class:`nsmb.control.base.Sensors` with the previous step's impulses and midpoint
        gaps (``extra``: ``Lambda_B``, ``kv_force``). ``q``, ``u`` and the sensor arrays are
        the engine's own buffers: read them, do not modify or keep them (copy instead).
        A controller with ``compiled_law()`` returning a :class:`nsmb.actuation.ControlLaw`
        is evaluated inside the compiled loop instead (same arguments, no Python per step;
        ``__call__`` is then not called); a ``ControlLaw`` may also be passed directly.
    solver : {"prox", "lemke", "osqp", "osqp-desaxce", "clarabel", "clarabel-desaxce"}
        Per-step solver (prox/lemke compiled, each falling back to the other; the others
        through :func:`contact.solve`, needing a symmetric ``G``: midpoint scheme or
        state-independent forces). Steps whose natural-map residual exceeds
        ``max(tol, 1e-8)`` are flagged (``status = 1``), never passed off as solved.
    tol : float
        Solver tolerance (thesis: 1e-9, §3.4.2).
    max_iter, max_pivots : int
        Prox sweep limit (1e4, after which the step goes to the fallback solver); Lemke
        pivot limit (default ``50 m``).
    scheme : {"midpoint", "theta"}
        Moreau midpoint (normative) or Moreau–Jean θ-method.
    theta : float
        θ of the θ-method, in (0, 1].
    bilateral_beta : float
        Position-drift correction of bilateral constraints, in ``[0, 1]``: the rows impose
        ``W_Bᵀ u_E = −(2β/h) g_B(q_M)``, so the error propagates from midpoint to midpoint as
        ``g_B(q_M') = (1 − 2β) g_B(q_M) + O(h²)`` (θ-method: the predicted error
        ``g_B(q_M) + (1/2 − θ) h W_Bᵀ u_A`` by ``1 − β/θ``). Default 1/2: deadbeat at the
        midpoints. β = 1 leaves an undamped alternating mode
        (``−1``) that every tolerance-limited solve feeds and a rigid contact rectifies (a
        welded arm resting on a rigid floor creeps); 0 = pure velocity level (the error
        integrates).
    progress : bool
        Show a progress bar on stderr.
    metadata : dict, optional
        Extra metadata (problem name, parameters) merged into ``Trajectory.metadata``.
    slip_tol, impact_tol : float
        Thresholds of the event log (:func:`nsmb.events.detect_events`).
    gap_tol : float
        Activation threshold: a contact enters the step problem when ``g_N(q_M) <= gap_tol``
        (m). Default 1e-9 m [P]: bodies placed exactly in contact (gaps ±1e-17 by round-off)
        start closed, and a closed contact is not reopened by the O(1e-10 m/s) velocity
        residue the 1e-9 solver tolerance leaves (which would make a sticking body creep by
        a free-fall step now and then).
    compiled_controller : bool
        Use the controller's compiled law when it offers one (default); ``False`` calls
        ``controller(...)`` from Python every step (for comparisons). The path taken is
        ``metadata["controller_path"]`` (``"compiled"``, ``"python"`` or ``None``).
    projection : bool
        Position projection of the active rigid contacts after every step (default off:
        the plain scheme, bit-identical to runs without the keyword). The velocity step is
        unchanged; ``q_E`` is then moved along ``M^{-1} W_N`` so that at the next midpoint
        the contacts that carried load (``Λ_N > 0``) are closed (``g_N = 0``) and the other
        active ones do not penetrate (``g_N ≥ 0``), see :mod:`nsmb.projection`. A loaded
        contact stays active while ``g_N(q_M) ≤ projection_tol``. Per step
        ``Trajectory.projection_residual`` (m) and ``projection_iterations``; a step whose
        projection misses the tolerance gets ``status = 4`` (flagged).
    projection_tol : float
        Tolerance of the projection on the gaps (m), > 0.
    projection_max_iter : int
        Newton corrections per step of the (nonlinear) projection, >= 1.
    record_every : int
        Store every N-th state (and the last one), >= 1. With N > 1 ``q``, ``u``, ``t`` hold
        the states of steps ``0, N, 2N, ..., n`` and the per-contact arrays (``lambda_n``,
        ``gap``, ``gamma_n``, ...) the step starting at each stored state but the last, while
        the solver record (``residual``, ``iterations``, ``method``, ``status``,
        ``n_active``, the projection's) keeps every step, so the flagged-step count, the
        largest residual and a non-finite stop cover the whole run. ``min_gap`` and
        ``min_gap_states`` are taken over every step too (in ``metadata``); the event log
        is not detected (it needs every step's contact arrays): ``events`` is empty and
        ``metadata["events_detected"]`` is False. The stored states are bit for bit those
        of the full run.
    sparse_options : dict, optional
        A model with a :class:`nsmb.model.ContactGroup` runs on the engine's sparse path
        (``tol``, ``max_iter``: its NSGS stop and sweep cap; ``solver="prox"``, no projection;
        docs/engine.md): ``omega`` (relaxation, 1), ``aa_mem`` (Anderson memory, 0),
        ``aa_start`` (plain sweeps first, 20), ``lemke_max`` (largest index set for Lemke,
        150; -1: none). Its contacts have no columns (``n_active`` counts them);
        ``metadata["max_penetration"]``, ``["final_penetration"]``: the largest
        ``max(0, −g_N(q_M))`` of the run and of its last step.

    Returns
    -------
    Trajectory
    """
    n = _check_inputs(model, state0, h, t_final, solver, tol, scheme, theta, controller)
    bilateral_beta = _check_beta(bilateral_beta)
    if not isinstance(projection, bool | np.bool_):
        raise ValueError(f"projection must be a bool, got {projection!r}")
    projection = bool(projection)
    projection_tol = _finite_pos("projection_tol", projection_tol)
    if isinstance(projection_max_iter, bool) or not isinstance(projection_max_iter,
                                                               int | np.integer) \
            or projection_max_iter < 1:
        raise ValueError(f"projection_max_iter must be an integer >= 1, got "
                         f"{projection_max_iter!r}")
    projection_max_iter = int(projection_max_iter)
    every = check_record_every(record_every)
    sp = _sparse_settings(model, sparse_options, solver, projection)
    h = float(h)
    fm = model.flatten()
    nu, nc = fm.n_u, model.n_contacts
    nb, nkv = model.n_bilateral, fm.kv_kind.shape[0]
    nf = fm.jf_dof.shape[0]
    if projection and (np.any(fm.hp_vel != 0.0) or np.any(fm.hp_amp != 0.0)):
        raise ValueError("projection=True needs fixed half-planes (the position projection "
                         "uses their rest position), got a HalfPlane with a velocity or an "
                         "amplitude")
    # stored: Q, U per stored state, 6 contact arrays, LB, KV, LF per stored step; every
    # step: RES and 4 integer arrays (and the projection's 2)
    n_rec = -(-n // every)
    check_memory(n_rec + 1, 8 * (2 * nu + 6 * nc + nb + nkv + nf),
                 per_step=(n, 8 * (5 + (2 if projection else 0))))
    w = make_work(fm)
    pw = None
    if sp is not None:
        from nsmb.engine.sparse import make_sparse_work

        pw = make_sparse_work(fm, state0.q, sp["aa_mem"], gap_tol=max(gap_tol, 0.0))
    rec = _Record(n, every, nu, nc, nb, nkv, projection, nf, sparse=pw is not None)
    Q, U = rec.Q, rec.U
    Q[0], U[0] = state0.q, state0.u
    STAT = rec.STAT
    z = np.zeros
    tau = z(nu)
    scheme_i = SCHEMES[scheme]
    stdep = bool(fm.ch_off.shape[0] > 0 or nkv > 0 or fm.sp_a.shape[0] > 0
                 or fm.js_dof.shape[0] > 0)
    mp = int(max_pivots) if max_pivots is not None else 50 * (nb + 4 * nc + 1)
    t0 = state0.t

    # the sensors are views of the work arrays, which at call time hold the previous step's
    # impulses, midpoint gaps and Kelvin-Voigt forces (updated in place: copy to keep them)
    sensors = Sensors(Lambda_N=w.warmN, Lambda_T=w.warmT[:, 0], g_N=w.gaps, h=h,
                      extra={"Lambda_B": w.warmB, "kv_force": w.kv_f})
    if not isinstance(compiled_controller, bool | np.bool_):
        raise ValueError(f"compiled_controller must be a bool, got {compiled_controller!r}")
    if isinstance(controller, ControlLaw) and not compiled_controller:
        raise ValueError("compiled_controller=False needs a Python controller, got a ControlLaw")
    law = law_of(controller) if controller is not None and compiled_controller else None
    if law is not None and law.n_u != nu:
        raise ValueError(f"the controller's compiled law is for n_u = {law.n_u}, the model has "
                         f"n_u = {nu}")
    law_fp = np.zeros(1) if law is None else np.array(law.fp, dtype=np.float64)
    law_ip = np.zeros(1, dtype=np.int64) if law is None else np.array(law.ip, dtype=np.int64)
    law_kind = 0 if law is None else law.kind
    if law is not None:
        if law is not controller:
            controller.reset()
        ctrl, _cb = CTRL_COMPILED, None
    elif controller is not None:
        controller.reset()
        ctrl = CTRL_PYTHON
        qM = w.qM

        def _cb(k: int, t: float) -> None:
            out = controller(t, qM, rec.state_u(k), sensors)
            try:
                tau[:] = out
            except (ValueError, TypeError):
                raise ValueError(f"controller returned {np.shape(out)}, expected ({nu},)"
                                 ) from None
    else:
        ctrl, _cb = CTRL_NONE, None

    solver_i = COMPILED_SOLVERS.get(solver, SOLVER_EXTERNAL)
    opts = StepOptions(h=h, solver=solver_i, tol=tol, max_iter=max_iter, beta=bilateral_beta,
                       gap_tol=gap_tol, proj=projection, proj_tol=projection_tol,
                       proj_iter=projection_max_iter, scheme=scheme_i, theta=theta,
                       stdep=stdep, max_pivots=mp,
                       **({} if sp is None else {k: sp[k] for k in ("omega", "aa_start",
                                                                    "lemke_max")}))
    sctrl = StepControl(mode=ctrl, tau=tau, law=law_kind, fp=law_fp, ip=law_ip)
    with Ticker(COMPILE_MESSAGE, enabled=progress) as tk:
        _warm_up(fm, opts, sctrl, state0, pw)
    compile_s = tk.seconds
    ext = _external_solver(solver, tol) if solver_i == SOLVER_EXTERNAL else None
    batches = interrupt.Batches(n, max_size=rec.window)
    done = 0
    wall = 0.0
    stop = None
    prev = (_CONTROLLER_SLOT[0], _SOLVER_SLOT[0])
    _CONTROLLER_SLOT[0] = _cb
    _SOLVER_SLOT[0] = ext
    try:
        with ProgressBar(n, enabled=progress) as bar, interrupt.armed():
            while done < n:
                if interrupt.requested() is not None:
                    stop = f"{interrupt.reason()} after step {done}"
                    n = done
                    break
                k1 = batches.next(done)
                r0, r1, kb = rec.rows(done, k1)
                t_s = time.perf_counter()
                last = kb + run_steps(fm, w, opts, rec.arrays(), r0, r1, t0, sctrl, kb, pw)
                wall += time.perf_counter() - t_s
                batches.measured(k1 - done)
                rec.take(done, last, fm)
                bar.update(last)
                if last > 0 and STAT[last - 1] == 2:
                    stop = f"non-finite state after step {last - 1}"
                    n = last
                    break
                if last < k1:
                    stop = f"mass matrix not positive definite at step {last}"
                    n = last
                    break
                done = k1
    finally:
        _CONTROLLER_SLOT[0], _SOLVER_SLOT[0] = prev

    n_done = min(n, rec.n)
    out = rec.result(n_done, t0, h)
    t = out["t"]
    STAT = out["status"]
    labels = model.contact_labels
    events = []
    if every == 1:
        events = detect_events(t, out["lambda_n"], out["gamma_n"], out["gamma_t"],
                               out["gamma_n_pre"], labels, v_tol=slip_tol,
                               impact_tol=impact_tol, gap=out["gap"],
                               release_gap=gap_tol + RELEASE_MARGIN)
    meta = {
        "model": model.name, "h": h, "t_final": float(t_final), "t0": t0, "steps": n_done,
        "scheme": scheme, "theta": theta, "solver": solver, "tol": tol,
        "max_iter": max_iter, "bilateral_beta": bilateral_beta, "gap_tol": gap_tol,
        "projection": projection,
        "controller": type(controller).__name__ if controller is not None else None,
        "controller_path": {CTRL_NONE: None, CTRL_PYTHON: "python",
                            CTRL_COMPILED: "compiled"}[ctrl],
        "controller_law": law.name if law is not None else None,
        "loop_wall_s": wall, "us_per_step": 1e6 * wall / max(n_done, 1),
        "compile_s": compile_s, "nsmb_version": __version__, "numpy": np.__version__,
        "python": platform.python_version(), "n_contacts": nc, "n_bilateral": nb,
        "stopped_early": stop, "record_every": every,
    }
    if nf:
        meta.update(n_joint_friction=nf, joint_friction_dofs=model.joint_friction_dofs)
    if sp is not None:
        pen = rec.PEN[:n_done] if n_done else np.zeros(1)
        meta.update(sparse_options=sp, max_penetration=float(pen.max()),
                    final_penetration=float(pen[-1]))
    if every > 1:
        meta.update(rec.gap_minima(), events_detected=False)
    p_res = p_its = None
    if projection:
        p_res, p_its = out["projection_residual"], out["projection_iterations"]
        meta.update({
            "projection_tol": projection_tol, "projection_max_iter": projection_max_iter,
            "projection_max_residual": float(p_res.max()) if n_done else 0.0,
            "projection_steps": int(np.count_nonzero(p_its)),
            "projection_unconverged_steps": int(np.count_nonzero(STAT == 4)),
        })
    try:
        import numba

        meta["numba"] = numba.__version__
    except ImportError:  # pragma: no cover
        pass
    meta.update(metadata or {})
    del out["projection_residual"], out["projection_iterations"]
    return Trajectory(**out, events=events, metadata=meta, contact_labels=labels, model=model,
                      projection_residual=p_res, projection_iterations=p_its)


def _scratch_records(fm, w, state) -> Records:
    """Records of one step from ``state`` (the start state in row 0)."""
    nu, nc = fm.n_u, fm.ct_kind.shape[0]
    nb, nkv = w.gB.shape[0], fm.kv_kind.shape[0]
    Q = np.zeros((2, nu))
    U = np.zeros((2, nu))
    Q[0], U[0] = state.q, state.u
    z = np.zeros

    def iz():
        return np.zeros(1, dtype=np.int64)

    return Records(Q, U, z((1, nc)), z((1, nc)), z((1, nb)), z((1, nc)), z((1, nc)),
                   z((1, nc)), z((1, nc)), z((1, nkv)), z(1), iz(), iz(), iz(), iz(), z(1),
                   iz(), LF=z((1, fm.jf_dof.shape[0])))


def _warm_up(fm, opts: StepOptions, ctrl: StepControl, state0: State, pw=None) -> None:
    """Compile / load the cached kernels on scratch arrays so that is not timed.

    Runs zero steps (``k0 = k1``), so no controller or Python solver is called.
    """
    w = make_work(fm)
    scratch = ctrl._replace(tau=np.zeros(fm.n_u))
    rec = _scratch_records(fm, w, state0)
    if pw is not None:
        rec = rec._replace(PEN=np.zeros(1))
    run_steps(fm, w, opts, rec, 0, 0, state0.t, scratch, pw=pw)


#: the sparse path's settings (``simulate(sparse_options=...)``) and their defaults
SPARSE_DEFAULTS = {"omega": 1.0, "aa_mem": 0, "aa_start": 20, "lemke_max": 150}


def _sparse_settings(model: Model, options: dict | None, solver: str,
                     projection: bool) -> dict | None:
    """The validated sparse-path settings of a model with a contact group (else None)."""
    if model.group is None:
        if options is not None:
            raise ValueError(f"sparse_options needs a model with a ContactGroup, got "
                             f"{options!r}")
        return None
    if solver != "prox":
        raise ValueError(f"solver must be 'prox' for a model with a ContactGroup (the sparse "
                         f"path's NSGS), got {solver!r}")
    if projection:
        raise ValueError("projection must be False for a model with a ContactGroup, got True")
    out = dict(SPARSE_DEFAULTS)
    for key, v in (options or {}).items():
        if key not in out:
            raise ValueError(f"sparse_options key must be one of {sorted(out)}, got {key!r}")
        lo = {"aa_mem": 0, "aa_start": 0, "lemke_max": -1}.get(key)
        if (lo is None and not math.isfinite(float(v))) or (lo is not None and (
                isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo)):
            raise ValueError(f"sparse_options {key} must be "
                             f"{'finite' if lo is None else f'an integer >= {lo}'}, got {v!r}")
        out[key] = int(v) if lo is not None else float(v)
    return out


def _external_solver(method: str, tol: float):
    """The Python hook for :func:`contact.solve` methods (info: iterations, status)."""
    import contact

    def hook(k, G, c, mu, nb, lam, xi, info, box=None):
        prob = contact.ContactProblem.planar(
            np.array(G), np.array(c), np.array(mu), n_bilateral=int(nb),
            box_bound=np.zeros(0) if box is None else np.array(box))
        sol = contact.solve(prob, method=method, tol=tol, warm_start=np.array(lam),
                            tol_kind="absolute")  # the engine's tol is on its own scale
        lam[:] = sol.impulse
        info[0] = sol.iterations
        info[1] = 0 if sol.success else 1

    return hook


def step_problem(model: Model, state: State, h: float, *, tau: np.ndarray | None = None,
                 scheme: str = "midpoint", theta: float = 0.5,
                 bilateral_beta: float = BILATERAL_BETA, gap_tol: float = 1e-9):
    """The per-step contact problem of the step starting at ``state`` (for fixtures).

    Returns ``(problem, active)``: a :class:`contact.ContactProblem` (unknowns
    ``[bilateral, normals, tangents, joint friction]`` of the active contacts and the
    joints with set-valued friction, as box rows) and the indices of the
    active contacts, or ``(None, [])`` when nothing is active and there are no bilateral
    constraints. Built by the same compiled code as :func:`simulate` (actuation ``tau``).
    """
    import contact

    model.validate_state(state)
    _finite_pos("h", h)
    fm = model.flatten()
    w = make_work(fm)
    nu, nkv = fm.n_u, fm.kv_kind.shape[0]
    tau = np.zeros(nu) if tau is None else np.asarray(tau, dtype=float).copy()
    stdep = bool(fm.ch_off.shape[0] > 0 or nkv > 0 or fm.sp_a.shape[0] > 0
                 or fm.js_dof.shape[0] > 0)
    got: list = []

    def capture(k, G, c, mu, n_bil, lam, xi, info, box=None):
        got.append(contact.ContactProblem.planar(
            np.array(G), np.array(c), np.array(mu), n_bilateral=int(n_bil),
            box_bound=np.zeros(0) if box is None else np.array(box)))
        lam[:] = 0.0

    rec = _scratch_records(fm, w, state)
    opts = StepOptions(h=float(h), solver=SOLVER_CAPTURE, tol=1e-9, max_iter=1,
                       beta=bilateral_beta, gap_tol=gap_tol, proj_iter=1,
                       scheme=SCHEMES[scheme], theta=theta, stdep=stdep, max_pivots=1)
    ctrl = StepControl(mode=CTRL_NONE, tau=tau)
    NACT = rec.NACT
    prev = _SOLVER_SLOT[0]
    _SOLVER_SLOT[0] = capture
    try:
        last = run_steps(fm, w, opts, rec, 0, 1, state.t, ctrl)
    finally:
        _SOLVER_SLOT[0] = prev
    if last < 1:
        raise ValueError("mass matrix at the step's midpoint is not positive definite")
    if not got:
        return None, np.zeros(0, dtype=np.int64)
    return got[0], w.act[: int(NACT[0])].copy()
