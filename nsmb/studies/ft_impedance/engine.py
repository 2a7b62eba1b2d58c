"""The Puma + wall closed loop on the engine's spatial Moreau step (:func:`nsmb.spatial.simulate`).

The arm is one :class:`~nsmb.robots.SerialChain` of a :class:`nsmb.spatial.SpatialModel`; the
wall (2.34) is a :class:`nsmb.spatial.KelvinVoigtContact` of radius 0 at the tool-frame
origin against the plane ``n·p + a4 = 0`` (stiffness ``k_e``, the wall's damper, which
never pulls). Each midpoint step evaluates the controller once at ``(t_M, q_M, u_A)`` and
holds it; the wall force enters at ``(q_M, u_A)``. The controller's sensor reports that
same force, ``F_e = [k_e min(h(q_M), 0) n; 0]``, so the ``Jᵀ F_e`` feed-forward of (2.45)
cancels the wall exactly.

The controller runs in one of two ways, the same law on the same step:

* ``law=True`` (the studies' default, ``loop=engine``): the compiled law
  :func:`nsmb.control.fthic_law.fthic_law` in the loop's law slot
  (:data:`nsmb.engine.LAW_FTHIC`), no Python per step;
* ``law=False`` (``loop=spatial``): the :class:`~nsmb.control.ft_impedance.
  HybridImpedanceController` object through the engine's Python controller hook, the
  readable twin the tests compare the compiled law with.

Joint friction: a smooth (``tanh``) map stays an explicit force at ``u_A``. The thesis's
set-valued Coulomb friction (:class:`~nsmb.robots.friction.JointFriction` with
``smoothing = 0``) becomes the model's box rows (:attr:`nsmb.spatial.SpatialModel.
joint_coulomb`, ``τ_c = τ_cou1``: ``-Λ_F ∈ h τ_c Sign(θ̇_E)`` per joint, solved with the
wall force in each step's problem), and its viscous term ``τ_visc θ̇`` and asymmetric
offset ``τ_cou2`` (thesis form, acting at rest too) stay explicit forces at ``(q_M, u_A)``.
The viscous term is small on the step's scale: ``h τ_visc / M_ii <= 6e-4`` for the Puma at
``h = 0.5`` ms, far inside the explicit step's stability bound 2.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb import engine
from nsmb.control.base import Sensors
from nsmb.control.ft_impedance import HybridImpedanceController
from nsmb.control.fthic_law import (
    _FD,
    _QD,
    _RD,
    FTHICLaw,
    close_row,
    reference_table,
)
from nsmb.robots import SerialChain
from nsmb.robots.dynamics import fk, jacobian, jdot_qdot
from nsmb.spatial import simulate
from nsmb.spatial.step import CompiledLaw
from nsmb.studies.ft_impedance.arm import CompliantWall
from nsmb.studies.ft_impedance.result import ArmRun, xi_tilde_of

Array = NDArray[np.float64]

__all__ = ["check_run_args", "fthic_data", "set_valued", "simulate_arm_engine",
           "spatial_model"]


def set_valued(chain: SerialChain) -> bool:
    """True when the chain's joint friction has exact (set-valued) Coulomb terms:
    ``smoothing = 0`` and some ``τ_cou1 > 0``."""
    fr = chain.friction
    return fr is not None and fr.smoothing == 0.0 and bool(np.any(fr.coulomb > 0.0))


def spatial_model(chain: SerialChain, wall: CompliantWall):
    """The arm and the wall as a :class:`nsmb.spatial.SpatialModel`.

    Set-valued joint Coulomb friction (:func:`set_valued`) becomes the model's
    ``joint_coulomb`` box rows with ``τ_c = τ_cou1``; the chain keeps the rest of its
    :class:`~nsmb.robots.friction.JointFriction` (viscous and, in the thesis form, the
    constant offset) as an explicit force. Smooth friction stays an explicit force.

    Raises
    ------
    ValueError
        Set-valued friction in Corke's form (``offset_at_rest=False``: its offset is
        itself set-valued at rest).
    """
    from nsmb.robots.friction import JointFriction
    from nsmb.spatial import Frame, KelvinVoigtContact, SpatialModel

    kv = KelvinVoigtContact(Frame.chain(0), 0.0, -wall.a4 * wall.n_vec, wall.n_vec,
                            stiffness=wall.k_e, damping=wall.damping, clamp=True, name="wall")
    joint_coulomb: tuple = ()
    if set_valued(chain):
        fr = chain.friction
        if not fr.offset_at_rest:
            raise ValueError("set-valued friction is supported in the thesis form only "
                             "(offset_at_rest=True); use smoothing > 0 for Corke's variant")
        joint_coulomb = (tuple(float(x) for x in fr.coulomb),)
        chain = chain.replace(friction=JointFriction(fr.viscous, np.zeros(chain.n),
                                                     fr.offset, 0.0, True))
    return SpatialModel(chains=(chain,), kelvin_voigt=(kv,), gravity=chain.gravity,
                        name=f"{chain.name}+wall", joint_coulomb=joint_coulomb)


def check_run_args(chain: SerialChain, q0: ArrayLike, u0: ArrayLike | None, *, t_final: float,
                   h: float) -> tuple[Array, Array]:
    """Validated float64 copies ``(q0, u0)`` (``u0`` defaults to zeros).

    Raises
    ------
    ValueError
        Naming the offending parameter (``t_final``, ``h``, ``q0``/``u0`` shape or values).
    """
    for name, v in (("t_final", t_final), ("h", h)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0, got {v}")
    n = chain.n
    q = np.array(q0, dtype=np.float64)
    u = np.zeros(n) if u0 is None else np.array(u0, dtype=np.float64)
    if q.shape != (n,) or u.shape != (n,):
        raise ValueError(f"q0 and u0 must have shape ({n},), got {q.shape}, {u.shape}")
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(u))):
        raise ValueError(f"q0 and u0 must be finite, got {q}, {u}")
    return q, u


def _midpoints(n: int, h: float) -> Array:
    """``t_k + h/2`` exactly as the loop forms it (``t0 + k h`` then ``+ h/2``, ``t0 = 0``)."""
    return (0.0 + np.arange(n) * h) + 0.5 * h


def fthic_data(chain: SerialChain, wall: CompliantWall, controller: HybridImpedanceController,
               *, n: int, h: float) -> FTHICLaw:
    """The :class:`~nsmb.control.fthic_law.FTHICLaw` of ``controller`` for an ``n``-step run
    against ``wall`` (its references tabulated at the midpoints ``t_k + h/2``).

    Raises
    ------
    ValueError
        The controller compensates friction (the law has ``τ̂_f = 0``), or its model does not
        share the plant's kinematics and armature.
    """
    model: SerialChain = controller.model.chain
    if getattr(controller.model, "compensate_friction", False):
        raise ValueError("the compiled FT-HIC law supports uncompensated friction only "
                         "(controller.model.compensate_friction must be False)")
    same = np.array_equal
    if not (same(model.joints, chain.joints) and same(model.base, chain.base)
            and same(model.tool, chain.tool) and same(model.armature, chain.armature)):
        raise ValueError("controller model and plant must share kinematics and armature")
    nj = chain.n
    tau_max = np.full(nj, np.inf) if controller.tau_max is None else controller.tau_max
    q_e0 = controller.q_e0 if controller.q_e0 is not None else np.array([1.0, 0, 0, 0])

    def w(x) -> Array:  # one writable float64 C copy -> one compiled signature
        return np.array(x, dtype=np.float64, order="C", copy=True)

    z = np.zeros
    return FTHICLaw(
        par=np.array([h, controller.eta_min, np.inf, controller.frame.a4, wall.k_e,
                      wall.damping, wall.a4]),
        joints=w(model.joints), base=w(model.base), links=w(model.links),
        armature=w(model.armature), gravity=w(model.gravity), tool=w(model.tool),
        g=w(controller.gains.packed), Jr=w(controller.frame.J_r), wn=w(wall.n_vec),
        tau_max=w(tau_max), refs=w(reference_table(controller.reference, _midpoints(n, h))),
        q_prev=w(q_e0), J_prev=z((6, nj)), Jdu_prev=z(6), T=z((nj + 1, 4, 4)), Mm=z((nj, nj)),
        bm=z(nj), J=z((6, nj)), Jdu=z(6), Jbb=z((6, nj)), v6=z((6, 6)), v3=z((6, 3)),
        q=z((n, nj)), u=z((n, nj)), tau=z((n, nj)), tau_cmd=z((n, nj)), F_e=z((n, 6)),
        r_e=z((n, 3)), f_n=z(n), gap=z(n), q_e=z((n, 4)), q_de=z((n, 4)), u_task=z((n, 6)),
        sat=z(n), xi=z((n, 6)), xi_tilde=z((n, 6)), gamma_n=z(n), out=z(3))


class _Logged:
    """The controller object behind the engine's Python hook, with the wall sensor and a log."""

    def __init__(self, chain: SerialChain, wall: CompliantWall,
                 ctrl: HybridImpedanceController, n: int) -> None:
        self.chain, self.wall, self.ctrl = chain, wall, ctrl
        nj = chain.n
        self.rows = {k: np.zeros((n, d)) for k, d in (
            ("t", 1), ("q", nj), ("u", nj), ("tau", nj), ("tau_cmd", nj), ("F_e", 6),
            ("r_e", 3), ("q_e", 4), ("q_de", 4), ("u_task", 6), ("sat", 1))}
        self.k = 0
        self.sensors = Sensors()

    def reset(self) -> None:
        self.ctrl.reset()
        self.k = 0

    def __call__(self, t: float, q: Array, u: Array, sensors=None) -> Array:
        q = np.array(q, dtype=np.float64)
        u = np.array(u, dtype=np.float64)
        T = fk(self.chain, q)[-1] @ self.chain.tool
        F = self.wall.wrench(T[:3, 3], jacobian(self.chain, q)[:3] @ u)
        self.sensors.extra["F_e"] = F
        tau = self.ctrl(t, q, u, self.sensors)
        lg = self.ctrl.log
        k = self.k
        if k < self.rows["t"].shape[0]:
            for key, val in (("t", t), ("q", q), ("u", u), ("tau", tau),
                             ("tau_cmd", lg.tau_cmd), ("F_e", F), ("r_e", lg.r_e),
                             ("q_e", lg.q_e), ("q_de", lg.q_de), ("u_task", lg.u),
                             ("sat", float(lg.saturated))):
                self.rows[key][k] = val
        self.k += 1
        return tau


def simulate_arm_engine(
    chain: SerialChain,
    wall: CompliantWall,
    controller: HybridImpedanceController,
    q0: ArrayLike,
    u0: ArrayLike | None = None,
    *,
    t_final: float,
    h: float,
    law: bool = True,
    tol: float = 1e-9,
) -> ArmRun:
    """The arm + wall closed loop on :func:`nsmb.spatial.simulate`, one row per step.

    Row ``k`` is step ``k``'s controller evaluation ``(t_k + h/2, q_M,k, u_A,k)``; ``xi_vec``
    uses the step's mean acceleration ``(u_E − u_A)/h`` with ``𝕁(q_M)``, ``𝕁̇(q_M, u_A)``.

    Parameters
    ----------
    chain : SerialChain
        The true plant (its ``friction``, if any, acts on the robot).
    wall : CompliantWall
    controller : HybridImpedanceController
        The gains, task frame, reference, limits, guard and model (``controller.model.chain``,
        sharing the plant's kinematics) of the law.
    q0, u0 : (n,) array_like
    t_final, h : float
        Horizon and step (s); ``round(t_final / h)`` steps.
    law : bool
        True: the compiled law in the loop (:func:`nsmb.control.fthic_law.fthic_law`);
        False: ``controller`` through the Python hook.
    tol : float
        Natural-map tolerance of each step's problem (the wall and the joint friction rows).

    Returns
    -------
    ArmRun
        ``friction_unconverged`` counts the steps whose problem missed ``tol``;
        ``meta["lambda_f"]`` holds the joint friction impulses (N m s, one column per joint
        with ``τ_c > 0``), ``meta["kv_force"]`` the engine's wall force, ``meta["q_steps"]``
        and ``meta["u_steps"]`` the states at the step boundaries, ``meta["gap"]`` and
        ``meta["gamma_n"]`` the wall gap at ``q_M`` and the normal
        velocity after each step.

    Raises
    ------
    ValueError
        What :func:`check_run_args` and :func:`fthic_data` reject.
    FloatingPointError
        The run did not finish (non-finite state, or the law's output not finite).
    """
    q, u = check_run_args(chain, q0, u0, t_final=t_final, h=h)
    model = spatial_model(chain, wall)
    n = int(round(t_final / h))
    state = model.state(chain_q=[q], chain_u=[u])
    controller.reset()
    if law:
        d = fthic_data(chain, wall, controller, n=n, h=h)
        res = simulate(model, state, h=h, t_final=t_final, tol=tol,
                       law=CompiledLaw(engine.LAW_FTHIC, d))
    else:
        ctl = _Logged(chain, wall, controller, n)
        res = simulate(model, state, h=h, t_final=t_final, controller=ctl, tol=tol)
    wall_s = res.loop_wall_s
    if res.status != "ok":
        raise FloatingPointError(f"engine run failed: {res.status}")
    refs = reference_table(controller.reference, _midpoints(n, h))
    t_mid = _midpoints(n, h)
    meta = {"integrator": "engine-midpoint", "law": "compiled" if law else "python",
            "h": h, "t_final": t_final, "spatial_steps": res.steps,
            "max_residual": float(res.residual.max(initial=0)),
            "kv_force": res.kv_force[:, 0].copy(), "lambda_f": res.lambda_f.copy(),
            "joint_coulomb": model.joint_coulomb, "q_steps": res.q, "u_steps": res.u,
            "compile_s": res.meta.get("compile_s")}
    if law:
        close_row(d, n - 1, res.u[n])
        rows = {k: getattr(d, k) for k in ("q", "u", "tau", "tau_cmd", "F_e", "r_e", "q_e",
                                           "q_de", "u_task")}
        xi, xit, sat, f_n = d.xi, d.xi_tilde, d.sat > 0.5, d.f_n
        guards = int(d.out[2])
        meta["gap"], meta["gamma_n"] = d.gap, d.gamma_n
    else:
        R = ctl.rows
        rows = {k: R[k] for k in ("q", "u", "tau", "tau_cmd", "F_e", "r_e", "q_e", "q_de",
                                  "u_task")}
        Jr = controller.frame.J_r
        xi = np.zeros((n, 6))
        xit = np.zeros((n, 6))
        gamma_n = np.zeros(n)
        for k in range(n):
            qm, ua = R["q"][k], R["u"][k]
            J = jacobian(chain, qm)
            gamma_n[k] = wall.n_vec @ (J[:3] @ res.u[k + 1])
            vd = J @ ((res.u[k + 1] - ua) / h) + jdot_qdot(chain, qm, ua)
            vd[:3] = Jr @ vd[:3]
            xi[k] = vd - R["u_task"][k]
            xit[k] = xi_tilde_of(xi[k], R["q_de"][k])
        sat = R["sat"][:, 0] > 0.5
        f_n = R["F_e"][:, :3] @ controller.frame.J_r[0]
        guards = controller.log.guard_count
        meta["t_controller"] = R["t"][:, 0].copy()
        meta["gap"] = R["r_e"][:, 0] + wall.a4 - controller.frame.a4
        meta["gamma_n"] = gamma_n
    return ArmRun(
        t=t_mid, **rows, r_d=refs[:, _RD:_RD + 3].copy(), f_n=f_n,
        f_d=refs[:, _FD].copy(), q_d=refs[:, _QD:_QD + 4].copy(),
        xi=np.linalg.norm(xi, axis=1), xi_vec=xi, xi_tilde=xit, saturated=sat,
        guard_count=guards, friction_unconverged=int(res.unconverged_steps), wall_s=wall_s,
        meta=meta)
