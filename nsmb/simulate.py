"""``simulate(model, state0, ...) -> Trajectory``: the Moreau time-stepping loop.

Input is validated before any step (``ValueError`` naming the parameter). Without a Python
controller all steps run inside one compiled call (:func:`nsmb.stepping.run_steps`, chunked
only for the progress bar); with a controller the compiled loop calls it once per step at the
midpoint ``(t_M, q_M, u_A)`` (zero-order hold, spec §11 #13) through ``numba.objmode``.
Solvers ``"prox"`` (default) and ``"lemke"`` run compiled, each with the other as fallback;
any other :func:`contact.solve` method (e.g. ``"osqp"``, ``"clarabel"``) runs through a
Python loop around the same compiled assembly.
"""

from __future__ import annotations

import math
import platform
import time
from typing import Any

import numpy as np

from nsmb import __version__
from nsmb.control.base import Sensors
from nsmb.events import detect_events
from nsmb.forces import mass_factor, mass_matrix
from nsmb.model import Model, State
from nsmb.progress import ProgressBar
from nsmb.stepping import (
    _CONTROLLER_SLOT,
    METHOD_EXTERNAL,
    SCHEME_MIDPOINT,
    SCHEME_THETA,
    SOLVER_LEMKE,
    SOLVER_PROX,
    STATUS_OK,
    STATUS_UNCONVERGED,
    make_work,
    run_steps,
    step_assemble,
    step_finish,
)
from nsmb.trajectory import Trajectory

COMPILED_SOLVERS = {"prox": SOLVER_PROX, "lemke": SOLVER_LEMKE}
EXTERNAL_SOLVERS = ("osqp", "clarabel")
SCHEMES = {"midpoint": SCHEME_MIDPOINT, "theta": SCHEME_THETA}


def _finite_pos(name: str, v: Any) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {v!r}") from None
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
    return x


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
    if controller is not None and not (callable(controller) and hasattr(controller, "reset")):
        raise ValueError("controller must have reset() and __call__(t, q, u, sensors), got "
                         f"{type(controller).__name__}")
    model.validate_state(state0)
    fm = model.flatten()
    w = make_work(fm)
    mass_matrix(fm, state0.q, w.M, w.s)
    if not (np.allclose(w.M, w.M.T) and mass_factor(fm, w.M, w.L)):
        raise ValueError(f"mass matrix M(q0) is not symmetric positive definite: "
                         f"eigenvalues {np.linalg.eigvalsh(0.5 * (w.M + w.M.T)).tolist()}")
    # number of steps: t_final rounded to the step grid
    n = int(math.floor(tf / h + 1e-9))
    if abs(n * h - tf) > 1e-9 * max(1.0, tf):
        n = int(math.ceil(tf / h - 1e-9))
    return n


def simulate(model: Model, state0: State, *, h: float, t_final: float,
             controller: Any = None, solver: str = "prox", tol: float = 1e-9,
             max_iter: int = 10_000, max_pivots: int | None = None,
             scheme: str = "midpoint", theta: float = 0.5, bilateral_beta: float = 1.0,
             progress: bool = False, metadata: dict | None = None,
             slip_tol: float = 1e-6, impact_tol: float = 1e-6) -> Trajectory:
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
        the midpoint and held (ZOH); ``sensors`` is a :class:`nsmb.control.base.Sensors`
        with the previous step's impulses and gaps (``extra``: ``Lambda_B``, ``kv_force``).
    solver : {"prox", "lemke", "osqp", "clarabel"}
        Per-step solver (prox/lemke compiled, each falling back to the other).
    tol : float
        Solver tolerance (thesis: 1e-9, §3.4.2).
    max_iter, max_pivots : int
        Prox sweep limit (spec §5.3: 1e4); Lemke pivot limit (default ``50 m``).
    scheme : {"midpoint", "theta"}
        Moreau midpoint (normative) or Moreau–Jean θ-method.
    theta : float
        θ of the θ-method, in (0, 1].
    bilateral_beta : float
        Position-drift correction of bilateral constraints (0 = pure velocity level).
    progress : bool
        Show a progress bar on stderr.
    metadata : dict, optional
        Extra metadata (problem name, parameters) merged into ``Trajectory.metadata``.
    slip_tol, impact_tol : float
        Thresholds of the event log (:func:`nsmb.events.detect_events`).

    Returns
    -------
    Trajectory
    """
    n = _check_inputs(model, state0, h, t_final, solver, tol, scheme, theta, controller)
    h = float(h)
    fm = model.flatten()
    w = make_work(fm)
    nu, nc = fm.n_u, model.n_contacts
    nb, nkv = model.n_bilateral, fm.kv_kind.shape[0]
    Q = np.empty((n + 1, nu))
    U = np.empty((n + 1, nu))
    Q[0], U[0] = state0.q, state0.u
    z = np.zeros
    LN, LT, GAP, GN, GT, GNPRE = (z((n, nc)) for _ in range(6))
    LB, KV = z((n, nb)), z((n, nkv))
    RES = z(n)
    ITS, METH, STAT, NACT = (np.zeros(n, dtype=np.int64) for _ in range(4))
    tau = z(nu)
    scheme_i = SCHEMES[scheme]
    stdep = bool(fm.ch_off.shape[0] > 0 or nkv > 0)
    mp = int(max_pivots) if max_pivots is not None else 50 * (nb + 4 * nc + 1)
    t0 = state0.t

    sensors = Sensors(Lambda_N=z(nc), Lambda_T=z(nc), g_N=z(nc), h=h,
                      extra={"Lambda_B": z(nb), "kv_force": z(nkv)})
    if controller is not None:
        controller.reset()

        def _cb(k: int, t: float, q: np.ndarray, u: np.ndarray, tau_out: np.ndarray) -> None:
            if k > 0:
                sensors.Lambda_N = LN[k - 1]
                sensors.Lambda_T = LT[k - 1]
                sensors.g_N = GAP[k - 1]
                sensors.extra["Lambda_B"] = LB[k - 1]
                sensors.extra["kv_force"] = KV[k - 1]
            out = np.asarray(controller(t, q.copy(), u.copy(), sensors), dtype=float)
            if out.shape != (nu,):
                raise ValueError(f"controller returned shape {out.shape}, expected ({nu},)")
            tau_out[:] = out
    else:
        _cb = None

    args_tail = (tau, Q, U, LN, LT, LB, GAP, GN, GT, GNPRE, KV, RES, ITS, METH, STAT, NACT)
    compile_s = 0.0
    if solver in COMPILED_SOLVERS:
        # warm-up on a scratch copy so compilation / cache loading is not timed
        tc = time.perf_counter()
        _warm_up(fm, scheme_i, theta, stdep, COMPILED_SOLVERS[solver], tol, max_iter, mp,
                 bilateral_beta, state0, h)
        compile_s = time.perf_counter() - tc
    chunk = n if not progress else max(1, min(n, 20_000))
    done = 0
    wall = 0.0
    stop = None
    prev_slot = _CONTROLLER_SLOT[0]
    _CONTROLLER_SLOT[0] = _cb
    try:
        with ProgressBar(n, enabled=progress) as bar:
            while done < n:
                k1 = min(n, done + chunk)
                t_s = time.perf_counter()
                if solver in COMPILED_SOLVERS:
                    last = run_steps(fm, w, done, k1, t0, h, scheme_i, theta, stdep,
                                     COMPILED_SOLVERS[solver], tol, max_iter, mp,
                                     bilateral_beta, _cb is not None, *args_tail)
                else:
                    last = _run_external(fm, w, done, k1, t0, h, scheme_i, theta, stdep,
                                         solver, tol, bilateral_beta, _cb, *args_tail)
                wall += time.perf_counter() - t_s
                bar.update(k1)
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
        _CONTROLLER_SLOT[0] = prev_slot

    n_done = min(n, Q.shape[0] - 1)
    t = t0 + h * np.arange(n_done + 1)
    labels = model.contact_labels
    events = detect_events(t, LN[:n_done], GN[:n_done], GT[:n_done], GNPRE[:n_done], labels,
                           v_tol=slip_tol, impact_tol=impact_tol)
    meta = {
        "model": model.name, "h": h, "t_final": float(t_final), "t0": t0, "steps": n_done,
        "scheme": scheme, "theta": theta, "solver": solver, "tol": tol,
        "max_iter": max_iter, "bilateral_beta": bilateral_beta,
        "controller": type(controller).__name__ if controller is not None else None,
        "loop_wall_s": wall, "us_per_step": 1e6 * wall / max(n_done, 1),
        "compile_s": compile_s, "nsmb_version": __version__, "numpy": np.__version__,
        "python": platform.python_version(), "n_contacts": nc, "n_bilateral": nb,
        "stopped_early": stop,
    }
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
                      events=events, metadata=meta, contact_labels=labels, model=model)


def _warm_up(fm, scheme_i, theta, stdep, solver_i, tol, max_iter, mp, beta, state0, h) -> None:
    """Run one step on scratch arrays so numba compiles / loads its cache before timing."""
    w = make_work(fm)
    nu, nc = fm.n_u, fm.ct_kind.shape[0]
    nb = w.gB.shape[0]
    nkv = fm.kv_kind.shape[0]
    Q = np.zeros((2, nu))
    U = np.zeros((2, nu))
    Q[0], U[0] = state0.q, state0.u
    z = np.zeros
    run_steps(fm, w, 0, 1, state0.t, h, scheme_i, theta, stdep, solver_i, tol, max_iter, mp,
              beta, False, z(nu), Q, U, z((1, nc)), z((1, nc)), z((1, nb)), z((1, nc)),
              z((1, nc)), z((1, nc)), z((1, nc)), z((1, nkv)), z(1),
              *(np.zeros(1, dtype=np.int64) for _ in range(4)))


def _run_external(fm, w, k0, k1, t0, h, scheme_i, theta, stdep, solver, tol, beta, cb,
                  tau, Q, U, LN, LT, LB, GAP, GN, GT, GNPRE, KV, RES, ITS, METH, STAT,
                  NACT) -> int:
    """Python loop: compiled assembly, :func:`contact.solve`, compiled update."""
    import contact
    from contact.kernels import natural_map_residual_planar

    nb = w.gB.shape[0]
    for k in range(k0, k1):
        t_A = t0 + k * h
        if cb is not None:
            cb(k, t_A + 0.5 * h, Q[k] + 0.5 * h * U[k], U[k], tau)
        m, na, ok = step_assemble(fm, w, t_A, Q[k], U[k], tau, h, scheme_i, theta, stdep,
                                  beta)
        if not ok:
            STAT[k] = 3
            return k
        if m > 0:
            G = w.Gbuf[: m * m].reshape(m, m).copy()
            prob = contact.ContactProblem.planar(G, w.c[:m].copy(), w.mu_a[:na].copy(),
                                                 n_bilateral=nb)
            sol = contact.solve(prob, method=solver, tol=tol, warm_start=w.lam[:m].copy())
            w.lam[:m] = sol.impulse
            res = natural_map_residual_planar(G, w.c[:m], w.mu_a[:na], nb, w.lam[:m],
                                              w.xi[:m])
            METH[k] = METHOD_EXTERNAL
            ITS[k] = int(sol.iterations)
            RES[k] = res
            STAT[k] = STATUS_OK if (sol.success and res <= max(tol, 1e-8)) \
                else STATUS_UNCONVERGED
        step_finish(fm, w, Q[k], U[k], m, na, h, scheme_i, theta, Q[k + 1], U[k + 1])
        NACT[k] = na
        LN[k] = w.warmN
        LT[k] = w.warmT
        GAP[k] = w.gaps
        GN[k] = w.WN @ U[k + 1]
        GT[k] = w.WT @ U[k + 1]
        GNPRE[k] = w.WN @ U[k]
        LB[k] = w.warmB
        KV[k] = w.kv_f
    return k1


def step_problem(model: Model, state: State, h: float, *, tau: np.ndarray | None = None,
                 scheme: str = "midpoint", theta: float = 0.5, bilateral_beta: float = 1.0):
    """The per-step contact problem of the step starting at ``state`` (for fixtures).

    Returns ``(problem, active)``: a :class:`contact.ContactProblem` (unknowns
    ``[bilateral, normals, tangents]`` of the active contacts) and the indices of the
    active contacts; ``problem`` is ``None`` when no contact is active and there are no
    bilateral constraints. Warm start: zero.
    """
    import contact

    model.validate_state(state)
    _finite_pos("h", h)
    fm = model.flatten()
    w = make_work(fm)
    tau = np.zeros(fm.n_u) if tau is None else np.asarray(tau, dtype=float)
    stdep = bool(fm.ch_off.shape[0] > 0 or fm.kv_kind.shape[0] > 0)
    m, na, ok = step_assemble(fm, w, state.t, state.q, state.u, tau, float(h),
                              SCHEMES[scheme], theta, stdep, bilateral_beta)
    if not ok:
        raise ValueError("mass matrix at the step's midpoint is not positive definite")
    if m == 0:
        return None, np.zeros(0, dtype=np.int64)
    G = w.Gbuf[: m * m].reshape(m, m).copy()
    prob = contact.ContactProblem.planar(G, w.c[:m].copy(), w.mu_a[:na].copy(),
                                         n_bilateral=w.gB.shape[0])
    return prob, w.act[:na].copy()
