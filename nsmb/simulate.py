"""``simulate(model, state0, ...) -> Trajectory``: the Moreau time-stepping loop.

Input is validated before any step (``ValueError`` naming the parameter; a stored trajectory above
:func:`nsmb.runlimits.memory_bound` is refused with the estimate). The steps run in compiled batches
(:func:`nsmb.stepping.run_steps`) of about 0.1 s each, between which the progress bar advances and a
stop request (Ctrl-C / SIGTERM under ``nsmb``, :mod:`nsmb.interrupt`) ends the run with
``metadata["stopped_early"]`` set. With a Python controller the compiled loop calls it once per step
at the midpoint ``(t_M, q_M, u_A)`` (zero-order hold, spec §11 #13) through ``numba.objmode``,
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
from nsmb.events import RELEASE_MARGIN, detect_events
from nsmb.forces import flat_mass_matrix
from nsmb.hooks import CONTROLLER_SLOT as _CONTROLLER_SLOT
from nsmb.hooks import SOLVER_SLOT as _SOLVER_SLOT
from nsmb.model import Model, State
from nsmb.progress import COMPILE_MESSAGE, ProgressBar, Ticker
from nsmb.runlimits import check_memory
from nsmb.stepping import (
    CTRL_COMPILED,
    CTRL_NONE,
    CTRL_PYTHON,
    SCHEME_MIDPOINT,
    SCHEME_THETA,
    SOLVER_CAPTURE,
    SOLVER_EXTERNAL,
    SOLVER_LEMKE,
    SOLVER_PROX,
    make_work,
    run_steps,
)
from nsmb.trajectory import Trajectory

COMPILED_SOLVERS = {"prox": SOLVER_PROX, "lemke": SOLVER_LEMKE}
EXTERNAL_SOLVERS = ("osqp", "osqp-desaxce", "clarabel", "clarabel-desaxce")
SCHEMES = {"midpoint": SCHEME_MIDPOINT, "theta": SCHEME_THETA}
#: default drift-correction gain of the bilateral rows: deadbeat at the midpoints (the weld
#: error propagates as ``g_B(q_M') = (1 − 2β) g_B(q_M) + O(h²)``; docs/engine.md "Bilateral")
BILATERAL_BETA = 0.5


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
    M0 = flat_mass_matrix(model.flatten(), state0.q)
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
             projection_max_iter: int = 5) -> Trajectory:
    """Integrate ``model`` from ``state0`` with Moreau's scheme (spec §5.2).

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
        Prox sweep limit (spec §5.3: 1e4); Lemke pivot limit (default ``50 m``).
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
    h = float(h)
    fm = model.flatten()
    nu, nc = fm.n_u, model.n_contacts
    nb, nkv = model.n_bilateral, fm.kv_kind.shape[0]
    # Q, U per state; 6 contact arrays, LB, KV, RES and 4 integer arrays per step
    check_memory(n + 1, 8 * (2 * nu + 6 * nc + nb + nkv + 5 + (2 if projection else 0)))
    w = make_work(fm)
    Q = np.empty((n + 1, nu))
    U = np.empty((n + 1, nu))
    Q[0], U[0] = state0.q, state0.u
    z = np.zeros
    LN, LT, GAP, GN, GT, GNPRE = (z((n, nc)) for _ in range(6))
    LB, KV = z((n, nb)), z((n, nkv))
    RES = z(n)
    ITS, METH, STAT, NACT = (np.zeros(n, dtype=np.int64) for _ in range(4))
    PRES = z(n if projection else 1)
    PITS = np.zeros(n if projection else 1, dtype=np.int64)
    tau = z(nu)
    scheme_i = SCHEMES[scheme]
    stdep = bool(fm.ch_off.shape[0] > 0 or nkv > 0)
    mp = int(max_pivots) if max_pivots is not None else 50 * (nb + 4 * nc + 1)
    t0 = state0.t

    # the sensors are views of the work arrays, which at call time hold the previous step's
    # impulses, midpoint gaps and Kelvin-Voigt forces (updated in place: copy to keep them)
    sensors = Sensors(Lambda_N=w.warmN, Lambda_T=w.warmT, g_N=w.gaps, h=h,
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
            out = controller(t, qM, U[k], sensors)
            try:
                tau[:] = out
            except (ValueError, TypeError):
                raise ValueError(f"controller returned {np.shape(out)}, expected ({nu},)"
                                 ) from None
    else:
        ctrl, _cb = CTRL_NONE, None

    args_tail = (tau, Q, U, LN, LT, LB, GAP, GN, GT, GNPRE, KV, RES, ITS, METH, STAT, NACT,
                 PRES, PITS)
    proj_args = (projection, projection_tol, projection_max_iter)
    solver_i = COMPILED_SOLVERS.get(solver, SOLVER_EXTERNAL)
    with Ticker(COMPILE_MESSAGE, enabled=progress) as tk:
        _warm_up(fm, scheme_i, theta, stdep, solver_i, tol, max_iter, mp, bilateral_beta,
                 gap_tol, proj_args, state0, h, ctrl, law_kind, law_fp, law_ip)
    compile_s = tk.seconds
    ext = _external_solver(solver, tol) if solver_i == SOLVER_EXTERNAL else None
    batches = interrupt.Batches(n)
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
                t_s = time.perf_counter()
                last = run_steps(fm, w, done, k1, t0, h, scheme_i, theta, stdep, solver_i, tol,
                                 max_iter, mp, bilateral_beta, gap_tol, *proj_args, ctrl,
                                 law_kind, law_fp, law_ip, *args_tail)
                wall += time.perf_counter() - t_s
                batches.measured(k1 - done)
                bar.update(last)
                if last < k1:
                    stop = f"mass matrix not positive definite at step {last}"
                    n = last
                    break
                if last > 0 and STAT[last - 1] == 2:
                    stop = f"non-finite state after step {last - 1}"
                    n = last
                    break
                done = k1
    finally:
        _CONTROLLER_SLOT[0], _SOLVER_SLOT[0] = prev

    n_done = min(n, Q.shape[0] - 1)
    t = t0 + h * np.arange(n_done + 1)
    labels = model.contact_labels
    events = detect_events(t, LN[:n_done], GN[:n_done], GT[:n_done], GNPRE[:n_done], labels,
                           v_tol=slip_tol, impact_tol=impact_tol, gap=GAP[:n_done],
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
        "stopped_early": stop,
    }
    p_res = p_its = None
    if projection:
        p_res, p_its = PRES[:n_done], PITS[:n_done]
        meta.update({
            "projection_tol": projection_tol, "projection_max_iter": projection_max_iter,
            "projection_max_residual": float(p_res.max()) if n_done else 0.0,
            "projection_steps": int(np.count_nonzero(p_its)),
            "projection_unconverged_steps": int(np.count_nonzero(STAT[:n_done] == 4)),
        })
    try:
        import numba

        meta["numba"] = numba.__version__
    except ImportError:  # pragma: no cover
        pass
    meta.update(metadata or {})
    return Trajectory(t=t, q=Q[: n_done + 1], u=U[: n_done + 1], lambda_n=LN[:n_done],
                      lambda_t=LT[:n_done], gap=GAP[:n_done], gamma_n=GN[:n_done],
                      gamma_t=GT[:n_done], gamma_n_pre=GNPRE[:n_done], lambda_b=LB[:n_done],
                      kv_force=KV[:n_done], residual=RES[:n_done], iterations=ITS[:n_done],
                      method=METH[:n_done], status=STAT[:n_done], n_active=NACT[:n_done],
                      events=events, metadata=meta, contact_labels=labels, model=model,
                      projection_residual=p_res, projection_iterations=p_its)


def _warm_up(fm, scheme_i, theta, stdep, solver_i, tol, max_iter, mp, beta, gap_tol, proj_args,
             state0, h, ctrl, law_kind, law_fp, law_ip) -> None:
    """Compile / load the cached kernels on scratch arrays so that is not timed.

    Runs zero steps (``k0 = k1``), so no controller or Python solver is called.
    """
    w = make_work(fm)
    nu, nc = fm.n_u, fm.ct_kind.shape[0]
    nb = w.gB.shape[0]
    nkv = fm.kv_kind.shape[0]
    Q = np.zeros((2, nu))
    U = np.zeros((2, nu))
    Q[0], U[0] = state0.q, state0.u
    z = np.zeros
    run_steps(fm, w, 0, 0, state0.t, h, scheme_i, theta, stdep, solver_i, tol, max_iter, mp,
              beta, gap_tol, *proj_args, ctrl, law_kind, law_fp, law_ip, z(nu), Q, U, z((1, nc)),
              z((1, nc)), z((1, nb)), z((1, nc)), z((1, nc)), z((1, nc)), z((1, nc)),
              z((1, nkv)), z(1), *(np.zeros(1, dtype=np.int64) for _ in range(4)), z(1),
              np.zeros(1, dtype=np.int64))


def _external_solver(method: str, tol: float):
    """The Python hook for :func:`contact.solve` methods (info: iterations, status)."""
    import contact

    def hook(k, G, c, mu, nb, lam, xi, info):
        prob = contact.ContactProblem.planar(np.array(G), np.array(c), np.array(mu),
                                             n_bilateral=int(nb))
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
    ``[bilateral, normals, tangents]`` of the active contacts) and the indices of the
    active contacts, or ``(None, [])`` when nothing is active and there are no bilateral
    constraints. Built by the same compiled code as :func:`simulate` (actuation ``tau``).
    """
    import contact

    model.validate_state(state)
    _finite_pos("h", h)
    fm = model.flatten()
    w = make_work(fm)
    nu, nc = fm.n_u, fm.ct_kind.shape[0]
    nb, nkv = w.gB.shape[0], fm.kv_kind.shape[0]
    tau = np.zeros(nu) if tau is None else np.asarray(tau, dtype=float).copy()
    stdep = bool(fm.ch_off.shape[0] > 0 or nkv > 0)
    got: list = []

    def capture(k, G, c, mu, n_bil, lam, xi, info):
        got.append(contact.ContactProblem.planar(np.array(G), np.array(c), np.array(mu),
                                                 n_bilateral=int(n_bil)))
        lam[:] = 0.0

    Q = np.zeros((2, nu))
    U = np.zeros((2, nu))
    Q[0], U[0] = state.q, state.u
    z = np.zeros
    NACT = np.zeros(1, dtype=np.int64)
    prev = _SOLVER_SLOT[0]
    _SOLVER_SLOT[0] = capture
    try:
        last = run_steps(fm, w, 0, 1, state.t, float(h), SCHEMES[scheme], theta, stdep,
                         SOLVER_CAPTURE, 1e-9, 1, 1, bilateral_beta, gap_tol, False, 1e-10, 1,
                         CTRL_NONE, 0,
                         np.zeros(1), np.zeros(1, dtype=np.int64), tau, Q, U,
                         z((1, nc)), z((1, nc)), z((1, nb)), z((1, nc)), z((1, nc)),
                         z((1, nc)), z((1, nc)), z((1, nkv)), z(1),
                         np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64),
                         np.zeros(1, dtype=np.int64), NACT, z(1), np.zeros(1, dtype=np.int64))
    finally:
        _SOLVER_SLOT[0] = prev
    if last < 1:
        raise ValueError("mass matrix at the step's midpoint is not positive definite")
    if not got:
        return None, np.zeros(0, dtype=np.int64)
    return got[0], w.act[: int(NACT[0])].copy()
