"""The fixed grasp's closed chain through the spatial engine (:mod:`nsmb.spatial`).

Two 6-DOF arms (robots-room :class:`~nsmb.robots.SerialChain`) and the sphere (a free body,
quaternion orientation) are joined by two **welds** (6 bilateral rows each: the closure
(3.10)–(3.11), position level (3.80)–(3.84)); the environment is the engine's Kelvin–Voigt
sphere–plane contact (3.119). Every step is one Moreau midpoint step whose 12 weld rows form
one ``contact.ContactProblem`` (dim 3, bilateral rows only here), solved by
:func:`contact.kernels.prox_spatial`; the closure drift is removed on velocity level
(``ξ_B = W_Bᵀ u_E + (2/h) g_B(q_M) = 0``, see :mod:`nsmb.spatial.step`) and measured at the
end of every step.

The cascade controller (:class:`nsmb.control.cooperative.CascadeController`) is evaluated once
per step at ``(t_M, q_M, u_A)`` (zero-order hold). Its wrist sensors see the previous step's
mean weld wrench ``h = Λ_B / h`` — the wrench end-effector ``i`` applies to the object (the
convention of (3.3), (3.9):
``Λ_B`` acts on the weld's object-side frame, at the grasp point) — through
``τ_f ḣ_s = h − h_s`` (a first-order F/T sensor, which breaks the algebraic loop of the
``J_iᵀ h_i`` feed-forward of (3.42)), discretised as ``h_s ← h_s + min(h/τ_f, 1)(h − h_s)``
per step.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from nsmb.control.base import Sensors
from nsmb.control.cascade_law import CascadeLaw
from nsmb.control.cascade_tuning import lemma35_W
from nsmb.control.cooperative import CascadeController
from nsmb.engine import LAW_CASCADE
from nsmb.grasp.kinematics import decompose
from nsmb.grasp.so3 import euler_zyx
from nsmb.spatial import (
    Frame,
    FreeBody,
    KelvinVoigtContact,
    PointContact,
    SpatialModel,
    StopSimulation,
    Weld,
    simulate,
)
from nsmb.spatial.kinematics import quat_to_rot
from nsmb.spatial.step import CompiledLaw
from nsmb.studies.fixed_grasp.contact_steps import contact_steps
from nsmb.studies.fixed_grasp.system import (
    FixedGraspResult,
    FixedGraspSystem,
    Recorder,
    initial_sensor_wrench,
)

Array = NDArray[np.float64]


#: Environment contact models of the engine closure (``contact=`` of the scene).
ENV_CONTACTS = ("kelvin-voigt", "kelvin-voigt-coulomb", "rigid")
#: the spatial engine's method codes (0 none, 1 prox, 2 direct, 3 external) as the
#: Trajectory's (:mod:`nsmb.trajectory`: 2 is Lemke there, 4 the direct solve)
TRAJECTORY_METHOD = {0: 0, 1: 1, 2: 4, 3: 3}
#: μ of the frictional models when none is given (the non-fixed grasp's comparison value).
DEFAULT_MU_ENV = 0.3


def check_env_contact(contact: str, mu_env: float | None) -> float:
    """Validated ``(contact, mu_env)``: the Coulomb coefficient to use (``ValueError`` naming
    the parameter). ``mu_env=None``: 0 for the frictionless explicit force, 0.3 otherwise."""
    if contact not in ENV_CONTACTS:
        raise ValueError(f"contact must be one of {ENV_CONTACTS}, got {contact!r}")
    if mu_env is None:
        return 0.0 if contact == "kelvin-voigt" else DEFAULT_MU_ENV
    try:
        mu = float(mu_env)
    except (TypeError, ValueError):
        raise ValueError(f"mu_env must be a number >= 0 or auto, got {mu_env!r}") from None
    if not (np.isfinite(mu) and mu >= 0.0):
        raise ValueError(f"mu_env must be a finite number >= 0, got {mu_env!r}")
    if contact == "kelvin-voigt" and mu != 0.0:
        raise ValueError(f"mu_env={mu!r}: contact='kelvin-voigt' is the frictionless explicit "
                         "force of (3.119); use contact='kelvin-voigt-coulomb' for friction")
    return mu


def spatial_model(system: FixedGraspSystem, contact: str = "kelvin-voigt",
                  mu_env: float | None = None) -> tuple[SpatialModel, object]:
    """The closed chain of ``system`` as a :class:`~nsmb.spatial.SpatialModel` and its
    initial :class:`~nsmb.spatial.SpatialState` (arms at ``q0``, object at rest).

    Weld ``i``: frame ``a`` = arm ``i``'s tool (grasp) frame, frame ``b`` = the object frame
    offset by ``R_o(0)ᵀ(χ_i(0) − χ_o(0))`` and rotated by ``R^o_i = R_o(0)ᵀ R_i(0)``, so that
    the weld's position error is the closure error ``e_p,i``, ``e_R,i`` (end-effector pose minus
    object-implied pose).

    The environment plane (3.119) is, by ``contact``:

    * ``"kelvin-voigt"`` (default, the thesis model): the explicit smooth force
      ``−s_env g − b_env ġ`` of :class:`~nsmb.spatial.KelvinVoigtContact` at ``(q_M, u_A)``,
      frictionless, linear (the damper may pull unless ``env.clamp``);
    * ``"kelvin-voigt-coulomb"``: the same spring–damper as a compliant row of the step problem,
      ``max(0, s_env δ + b_env δ̇)`` at the step's end, with Coulomb friction ``mu_env``
      (:class:`~nsmb.spatial.PointContact` with ``k = s_env``, ``d = b_env``; unilateral by
      construction: it never pulls);
    * ``"rigid"``: Signorini–Coulomb, ``e_N = 0``, ``mu_env``.
    """
    mu = check_env_contact(contact, mu_env)
    chains = []
    for i, arm in enumerate(system.arms):
        chain = getattr(arm, "chain", None)
        if chain is None:
            raise ValueError(f"arms[{i}] ({type(arm).__name__}) has no SerialChain; the engine "
                             "closure needs nsmb.robots SerialChain arms")
        chains.append(chain)
    obj = system.obj
    body = FreeBody(obj.mass, obj.inertia_body, name="object")
    R_o0 = np.asarray(system.R_o0, dtype=float)
    chi_o0 = np.asarray(system.chi_o0, dtype=float)
    welds = []
    for i, (arm, q) in enumerate(zip(system.arms, system.q0, strict=True)):
        ev = arm.evaluate(np.asarray(q, dtype=float), np.zeros(arm.n_joints))
        welds.append(Weld(Frame.chain(i), Frame.body(0, R_o0.T @ (ev.chi - chi_o0),
                                                     R_o0.T @ ev.R), name=f"grasp{i + 1}"))
    kv: tuple = ()
    rows: tuple = ()
    if system.env is not None:
        e = system.env
        plane = (Frame.body(0), e.radius, (0.0, 0.0, e.z_env), (0.0, 0.0, 1.0))
        if contact == "kelvin-voigt":
            kv = (KelvinVoigtContact(*plane, e.stiffness, e.damping, clamp=bool(e.clamp),
                                     name="environment"),)
        elif contact == "kelvin-voigt-coulomb":
            rows = (PointContact(*plane, mu=mu, name="environment", k=e.stiffness,
                                 d=e.damping),)
        else:
            rows = (PointContact(*plane, mu=mu, name="environment"),)
    model = SpatialModel(chains=tuple(chains), bodies=(body,), welds=tuple(welds),
                         kelvin_voigt=kv, contacts=rows, gravity=system.gravity,
                         name="fixed-grasp")
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R_o0).as_quat()
    state0 = model.state(chain_q=list(system.q0), body_x=[chi_o0], body_quat=[[w, x, y, z]])
    return model, state0


def _sensor_setup(system: FixedGraspSystem, h: float) -> tuple[float, Array, list]:
    """Wrist-sensor filter gain ``h/τ_f`` (≤ 1), arm 2's grasp point in arm 1's frame at
    ``q0`` (Lemma 3.5's ``p_12``) and the initial sticks ``R_o R^o_i p_i``."""
    p_loc, R_oi = system.grasp_constants()
    ev1, ev2 = (a.evaluate(np.asarray(q, dtype=float), np.zeros(a.n_joints))
                for a, q in zip(system.arms[:2], system.q0[:2], strict=True))
    ps0 = [system.R_o0 @ Roi @ pl for Roi, pl in zip(R_oi, p_loc, strict=True)]
    return min(h / system.tau_f, 1.0), ev1.R.T @ (ev2.chi - ev1.chi), ps0


class EngineCascade:
    """The cascade controller behind the :mod:`nsmb.control.base` interface of the engine.

    Adds the wrist F/T sensors (``τ_f ḣ_s = h − h_s`` on the previous step's weld wrench) and
    records the controller's signals every ``record_every`` steps.
    """

    def __init__(self, ctrl: CascadeController, system: FixedGraspSystem, n_u: int, h: float,
                 record_every: int, blowup: float = 1e4) -> None:
        self.ctrl = ctrl
        self.blowup = blowup
        self.system = system
        self.n_arm = sum(a.n_joints for a in system.arms)
        self.n_u = n_u
        self.h = h
        self.record_every = record_every
        self.beta, self.p12_1, self.ps0 = _sensor_setup(system, h)
        self.reset()

    def reset(self) -> None:
        self.ctrl.reset()
        self.h_s = initial_sensor_wrench(self.system, self.ps0)
        self.k = 0
        self.stop_status: str | None = None
        self.tau = np.zeros(self.n_u)
        self.log: dict[str, list] = {"h_s": [], "h_Iid": [], "x_oc": [], "x_od": [],
                                     "xd_oc": [], "lemma35_W": []}
        self._sensors = Sensors(h=self.h, extra={})

    def __call__(self, t: float, q: Array, u: Array, sensors: Sensors) -> Array:
        if self.k > 0:  # sensor filter on the previous step's mean weld wrench Λ_B / h
            h_act = sensors.extra["Lambda_B"] / self.h
            big = float(np.max(np.abs(h_act)))
            if not big <= self.blowup:  # as the accel loop: a grasp wrench above `blowup`
                self.stop_status = f"diverged at t={t:.6g} (max |h| = {big:.3g})"
                raise StopSimulation(self.stop_status)
            self.h_s = self.h_s + self.beta * (h_act - self.h_s)
        c = self.ctrl
        evals = [a.evaluate(q[s], u[s]) for a, s in zip(c.arms, c.slices, strict=True)]
        self._sensors.extra["wrench"] = self.h_s
        self._sensors.extra["arm_eval"] = evals
        self.tau[: self.n_arm] = c(t, q, u, self._sensors)
        if self.k % self.record_every == 0:
            lg = c.log
            # Lemma 3.5's W (3.110) needs ΔR̃_1 = R_1d − R_1r ≠ 0: log it along the run
            R_1d = euler_zyx(c.x_od[3:]) @ c.R_oi[0]
            self.log["lemma35_W"].append(lemma35_W(c.imp[0].S, c.imp[1].S, R_1d,
                                                   c.R_r[0].copy(), self.p12_1))
            self.log["h_s"].append(self.h_s.copy())
            self.log["h_Iid"].append(np.array(lg.h_Iid))
            self.log["x_oc"].append(np.array(lg.x_oc))
            self.log["xd_oc"].append(np.array(lg.xd_oc))
            self.log["x_od"].append(np.array(lg.x_od))
        self.k += 1
        return self.tau


class CompiledCascade:
    """The cascade controller as the engine's compiled law (:func:`nsmb.control.cascade_law.
    cascade_law`, evaluated inside the spatial loop; no Python per step).

    Packs the controller's gains and state arrays, the wrist sensors and the records into one
    :class:`~nsmb.control.cascade_law.CascadeLaw` (:attr:`law`, for
    ``nsmb.spatial.simulate(..., law=)``); the controller's state arrays (``x_od``, ``chi_r``,
    ``R_r``, ...) are advanced in place, so the :class:`CascadeController` object stays
    current. Needs robots-room arms (``SerialChain``) and the §9.2 task (a
    :class:`~nsmb.studies.fixed_grasp.task.FixedGraspTask`). After the run :meth:`finish` fills
    :attr:`log` with the same records as :class:`EngineCascade`.
    """

    def __init__(self, ctrl: CascadeController, system: FixedGraspSystem, model: SpatialModel,
                 h: float, record_every: int, task, n_steps: int, blowup: float = 1e4) -> None:
        chains = [a.chain for a in system.arms]
        if not all(np.array_equal(c.gravity, model.gravity) for c in chains):
            raise ValueError("the arms' gravity must be the model's (the engine's b(q, u))")
        fl = model.flatten()
        n, nj = len(chains), chains[0].n
        # weld i's frame a is arm i's grasp frame (spatial_model); its index in the frame list
        fr = [int(fl.wd_a[i]) for i in range(n)]
        moff = np.concatenate([[0], np.cumsum(fl.ch_n ** 2)])[:n]
        ctrl.reset()
        ctrl.x_od = np.array(ctrl.x_od, dtype=float)  # mutated in place by the kernel
        ctrl.xd_od = np.array(ctrl.xd_od, dtype=float)
        self.ctrl, self.system, self.record_every = ctrl, system, record_every
        self.n_arm = sum(c.n for c in chains)
        self.beta, self.p12_1, ps0 = _sensor_setup(system, h)
        self.stop_status: str | None = None
        nr = n_steps // record_every + 1
        z = np.zeros
        self.data = CascadeLaw(
            par=np.array([h, self.beta, blowup, ctrl.sign], dtype=float),
            ip=np.array([record_every], dtype=np.int64),
            fr=np.array(fr, dtype=np.int64), uo=fl.ch_uo[:n].copy(),
            boff=fl.ch_off[:n].copy(), moff=moff.astype(np.int64),
            joints=np.ascontiguousarray([c.joints for c in chains]),
            links=np.ascontiguousarray([c.links for c in chains]),
            base=np.ascontiguousarray([c.base for c in chains]),
            r_t=np.ascontiguousarray([c.tool[:3, 3] for c in chains]),
            task=np.array([*task.chi0, task.z1, task.v1, task.theta1, task.t_free,
                           task.x_env_z, task.s_env, task.f_contact, task.f_squeeze,
                           task.t_squeeze], dtype=float),
            p_local=ctrl._p_local, R_oi=ctrl._R_oi, Dinv=ctrl._Dinv, Bm=ctrl._B, Sm=ctrl._S,
            Kp=ctrl.Kp, Kv=ctrl.Kv, D_o_inv=ctrl.D_o_inv, B_o_diff=ctrl.B_o_diff,
            S_o_diff=ctrl.S_o_diff, x_od=ctrl.x_od, xd_od=ctrl.xd_od, chi_r=ctrl.chi_r,
            R_r=ctrl.R_r, v_r=ctrl.v_r, w_r=ctrl.w_r,
            h_s=np.array(initial_sensor_wrench(system, ps0), dtype=float),
            chis=z((n, 3)), Rs=z((n, 3, 3)), Js=z((n, 6, nj)), Jdqds=z((n, 6)),
            Ms=z((n, nj, nj)), bs=z((n, nj)), qds=z((n, nj)), qis=z((n, nj)), tau_a=z((n, nj)),
            u_a=z((n, 6)), h_Iid=z(6 * n), m_err=z(6 * n), i_err=z(6 * n), v6=z((6, 6)),
            m33=z((1, 3, 3)),
            rec_hs=z((nr, 6 * n)), rec_hIid=z((nr, 6 * n)), rec_xoc=z((nr, 6)),
            rec_xdoc=z((nr, 6)), rec_xod=z((nr, 6)), rec_R1r=z((nr, 3, 3)),
            rec_R1d=z((nr, 3, 3)), out=z(2),
        )
        self.law = CompiledLaw(LAW_CASCADE, self.data)
        self.log: dict[str, list] = {}

    @property
    def h_s(self) -> Array:
        """The wrist sensors' wrench (6 per arm)."""
        return self.data.h_s

    def finish(self, status: str, t_stop: float) -> None:
        """Move the compiled records into the same ``log`` lists as the Python path; a run the
        law stopped (``status`` "stopped at …") gets :attr:`stop_status` "diverged at t=…"
        (``t_stop`` = t_M of the step it refused), the Python path's message."""
        d = self.data
        k = int(d.out[1])
        m = min(d.rec_hs.shape[0], (k + self.record_every - 1) // self.record_every)
        c = self.ctrl
        self.log = {"h_s": list(d.rec_hs[:m]), "h_Iid": list(d.rec_hIid[:m]),
                    "x_oc": list(d.rec_xoc[:m]), "xd_oc": list(d.rec_xdoc[:m]),
                    "x_od": list(d.rec_xod[:m]),
                    "lemma35_W": [lemma35_W(c.imp[0].S, c.imp[1].S, d.rec_R1d[j], d.rec_R1r[j],
                                            self.p12_1) for j in range(m)]}
        if status.startswith("stopped at"):
            self.stop_status = f"diverged at t={t_stop:.6g} (max |h| = {d.out[0]:.3g})"


def _w_summary(ws: list, t: Array) -> dict:
    """det W (3.110) along the run where ``‖ΔR̃_1‖ > 1e-9`` (at t = 0 it vanishes)."""
    ok = [(ti, w) for ti, w in zip(t, ws, strict=False) if w.dR_norm > 1e-9]
    if not ok:
        return {"samples": 0}
    dn = np.array([abs(w.det_normalized) for _, w in ok])
    k = int(np.argmax([w.dR_norm for _, w in ok]))
    return {"samples": len(ok), "min_abs_det_normalized": float(dn.min()),
            "median_abs_det_normalized": float(np.median(dn)),
            "at_max_dR": {"t": float(ok[k][0]), "dR_norm": ok[k][1].dR_norm,
                          "det": ok[k][1].det, "det_normalized": ok[k][1].det_normalized}}


def _object_state(q: Array, u: Array, qo: int, uo: int) -> tuple[Array, Array, Array]:
    R = np.empty((3, 3))
    quat_to_rot(q, qo + 3, R)
    nu = np.concatenate([u[uo:uo + 3], R @ u[uo + 3:uo + 6]])  # world twist [v; ω]
    return q[qo:qo + 3].copy(), R, nu


def discrete_newton_euler_residual(model: SpatialModel, q_A: Array, u_A: Array, u_E: Array,
                                   lam_b: Array, kv_force: float, h: float,
                                   contact_impulse: Array | None = None,
                                   contact_arm: Array | None = None) -> float:
    """Object impulse–momentum balance of one step, from the weld impulses, independent of the
    engine's assembly of ``W`` (max-norm, N and N m, i.e. divided by ``h``).

    Linear: ``m(v_E − v_A) = h(m g + f_KV e_z) + Σ Λ_f,i + Λ_c``; angular, body axes at the
    midpoint: ``I_b(Ω_E − Ω_A) + h Ω_A × I_b Ω_A = R_Mᵀ [Σ (Λ_μ,i + (o_i − x_M) × Λ_f,i)
    + r_c × Λ_c]`` with the grasp points ``o_i = x_M + R_M r_i`` recomputed here from ``q_M``;
    ``Λ_c`` (world) is the environment row's impulse on the object (rigid or compliant
    ``PointContact``: ``Λ_N n + Λ_T1 t_1 + Λ_T2 t_2``) acting at ``x_M + r_c`` (``r_c = −r n``).
    """
    from nsmb.spatial.kinematics import quat_step

    (qs, us), = model.layout()["bodies"]
    body = model.bodies[0]
    m, Ib = body.mass, body.inertia
    vA, vE = u_A[us.start:us.start + 3], u_E[us.start:us.start + 3]
    WA, WE = u_A[us.start + 3:us.stop], u_E[us.start + 3:us.stop]
    qM = np.array(q_A, dtype=float)
    qM[qs.start:qs.start + 3] += 0.5 * h * vA
    quat_step(q_A, qs.start + 3, WA[0], WA[1], WA[2], 0.5 * h, qM, qs.start + 3)
    RM = np.empty((3, 3))
    quat_to_rot(qM, qs.start + 3, RM)
    F = h * (m * model.gravity + np.array([0.0, 0.0, kv_force]))
    Mom = np.zeros(3)
    for i, w in enumerate(model.welds):
        f, mu = lam_b[6 * i:6 * i + 3], lam_b[6 * i + 3:6 * i + 6]
        r_w = RM @ w.b.position
        F = F + f
        Mom = Mom + mu + np.cross(r_w, f)
    if contact_impulse is not None:
        F = F + contact_impulse
        Mom = Mom + np.cross(contact_arm, contact_impulse)
    lin = m * (vE - vA) - F
    ang = Ib @ (WE - WA) + h * np.cross(WA, Ib @ WA) - RM.T @ Mom
    return float(max(np.abs(lin).max(), np.abs(ang).max()) / h)


def _row_impulse(r, k: int, n: Array, t1: Array, t2: Array) -> Array:
    """World impulse of the environment row on the object in step ``k``."""
    return r.lambda_n[k, 0] * n + r.lambda_t[k, 0, 0] * t1 + r.lambda_t[k, 0, 1] * t2


def _env_summary(model: SpatialModel, r, contact: str, mu: float, qo: int, h: float) -> dict:
    """Environment-contact figures of a run: the model, μ, max penetration (m, from the object
    height at every state), and for a contact row the max normal force, max friction force
    and max ``‖Λ_T‖ / (μ Λ_N)`` (N; ratio ≤ 1 is the Coulomb bound)."""
    out: dict = {"contact": contact, "mu_env": mu}
    if model.contacts:
        ct = model.contacts[0]
        out["k"] = ct.k if ct.compliant else None
        out["d"] = ct.d if ct.compliant else None
    elif model.kelvin_voigt:
        kv = model.kelvin_voigt[0]
        out["k"], out["d"], out["clamp"] = kv.stiffness, kv.damping, bool(kv.clamp)
    el = (model.contacts or model.kelvin_voigt or (None,))[0]
    if el is None or r.steps == 0:
        return out
    g = r.q[:, qo + 2] - el.radius - float(el.plane_point[2])
    out["max_penetration"] = float(max(0.0, -g.min()))
    if model.contacts:
        lt = np.linalg.norm(r.lambda_t[:, 0], axis=1)
        ln = r.lambda_n[:, 0]
        out["max_normal_force"] = float(ln.max() / h)
        out["max_friction_force"] = float(lt.max() / h)
        pos = ln > 0.0
        out["max_friction_ratio"] = (float((lt[pos] / (mu * ln[pos])).max())
                                     if pos.any() and mu > 0 else None)
    else:
        out["max_normal_force"] = float(r.kv_force[:, 0].max())
    return out


def simulate_engine(system: FixedGraspSystem, controller: CascadeController, *,
                    h: float = 1e-4, t_final: float = 1.0, record_every: int = 10,
                    solver: str = "prox", tol: float = 1e-9, beta: float | None = None,
                    task=None, contact: str = "kelvin-voigt",
                    mu_env: float | None = None, projection: bool = False,
                    projection_tol: float = 1e-10,
                    projection_welds: str = "close") -> FixedGraspResult:
    """Integrate the fixed grasp with the spatial engine (welds + the environment contact).

    ``contact``/``mu_env`` pick the environment model (:func:`spatial_model`). With a contact
    row (``"kelvin-voigt-coulomb"``, ``"rigid"``) the recorded ``h_ext`` is the mean contact
    wrench of the step, ``−Λ_c / h`` (force on the environment; moment about the object centre),
    and ``sigma`` is ``Λ_N > 0``; with the explicit force it is (3.119) at the recorded state.

    Returns the same :class:`FixedGraspResult` as the acceleration-level loop (recorded every
    ``record_every`` steps and at the end); ``meta["engine"]`` holds the per-step engine
    record (closure drift, natural-map residual, prox sweeps, unconverged steps). With the
    §9.2 ``task`` (a :class:`~nsmb.studies.fixed_grasp.task.FixedGraspTask` whose ``commanded`` and
    ``squeeze`` the controller uses) the controller runs compiled
    (:class:`CompiledCascade`, inside the engine's loop); without it, through the Python
    controller object (:class:`EngineCascade`).
    ``projection``/``projection_tol``/``projection_welds``: the spatial engine's position
    projection (:mod:`nsmb.spatial.projection`: welds closed at position level or held, a
    rigid environment contact held at ``g = 0``), passed to :func:`nsmb.spatial.simulate`.
    """
    if isinstance(record_every, bool) or not isinstance(record_every, int | np.integer) \
            or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    model, s0 = spatial_model(system, contact, mu_env)
    mu = check_env_contact(contact, mu_env)
    rows = len(model.contacts) > 0
    if rows:
        ct = model.contacts[0]
        c_n = np.asarray(ct.plane_normal)
        c_t1, c_t2 = ct.tangents()
        c_arm = -ct.radius * c_n
    if task is not None:
        n_steps = int(round(float(t_final) / float(h)))
        adapter = CompiledCascade(controller, system, model, float(h), int(record_every), task,
                                  n_steps)
        ctl = {"law": adapter.law}
    else:
        adapter = EngineCascade(controller, system, model.n_u, float(h), int(record_every))
        ctl = {"controller": adapter}
    t_s = time.perf_counter()
    r = simulate(model, s0, h=h, t_final=t_final, solver=solver, tol=tol, beta=beta,
                 projection=projection, projection_tol=projection_tol,
                 projection_welds=projection_welds, **ctl)
    wall_total = time.perf_counter() - t_s
    if isinstance(adapter, CompiledCascade):
        adapter.finish(r.status, float(r.t[-1]) + 0.5 * float(h))
    n = r.steps
    (qs, us), = model.layout()["bodies"]
    n_arm = adapter.n_arm
    idx = list(range(0, n, record_every)) + [n]
    rec = Recorder(len(idx), n_arm, 6 * len(system.arms))
    env = system.env
    ps_loc = [w.b.position for w in model.welds]
    ne = np.zeros(len(idx))
    for j, k in enumerate(idx):
        chi_o, R_o, nu_o = _object_state(r.q[k], r.u[k], qs.start, us.start)
        last = k == n
        kk = k - 1 if last else k
        h_act = r.lambda_b[kk] / h if n > 0 else adapter.h_s
        ps = [-(R_o @ p) for p in ps_loc]  # sticks p_i: from the grasp point to O
        _, h_I = decompose(h_act, ps)
        if last:
            x_oc, xd_oc, _ = controller.commanded(float(r.t[k]))
            x_od, h_Iid, h_s = controller.x_od.copy(), adapter.log["h_Iid"][-1], adapter.h_s
        else:
            jj = k // record_every
            x_oc, xd_oc = adapter.log["x_oc"][jj], adapter.log["xd_oc"][jj]
            x_od, h_Iid, h_s = adapter.log["x_od"][jj], adapter.log["h_Iid"][jj], \
                adapter.log["h_s"][jj]
            ne[j] = discrete_newton_euler_residual(
                model, r.q[k], r.u[k], r.u[k + 1], r.lambda_b[k],
                r.kv_force[k, 0] if len(model.kelvin_voigt) else 0.0, h,
                contact_impulse=_row_impulse(r, k, c_n, c_t1, c_t2) if rows else None,
                contact_arm=c_arm if rows else None)
        if rows and n > 0:
            P = _row_impulse(r, kk, c_n, c_t1, c_t2) / h  # mean force on the object
            h_ext = np.concatenate([-P, -np.cross(c_arm, P)])
            sig = float(r.lambda_n[kk, 0] > 0.0)
            h_ext_c = env.commanded_wrench(x_oc[2], xd_oc[2])
        elif env is not None:
            h_ext = env.wrench(chi_o[2], nu_o[2])
            sig = float(env.in_contact(chi_o[2]))
            h_ext_c = env.commanded_wrench(x_oc[2], xd_oc[2])
        else:
            h_ext, sig, h_ext_c = np.zeros(6), 0.0, np.zeros(6)
        d = r.drift[k - 1] if k > 0 else np.zeros(2)
        rec.put(t=r.t[k], q=r.q[k, :n_arm], u=r.u[k, :n_arm], chi_o=chi_o, R_o=R_o, nu_o=nu_o,
                h=h_act, h_s=h_s, h_I=h_I, h_Iid=h_Iid, h_ext=h_ext, h_ext_c=h_ext_c, sigma=sig,
                x_oc=x_oc, x_od=x_od, e_p=d[0], e_R=d[1], newton_euler_residual=ne[j])
    # per recorded interval: the worst step inside it
    iv = list(zip(idx[:-1], idx[1:], strict=True))
    res_iv = np.array([r.residual[a:b].max() if b > a else 0.0 for a, b in iv])
    it_iv = np.array([r.iterations[a:b].max() if b > a else 0 for a, b in iv], dtype=np.int64)
    # the method of the interval's worst step (largest residual), in the Trajectory's codes
    worst = [a + int(np.argmax(r.residual[a:b])) for a, b in iv if b > a]
    meth_iv = np.array([TRAJECTORY_METHOD[int(r.method[k])] for k in worst], dtype=np.int64)
    status = adapter.stop_status or r.status
    out = rec.result(status=status, steps=n, loop_wall_s=r.loop_wall_s, meta={
        "h": h, "t_final": t_final, "form": "engine",
        "controller_path": "compiled" if task is not None else "python", "solver": solver,
        "tol": tol,
        "bilateral_beta": r.meta["beta"], "tau_f": system.tau_f, "wall_total_s": wall_total,
        "compile_s": r.meta.get("compile_s"),
        "engine": {
            "max_drift_p": float(r.drift[:, 0].max()) if n else 0.0,
            "max_drift_R": float(r.drift[:, 1].max()) if n else 0.0,
            "max_residual": float(r.residual.max()) if n else 0.0,
            "mean_iterations": float(r.iterations.mean()) if n else 0.0,
            "max_iterations": int(r.iterations.max()) if n else 0,
            "unconverged_steps": r.unconverged_steps,
            "direct_steps": int(np.count_nonzero(r.method == 2)),
            "us_per_step": r.us_per_step,
            "projection": bool(projection),
            **({"projection_tol": projection_tol, "projection_welds": projection_welds,
                "projection_max_residual": r.meta["projection_max_residual"],
                "projection_steps": r.meta["projection_steps"],
                "projection_unconverged_steps": r.meta["projection_unconverged_steps"]}
               if projection else {}),
        },
        "lemma35_W": _w_summary(adapter.log["lemma35_W"], r.t[: n : record_every]),
        "environment": _env_summary(model, r, contact, mu, qs.start, h),
    })
    out.step_residual = res_iv
    out.step_iterations = it_iv
    out.step_method = meth_iv
    out.step_unconverged = np.array([np.count_nonzero(r.step_status[a:b]) for a, b in iv],
                                    dtype=np.int64)
    # the interval's weld impulses: the sum of its steps' (the engine's per-step record)
    out.interval_lambda_b = (np.add.reduceat(r.lambda_b, idx[:-1], axis=0) if n > 0
                             else np.zeros((0, r.lambda_b.shape[1])))
    if env is not None:
        out.contact_steps = contact_steps(model, r, h, idx)
    return out
