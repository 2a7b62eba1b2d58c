"""``simulate(model, state0, ...) -> SpatialResult``: the spatial Moreau time-stepping loop.

Inputs are validated before any step (``ValueError`` naming the parameter; a stored trajectory above
:func:`nsmb.runlimits.memory_bound` is refused). The steps run in compiled batches of about 0.1 s
(:func:`nsmb.engine.run_steps`), between which a stop request (:mod:`nsmb.interrupt`) ends the
run with ``status = "interrupted by ..."``; a Python controller (the interface of
:mod:`nsmb.control.base`) is called once per step at the midpoint ``(t_M, q_M, u_A)`` through
``numba.objmode`` (zero-order hold). Solvers: ``"prox"`` (compiled
:func:`contact.kernels.prox_spatial`, default), ``"cholesky"`` (every step first by a direct
solve on its predicted active set, prox where that answer is not the solution) and the
:func:`contact.solve` methods that accept spatial problems, ``"clarabel"`` (Anitescu's
relaxation) and ``"clarabel-desaxce"``, called per step from Python on the same assembled
problem. ``"lemke"``, ``"osqp"`` and ``"osqp-desaxce"`` are planar-only in :mod:`contact` and
are refused.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from contact import ContactProblem
from contact import solve as contact_solve
from nsmb import engine, hooks, interrupt
from nsmb.control.base import Sensors
from nsmb.runlimits import check_memory
from nsmb.spatial import step as _step
from nsmb.spatial.model import SpatialModel, SpatialState
from nsmb.spatial.projection import make_proj_work

Array = NDArray[np.float64]

SPATIAL_SOLVERS = ("prox", "cholesky", "clarabel", "clarabel-desaxce")
PLANAR_ONLY_SOLVERS = ("lemke", "osqp", "osqp-desaxce")
METHOD_NAMES = {0: "none", 1: "prox", 2: "cholesky", 3: "external"}
#: ``projection_welds`` choices (indices: ``nsmb.spatial.projection.WELDS_CLOSE``, ``WELDS_HOLD``)
PROJECTION_WELDS = ("close", "hold")
#: default weld-stabilisation gain of the plain step: deadbeat at the midpoints,
#: ``g(q_M') = (1 − 2β) g(q_M) + O(h²) = O(h²)`` (docs/fixed-grasp.md, "Weld stabilisation β")
BETA_DEFAULT = 0.5


class StopSimulation(Exception):  # noqa: N818 (a signal, not an error)
    """Raised by a controller to end the run before the current step (e.g. divergence);
    the steps done so far are returned with ``status = "stopped at t=…: <message>"``."""


@dataclass
class SpatialResult:
    """Trajectory of a spatial run.

    ``q``, ``u``: ``(n+1, ·)`` states at ``t``; per-step rows (``n``): ``lambda_b``
    (6 per weld, impulses on the weld's frame ``b``), ``lambda_n`` / ``lambda_t``
    (``(n, n_c)`` / ``(n, n_c, 2)``), ``gap`` (at ``q_M``), ``gamma_n`` / ``gamma_t`` (contact
    velocities after the step), ``kv_force`` (N), ``drift`` (``(n, 2)``: closure error at the
    step's end, max over welds, m and rad), ``residual`` (natural-map residual of the step
    problem), ``iterations``, ``method`` (0 none, 1 prox, 2 Cholesky fallback, 3 external),
    ``step_status`` (0 ok, 1 unconverged, 2 non-finite, 3 mass matrix not SPD, 4 solved but
    the position projection missed its tolerance; a step the controller stopped is not part
    of the result). With ``projection=True``: ``projection_residual`` (``(n,)``, the
    projection's final residual per step, m / rad, 0 where nothing was projected) and
    ``projection_iterations`` (Newton corrections per step); both ``None`` when it is off.
    ``lambda_f`` (``(n, n_f)``): the impulses ``Λ_F`` (N m s) of the set-valued joint
    friction rows (:attr:`nsmb.spatial.SpatialModel.joint_coulomb`), one column per joint
    with ``τ_c > 0`` in velocity order; ``-Λ_F ∈ h τ_c Sign(u_E,i)`` (zero columns without
    such joints).
    """

    t: Array
    q: Array
    u: Array
    lambda_b: Array
    lambda_n: Array
    lambda_t: Array
    gap: Array
    gamma_n: Array
    gamma_t: Array
    kv_force: Array
    drift: Array
    residual: Array
    iterations: NDArray[np.int64]
    method: NDArray[np.int64]
    step_status: NDArray[np.int64]
    n_active: NDArray[np.int64]
    status: str = "ok"
    loop_wall_s: float = 0.0
    meta: dict = field(default_factory=dict)
    projection_residual: Array | None = None
    projection_iterations: NDArray[np.int64] | None = None
    lambda_f: Array | None = None

    @property
    def steps(self) -> int:
        return int(self.residual.shape[0])

    @property
    def unconverged_steps(self) -> int:
        return int(np.count_nonzero(self.step_status != 0))

    @property
    def projection_unconverged_steps(self) -> int:
        """Steps flagged ``4`` (projection missed its tolerance); 0 when it is off."""
        return int(np.count_nonzero(self.step_status == engine.STATUS_PROJECTION))

    @property
    def us_per_step(self) -> float:
        return 1e6 * self.loop_wall_s / max(self.steps, 1)


def _positive(name: str, v: Any, *, allow_zero: bool = False) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise ValueError(f"{name} must be a finite number {'>=' if allow_zero else '>'} 0, "
                         f"got {v!r}")
    return x


def check_solver(solver: Any) -> str:
    """The name of a solver the spatial step supports; ``ValueError`` otherwise."""
    if solver in PLANAR_ONLY_SOLVERS:
        raise ValueError(f"solver {solver!r} is planar-only in contact (dim = 2); spatial "
                         f"problems (dim = 3) accept {SPATIAL_SOLVERS}")
    if solver not in SPATIAL_SOLVERS:
        raise ValueError(f"solver must be one of {SPATIAL_SOLVERS}, got {solver!r}")
    return str(solver)


def check_state(model: SpatialModel, state0: SpatialState) -> tuple[Array, Array]:
    """Validated float copies of ``(q, u)`` (shapes, finiteness, unit quaternions)."""
    if not isinstance(state0, SpatialState):
        raise ValueError(f"state0 must be a SpatialState, got {type(state0).__name__}")
    q = np.array(state0.q, dtype=float).reshape(-1)
    u = np.array(state0.u, dtype=float).reshape(-1)
    if q.shape != (model.n_q,) or not np.all(np.isfinite(q)):
        raise ValueError(f"state0.q must be finite with shape ({model.n_q},), got {q.shape}")
    if u.shape != (model.n_u,) or not np.all(np.isfinite(u)):
        raise ValueError(f"state0.u must be finite with shape ({model.n_u},), got {u.shape}")
    for i, (qs, _) in enumerate(model.layout()["bodies"]):
        nq = float(np.linalg.norm(q[qs.start + 3:qs.stop]))
        if abs(nq - 1.0) > 1e-9:
            raise ValueError(f"state0.q: quaternion of body {i} has norm {nq}, expected 1")
    return q, u


def simulate(model: SpatialModel, state0: SpatialState, *, h: float, t_final: float,
             controller: Any = None, tau: Array | None = None, solver: str = "prox",
             tol: float = 1e-9, max_iter: int = 10_000, beta: float | None = None,
             gap_tol: float = 1e-9, projection: bool = False, projection_tol: float = 1e-10,
             projection_max_iter: int = 5, projection_welds: str = "close",
             law: _step.CompiledLaw | None = None) -> SpatialResult:
    """Integrate ``model`` from ``state0`` with the spatial midpoint Moreau step.

    Parameters
    ----------
    model : SpatialModel
    state0 : SpatialState
    h, t_final : float
        Step and duration (s); ``round(t_final / h)`` steps.
    controller : Controller, optional
        Called once per step as ``controller(t_M, q_M, u_A, sensors)`` (zero-order hold);
        ``sensors`` carries the previous step's impulses (``Lambda_N``, ``Lambda_T`` (n_c, 2),
        ``extra["Lambda_B"]``), the gaps and ``extra["kv_force"]``.
    tau : array_like (n_u,), optional
        Constant generalized actuation when there is no controller.
    solver : {"prox", "cholesky", "clarabel", "clarabel-desaxce"}
        ``"cholesky"``: every step is first solved exactly by Cholesky on its predicted active
        set (welds; active contacts closed and sticking, or with ``Λ_T = 0`` when all are
        frictionless), kept when the impulses lie in the cones and the natural-map residual
        is within the tolerance, otherwise solved by prox (not a :func:`contact.solve`
        method: an engine choice for closed chains; :func:`nsmb.spatial.step.direct_solve`).
        Steps with joint friction rows (:attr:`SpatialModel.joint_coulomb`) are solved by
        the box-aware prox with either compiled choice.
    tol : float
        Natural-map residual tolerance of every step problem (thesis: 1e-9).
    max_iter : int
        Prox sweep budget per step.
    beta : float, optional
        Drift-stabilisation gain of the bilateral rows, in ``[0, 1]``: the weld error
        propagates from midpoint to midpoint as ``g(q_M') = (1 − 2β) g(q_M) + O(h²)``
        (:mod:`nsmb.spatial.step`). Default: 1/2, deadbeat at the midpoints; β = 1
        zeroes the first-order prediction at ``q_E`` but leaves an
        undamped alternating mode ``g(q_M') = −g(q_M)``, fed by every tolerance-limited solve
        and rectified by a rigid contact in the loop (docs/fixed-grasp.md, "Weld
        stabilisation β"). 0 when ``projection`` closes the welds
        (``projection_welds="close"``): the projection holds them at position level.
    gap_tol : float
        Point contacts with ``g_N(q_M) <= gap_tol`` are active.
    projection : bool
        Position projection after each step (:mod:`nsmb.spatial.projection`): welds closed at
        ``q_E``, loaded rigid contacts closed and the other active ones pushed out at the next
        midpoint; velocities untouched. Off (default): every operation is the plain step's.
    projection_tol : float
        Its tolerance: weld errors (m, rad) and gaps (m), ``> 0``.
    projection_max_iter : int
        Newton passes per step (``>= 1``); a step that misses ``projection_tol`` gets
        ``step_status = 4``.
    projection_welds : {"close", "hold"}
        ``"close"``: welds closed at position level at ``q_E`` (their errors ≤
        ``projection_tol``); ``"hold"``: held to first order while contacts are projected
        (the β-term keeps their drift; energy-consistent, see :mod:`nsmb.spatial.projection`).
    law : CompiledLaw, optional
        A compiled control law evaluated inside the loop instead of a Python ``controller``
        (same arguments ``(t_M, q_M, u_A)``, zero-order hold; no interpreter per step), e.g.
        the fixed grasp's cascade (:func:`nsmb.control.cascade_law.cascade_law`) or FT-HIC
        (:func:`nsmb.control.fthic_law.fthic_law`). When
        it returns more than its threshold the run ends with ``status = "stopped at t=…"``.
    """
    if not isinstance(model, SpatialModel):
        raise ValueError(f"model must be a SpatialModel, got {type(model).__name__}")
    q0, u0 = check_state(model, state0)
    h = _positive("h", h)
    t_final = _positive("t_final", t_final, allow_zero=True)
    tol = _positive("tol", tol)
    solver = check_solver(solver)
    if isinstance(max_iter, bool) or not isinstance(max_iter, int | np.integer) or max_iter < 1:
        raise ValueError(f"max_iter must be a positive integer, got {max_iter!r}")
    if beta is not None:
        beta = _positive("beta", beta, allow_zero=True)
        if beta > 1.0:
            raise ValueError(f"beta must be in [0, 1], got {beta!r}")
    try:
        gap_tol = float(gap_tol)
    except (TypeError, ValueError):
        raise ValueError(f"gap_tol must be a number, got {gap_tol!r}") from None
    if not math.isfinite(gap_tol):
        raise ValueError(f"gap_tol must be finite, got {gap_tol!r}")
    if not isinstance(projection, bool | np.bool_):
        raise ValueError(f"projection must be a bool, got {projection!r}")
    projection = bool(projection)
    projection_tol = _positive("projection_tol", projection_tol)
    if (isinstance(projection_max_iter, bool)
            or not isinstance(projection_max_iter, int | np.integer) or projection_max_iter < 1):
        raise ValueError(f"projection_max_iter must be a positive integer, got "
                         f"{projection_max_iter!r}")
    if projection_welds not in PROJECTION_WELDS:
        raise ValueError(f"projection_welds must be one of {PROJECTION_WELDS}, got "
                         f"{projection_welds!r}")
    if beta is None:
        beta = 0.0 if projection and projection_welds == "close" else BETA_DEFAULT
    if controller is not None and not callable(controller):
        raise ValueError(f"controller must be callable, got {type(controller).__name__}")
    if law is not None:
        if not isinstance(law, _step.CompiledLaw) or law.kind not in (engine.LAW_CASCADE,
                                                                 engine.LAW_FTHIC):
            raise ValueError(f"law must be a CompiledLaw of a known kind, got {law!r:.80}")
        if controller is not None or tau is not None:
            raise ValueError("law and controller/tau are exclusive; give one")
    nu = model.n_u
    tau_arr = np.zeros(nu)
    if tau is not None:
        if controller is not None:
            raise ValueError("tau and controller are exclusive; give one")
        t_ = np.array(tau, dtype=float).reshape(-1)
        if t_.shape != (nu,) or not np.all(np.isfinite(t_)):
            raise ValueError(f"tau must be finite with shape ({nu},), got {t_.shape}")
        tau_arr[:] = t_
    n = int(round(t_final / h))
    nb, nc, nkv = model.n_bilateral, len(model.contacts), len(model.kelvin_voigt)
    nfr = model.n_joint_friction
    check_memory(n + 1, 8 * (model.n_q + nu + nb + 9 * nc + nkv + nfr + 7
                             + (2 if projection else 0)), decimates=False)
    fl = model.flatten()
    w = _step.make_work(fl)
    pw = make_proj_work(fl, projection)
    z = np.zeros
    Q, U = z((n + 1, model.n_q)), z((n + 1, nu))
    Q[0], U[0] = q0, u0
    n_p = n if projection else 1
    records = engine.Records(
        Q, U, GNPRE=None, LB=z((n, nb)), LN=z((n, nc)), LT=z((n, nc, 2)), GAP=z((n, nc)),
        GN=z((n, nc)), GT=z((n, nc, 2)), KV=z((n, nkv)), DRIFT=z((n, 2)), RES=z(n),
        ITS=np.zeros(n, np.int64), METH=np.zeros(n, np.int64), STAT=np.zeros(n, np.int64),
        NACT=np.zeros(n, np.int64), PRES=z(n_p), PITS=np.zeros(n_p, np.int64),
        LF=z((n, nfr)))
    t0 = float(state0.t)
    stop = np.zeros(1, dtype=np.int64)
    stop_msg: list[str] = []
    cb = None
    if controller is not None:
        if hasattr(controller, "reset"):
            controller.reset()
        sensors = Sensors(Lambda_N=w.warmN, Lambda_T=w.warmT, g_N=w.gaps, h=h,
                          extra={"Lambda_B": w.warmB, "kv_force": w.kv_f,
                                 "Lambda_F": w.warmF})
        qM = w.qM

        def cb(k: int, t: float) -> None:
            try:
                out = controller(t, qM, U[k], sensors)
            except StopSimulation as exc:
                stop[0] = 1
                stop_msg.append(f"stopped at t={t0 + k * h:.6g}: {exc}")
                return
            try:
                tau_arr[:] = out
            except (ValueError, TypeError):
                raise ValueError(f"controller returned shape {np.shape(out)}, expected "
                                 f"({nu},)") from None

    ext = None
    if solver not in ("prox", "cholesky"):
        def ext(k, G, c, mu, nb_, lam, xi, info, box=None):
            prob = ContactProblem(np.array(G), np.array(c), np.array(mu), n_bilateral=int(nb_),
                                  dim=3, box_bound=np.zeros(0) if box is None else np.array(box))
            sol = contact_solve(prob, method=solver, tol=tol, warm_start=np.array(lam),
                                tol_kind="absolute")  # the engine's criterion
            lam[:] = sol.impulse
            xi[:] = sol.velocity
            info[0] = sol.iterations
            info[1] = 0.0 if sol.success else 1.0

    prev = (hooks.CONTROLLER_SLOT[0], hooks.SOLVER_SLOT[0])
    hooks.CONTROLLER_SLOT[0], hooks.SOLVER_SLOT[0] = cb, ext
    solver_i = {"prox": engine.SOLVER_PROX, "cholesky": engine.SOLVER_CHOLESKY}.get(
        solver, engine.SOLVER_EXTERNAL)
    opts = engine.StepOptions(h=h, solver=solver_i, tol=tol, max_iter=max_iter, beta=beta,
                              gap_tol=gap_tol, proj=projection, proj_tol=projection_tol,
                              proj_iter=projection_max_iter,
                              proj_welds=PROJECTION_WELDS.index(projection_welds))
    mode = (engine.CTRL_PYTHON if cb is not None else
            engine.CTRL_COMPILED if law is not None else engine.CTRL_NONE)
    ctrl = engine.StepControl(mode=mode, tau=tau_arr, stop=stop,
                              law=engine.LAW_NONE if law is None else law.kind,
                              data=None if law is None else law.data)
    try:
        # zero-step call first: loads/compiles the kernel outside the timed loop (compile_s)
        c0 = time.perf_counter()
        engine.run_steps(fl, w, opts, records, 0, 0, t0, ctrl, pw=pw)
        compile_s = time.perf_counter() - c0
        batches = interrupt.Batches(n)
        done = last = 0
        wall = 0.0
        interrupted = None
        with interrupt.armed():
            while done < n:
                if interrupt.requested() is not None:
                    interrupted = f"{interrupt.reason()} after step {done}"
                    break
                k1 = batches.next(done)
                t_s = time.perf_counter()
                last = engine.run_steps(fl, w, opts, records, done, k1, t0, ctrl, pw=pw)
                wall += time.perf_counter() - t_s
                batches.measured(k1 - done)
                if last < k1:
                    break
                done = k1
    finally:
        hooks.CONTROLLER_SLOT[0], hooks.SOLVER_SLOT[0] = prev
    status = "ok"
    if interrupted is not None:
        status = interrupted
    elif last < n:
        code = int(records.STAT[last])
        if code == engine.STATUS_STOPPED and law is not None:
            stop_msg.append(f"stopped at t={t0 + last * h:.6g}: the compiled law returned "
                            f"{float(law.data.out[0]):.3g}")
        status = (stop_msg[0] if code == engine.STATUS_STOPPED and stop_msg else
                  f"mass matrix not positive definite at step {last}" if code == 3 else
                  f"non-finite state at step {last - 1}")
    m = last if last < n else n
    cut = {k: v[:m] for k, v in records._asdict().items() if v is not None}
    return SpatialResult(
        t=t0 + h * np.arange(m + 1), q=Q[: m + 1], u=U[: m + 1], lambda_b=cut["LB"],
        lambda_n=cut["LN"], lambda_t=cut["LT"], gap=cut["GAP"], gamma_n=cut["GN"],
        gamma_t=cut["GT"], kv_force=cut["KV"], drift=cut["DRIFT"], residual=cut["RES"],
        iterations=cut["ITS"], method=cut["METH"], step_status=cut["STAT"],
        n_active=cut["NACT"], status=status, loop_wall_s=wall,
        projection_residual=cut["PRES"] if projection else None,
        projection_iterations=cut["PITS"] if projection else None, lambda_f=cut["LF"],
        meta={"model": model.name, "h": h, "t_final": t_final, "solver": solver, "tol": tol,
              "compile_s": compile_s,
              "max_iter": int(max_iter), "beta": beta, "gap_tol": gap_tol,
              "projection": projection,
              **({"projection_tol": projection_tol, "projection_welds": projection_welds,
                  "projection_max_iter": int(projection_max_iter),
                  "projection_max_residual": float(cut["PRES"].max(initial=0.0)),
                  "projection_steps": int(np.count_nonzero(cut["PITS"])),
                  "projection_unconverged_steps": int(np.count_nonzero(
                      cut["STAT"] == engine.STATUS_PROJECTION))} if projection else {}),
              "controller": (type(controller).__name__ if controller is not None else
                             f"compiled law {law.kind}" if law is not None else None)},
    )
