"""The Puma + wall loop on the generic spatial Moreau step (:mod:`nsmb.spatial`), as a cross-check.

The arm is one :class:`~nsmb.robots.SerialChain` of a :class:`nsmb.spatial.SpatialModel`; the
wall (2.34) is a :class:`nsmb.spatial.KelvinVoigtContact` of radius 0 at the tool-frame
origin against the plane ``n·p + a4 = 0`` (stiffness ``k_e``, the wall's damper, which
never pulls). :func:`nsmb.spatial.simulate` takes midpoint steps: the controller is
evaluated once per step at ``(t_M, q_M, u_A)`` and held; the wall force enters at
``(q_M, u_A)``. The sensor of the controller reports that same force,
``F_e = [k_e min(h(q_M), 0) n; 0]``, so the ``Jᵀ F_e`` feed-forward of (2.45) cancels
the wall exactly, as in the room's own loop
(:mod:`nsmb.studies.ft_impedance.plant`). In the midpoint variables ``q_M,k`` the
midpoint step with an explicit force is that loop's symplectic-Euler step, so from rest
the two runs are one sequence sampled half a step apart (``tests/ft/test_spatial_engine.py``).

Joint friction: a smooth (``tanh``) map stays an explicit force at ``u_A``. The thesis's
set-valued Coulomb friction (:class:`~nsmb.robots.friction.JointFriction` with
``smoothing = 0``) becomes the model's box rows (:attr:`nsmb.spatial.SpatialModel.
joint_coulomb`, ``τ_c = τ_cou1``: ``-Λ_F ∈ h τ_c Sign(θ̇_E)`` per joint, solved with the
wall force in each step's problem), and its viscous term ``τ_visc θ̇`` and asymmetric
offset ``τ_cou2`` (thesis form, acting at rest too) stay explicit forces at ``(q_M, u_A)``.
The viscous term is explicit because it is small on the step's scale: ``h τ_visc / M_ii
<= 6e-4`` for the Puma at ``h = 0.5`` ms, far inside the explicit step's stability bound
2, and the spatial step keeps one treatment of the chains' smooth friction. The room's
loop takes it implicitly (``M + h diag(τ_visc)``); the two steps differ by
``O(h² τ_visc M⁻¹ θ̈)`` per step, i.e. ``O(h)`` over a run, as do the reference samples
(``t_k + h/2`` here, ``t_k`` there): the engine path agrees with the room's loop to first
order in ``h`` (``tests/ft/test_spatial_engine.py``, ``docs/ft-impedance.md``).
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.control.base import Sensors
from nsmb.control.ft_impedance import HybridImpedanceController
from nsmb.robots import SerialChain
from nsmb.robots.dynamics import fk, jacobian, jdot_qdot
from nsmb.studies.ft_impedance.plant import ArmRun, CompliantWall, check_run_args, xi_tilde_of

Array = NDArray[np.float64]

__all__ = ["set_valued", "simulate_arm_spatial", "spatial_model"]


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


class _Logged:
    """The controller behind the engine's interface, with the wall sensor and a log."""

    def __init__(self, chain: SerialChain, wall: CompliantWall,
                 ctrl: HybridImpedanceController, n: int) -> None:
        self.chain, self.wall, self.ctrl = chain, wall, ctrl
        nj = chain.n
        self.rows = {k: np.zeros((n, d)) for k, d in (
            ("t", 1), ("q", nj), ("u", nj), ("tau", nj), ("tau_cmd", nj), ("F_e", 6),
            ("r_e", 3), ("r_d", 3), ("f_d", 1), ("q_e", 4), ("q_d", 4), ("q_de", 4),
            ("u_task", 6), ("sat", 1))}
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
        ref = self.ctrl.reference(t)
        k = self.k
        if k < self.rows["t"].shape[0]:
            for key, val in (("t", t), ("q", q), ("u", u), ("tau", tau),
                             ("tau_cmd", lg.tau_cmd), ("F_e", F), ("r_e", lg.r_e),
                             ("r_d", ref.r_d), ("f_d", ref.f_d[0]), ("q_e", lg.q_e),
                             ("q_d", ref.q_d), ("q_de", lg.q_de), ("u_task", lg.u),
                             ("sat", float(lg.saturated))):
                self.rows[key][k] = val
        self.k += 1
        return tau


def simulate_arm_spatial(
    chain: SerialChain,
    wall: CompliantWall,
    controller: HybridImpedanceController,
    q0: ArrayLike,
    u0: ArrayLike | None = None,
    *,
    t_final: float,
    h: float,
    scheme: str = "semi-implicit",
    every: int = 1,
    tol: float = 1e-9,
) -> ArmRun:
    """The contract of :func:`nsmb.studies.ft_impedance.plant.simulate_arm` on :mod:`nsmb.spatial`.

    One row per step, at the controller's evaluation ``(t_M, q_M, u_A)``; ``xi_vec`` uses
    the step's mean acceleration ``(u_E − u_A)/h`` with ``𝕁(q_M)``, ``𝕁̇(q_M, u_A)``.
    ``scheme`` must be ``"semi-implicit"`` (the default; it only names the ZOH setting here)
    and ``every`` must be 1.

    Set-valued joint Coulomb friction is solved as box rows of each step's problem
    (:func:`spatial_model`); ``friction_unconverged`` counts the steps whose problem did
    not reach ``tol``, and ``meta["lambda_f"]`` holds the friction impulses (N m s, one
    column per joint with ``τ_c > 0``).

    Raises
    ------
    ValueError
        ``every != 1``, ``scheme="rk4"``, or what :func:`check_run_args` rejects.
    """
    from nsmb.spatial import simulate

    q, u = check_run_args(chain, q0, u0, t_final=t_final, h=h, scheme=scheme, every=every)
    if scheme != "semi-implicit" or int(every) != 1:
        raise ValueError(f"the spatial loop takes scheme='semi-implicit' and every=1, got "
                         f"scheme={scheme!r}, every={every}")
    model = spatial_model(chain, wall)
    n = int(round(t_final / h))
    ctl = _Logged(chain, wall, controller, n)
    t0 = time.perf_counter()
    res = simulate(model, model.state(chain_q=[q], chain_u=[u]), h=h, t_final=t_final,
                   controller=ctl, tol=tol)
    wall_s = time.perf_counter() - t0
    if res.status != "ok":
        raise FloatingPointError(f"spatial loop failed: {res.status}")
    R = ctl.rows
    Jr = controller.frame.J_r
    xi = np.zeros((n, 6))
    xit = np.zeros((n, 6))
    for k in range(n):
        qm, ua = R["q"][k], R["u"][k]
        J = jacobian(chain, qm)
        vd = J @ ((res.u[k + 1] - res.u[k]) / h) + jdot_qdot(chain, qm, ua)
        vd[:3] = Jr @ vd[:3]
        xi[k] = vd - R["u_task"][k]
        xit[k] = xi_tilde_of(xi[k], R["q_de"][k])
    return ArmRun(
        t=R["t"][:, 0].copy(), q=R["q"], u=R["u"], tau=R["tau"], tau_cmd=R["tau_cmd"],
        F_e=R["F_e"], r_e=R["r_e"], r_d=R["r_d"], f_n=(R["F_e"][:, :3] @ wall.n_vec),
        f_d=R["f_d"][:, 0].copy(), q_e=R["q_e"], q_d=R["q_d"], q_de=R["q_de"],
        u_task=R["u_task"], xi=np.linalg.norm(xi, axis=1), xi_vec=xi, xi_tilde=xit,
        saturated=R["sat"][:, 0] > 0.5, guard_count=controller.log.guard_count,
        friction_unconverged=int(res.unconverged_steps), wall_s=wall_s,
        meta={"integrator": "spatial-midpoint", "h": h, "t_final": t_final,
              "spatial_steps": res.steps, "max_residual": float(res.residual.max(initial=0)),
              "kv_force": res.kv_force[:, 0].copy(), "lambda_f": res.lambda_f.copy(),
              "joint_coulomb": model.joint_coulomb})
