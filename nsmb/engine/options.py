"""The settings of a run's steps, its actuation, its records, and the codes the loop records.

One :class:`StepOptions`, one :class:`StepControl` and one :class:`Records` for every family
of systems (planar and spatial); a field a family does not read keeps its default. Each option
has one Python type: :func:`nsmb.engine.run_steps` converts the values to it, so one
specialisation of the loop has one numba signature.
"""

from __future__ import annotations

from typing import Any, NamedTuple, get_type_hints

import numpy as np

__all__ = [
    "CTRL_COMPILED", "CTRL_NONE", "CTRL_PYTHON", "LAW_CASCADE", "LAW_FTHIC", "LAW_NONE",
    "METHOD_DIRECT", "METHOD_EXTERNAL", "METHOD_LEMKE", "METHOD_NONE", "METHOD_PROX", "Records",
    "SCHEME_MIDPOINT", "SCHEME_THETA", "SOLVER_CAPTURE", "SOLVER_CHOLESKY", "SOLVER_EXTERNAL",
    "SOLVER_LEMKE", "SOLVER_PROX", "STATUS_NONFINITE", "STATUS_NOT_SPD", "STATUS_OK",
    "STATUS_OVERFLOW", "STATUS_PROJECTION", "STATUS_STOPPED", "STATUS_UNCONVERGED",
    "StepControl", "StepOptions",
]

SCHEME_MIDPOINT = 0
SCHEME_THETA = 1
#: per-step solvers: compiled prox (fallback Lemke in the planar family, a direct solve of
#: weld-only steps in the spatial one); compiled Lemke (planar, prox as fallback); Cholesky
#: first on weld-only steps (spatial); a Python :func:`contact.solve` method in
#: ``nsmb.hooks.SOLVER_SLOT``; a capture of the problem by that slot (impulses 0)
SOLVER_PROX = 0
SOLVER_LEMKE = 1
SOLVER_CHOLESKY = 2
SOLVER_EXTERNAL = 3
SOLVER_CAPTURE = 4
CTRL_NONE = 0
CTRL_PYTHON = 1
CTRL_COMPILED = 2
#: method that gave a step's kept solution (``Records.METH``): none (no rows), prox, the
#: family's second method (Lemke planar, the direct equality solve spatial), the Python hook
METHOD_NONE = 0
METHOD_PROX = 1
METHOD_LEMKE = 2
METHOD_DIRECT = 2
METHOD_EXTERNAL = 3
#: step status: 0 solved; 1 no solver converged (flagged); 2 non-finite state (run stopped);
#: 3 mass matrix not positive definite (run stopped)
STATUS_OK = 0
STATUS_UNCONVERGED = 1
STATUS_NONFINITE = 2
STATUS_NOT_SPD = 3
#: 4: the step's problem was solved but the position projection (``proj``) did not reach its
#: tolerance within its Newton passes (flagged, the run goes on)
STATUS_PROJECTION = 4
#: 5: the controller or the compiled law stopped the run before this step (the step is not
#: in the result)
STATUS_STOPPED = 5
#: 6: a contact group's step found more contacts than its buffer holds (the step solved the
#: first ones only; flagged, the run goes on)
STATUS_OVERFLOW = 6
#: compiled control laws of the spatial family evaluated in the loop (``StepControl.law``
#: with ``CTRL_COMPILED``); the planar family's laws are :mod:`nsmb.actuation`'s kinds
LAW_NONE = 0
#: :func:`nsmb.control.cascade_law.cascade_law` (data: its ``CascadeLaw``)
LAW_CASCADE = 1
#: :func:`nsmb.control.fthic_law.fthic_law` (data: its ``FTHICLaw``)
LAW_FTHIC = 2


class StepOptions(NamedTuple):
    """The scalar settings of a run's steps (one value per run, read by every step)."""

    #: step length ``h = t_E - t_A`` (s)
    h: float
    #: per-step solver, ``SOLVER_*``
    solver: int
    #: solver tolerance on the natural-map residual of the per-step problem (m/s)
    tol: float
    #: prox iterations at most
    max_iter: int
    #: position correction β of the bilateral rows, ``ξ_B = W_B^T u_E + β g_B``-prediction
    #: (dimensionless)
    beta: float
    #: gap below which a contact is active at ``q_M`` (m)
    gap_tol: float
    #: position projection of the active rigid contacts (and, spatial, the welds) after each
    #: step
    proj: bool = False
    #: projection tolerance (m); with ``proj`` a contact loaded in the previous step also
    #: stays active while ``g_N(q_M) <= proj_tol``
    proj_tol: float = 1e-10
    #: Newton corrections of the projection at most
    proj_iter: int = 10
    #: time-stepping scheme: ``SCHEME_MIDPOINT`` (Moreau's midpoint step, thesis (3.39)) or
    #: ``SCHEME_THETA`` (the θ-method; planar family)
    scheme: int = SCHEME_MIDPOINT
    #: θ of the θ-method, in (0, 1]; the midpoint scheme ignores it
    theta: float = 0.5
    #: the smooth forces depend on the state (chains or Kelvin–Voigt elements): with the
    #: θ-method the step uses the iteration matrix ``M_hat = M - θhC - θ²h²K``
    stdep: bool = False
    #: Lemke pivots at most (planar family)
    max_pivots: int = 50
    #: welds in the spatial projection: closed (0) or held to first order (1)
    proj_welds: int = 0
    #: contact group (sparse path, ``max_iter`` its sweeps): NSGS relaxation, plain sweeps
    #: before the Anderson acceleration, largest index set for the Lemke fallback (-1: none)
    omega: float = 1.0
    aa_start: int = 20
    lemke_max: int = 150


class StepControl(NamedTuple):
    """The actuation ``tau`` of the steps and where it comes from (zero-order hold)."""

    #: ``CTRL_NONE`` (``tau`` fixed), ``CTRL_PYTHON`` (the Python controller in
    #: ``nsmb.hooks.CONTROLLER_SLOT`` is called once per step as ``(k, t_M)`` after ``w.qM``
    #: holds ``q_M``; it reads ``U[k]`` and writes ``tau``; setting ``stop[0] = 1`` ends the
    #: run before step ``k``) or ``CTRL_COMPILED`` (the compiled law ``law``, evaluated at
    #: ``(t_M, q_M, u_A)`` into ``tau``)
    mode: int
    #: generalised actuation forces added to the smooth forces ``h`` of (3.39) (N, N m; n_u),
    #: held over each step
    tau: Any
    #: the compiled law's kind: planar :mod:`nsmb.actuation` kinds, spatial ``LAW_*``
    law: int = 0
    #: the planar compiled law's float data (``ControlLaw.fp``; None: unused)
    fp: Any = None
    #: the planar compiled law's integer data (``ControlLaw.ip``; None: unused)
    ip: Any = None
    #: the spatial compiled law's data (its NamedTuple of arrays, e.g. a
    #: :class:`nsmb.control.cascade_law.CascadeLaw` or
    #: :class:`nsmb.control.fthic_law.FTHICLaw`; ``data.par[2]`` is its stop threshold;
    #: None: unused)
    data: Any = None
    #: the Python controller's stop flag (int64, length 1; None: a controller that never
    #: stops)
    stop: Any = None



class Records(NamedTuple):
    """The arrays :func:`nsmb.engine.run_steps` writes: the states and one row per step.

    ``Q[k], U[k]`` is the state at ``t0 + (kb + k) h``; row ``k`` of the per-step arrays
    describes the step from ``Q[k], U[k]`` to ``Q[k + 1], U[k + 1]``. Per-contact columns
    follow the model's contacts; impulses are those of the step, ``Λ = ∫ dΛ`` over
    ``[t_A, t_E]`` (N s, or N m s for a moment). ``PRES``, ``PITS`` may have length 1 when
    ``StepOptions.proj`` is False (not written). The tangent columns have one entry per
    tangent row: planar ``(steps, n_contacts)``, spatial ``(steps, n_contacts, 2)``.
    ``GNPRE`` is the planar family's (None spatial), ``DRIFT`` the spatial family's (None
    planar).
    """

    #: generalised positions ``q`` (m, rad; unit quaternions spatial; steps + 1, n_q)
    Q: Any
    #: generalised velocities ``u`` (m/s, rad/s; steps + 1, n_u)
    U: Any
    #: normal impulses ``Λ_N`` (0 on inactive contacts; steps, n_contacts)
    LN: Any
    #: tangential impulses ``Λ_T`` (steps, n_contacts)
    LT: Any
    #: bilateral impulses ``Λ_B``: planar two per pin, one per angle weld; spatial six per
    #: weld (steps, n_bilateral)
    LB: Any
    #: gaps ``g_N(q_M)`` at the step's midpoint (m; steps, n_contacts)
    GAP: Any
    #: normal relative velocities after the step ``γ_N,E = W_N(q_M)^T u_E`` (m/s)
    GN: Any
    #: tangential relative velocities after the step ``γ_T,E = W_T(q_M)^T u_E`` (m/s)
    GT: Any
    #: normal relative velocities before the step ``γ_N,A = W_N(q_M)^T u_A`` (m/s), the
    #: ``γ_A`` of Newton's impact law (D.26)
    GNPRE: Any
    #: Kelvin–Voigt element forces where the step evaluates its smooth forces: ``(q_M, u_A)``,
    #: or ``(q_A, u_A)`` with the θ-method's iteration matrix (N; steps, n_kelvin_voigt)
    KV: Any
    #: natural-map residual of the per-step problem (m/s; steps)
    RES: Any
    #: solver iterations (prox) or pivots (Lemke) (steps)
    ITS: Any
    #: method that gave the kept solution, ``METHOD_*`` (steps)
    METH: Any
    #: step status, ``STATUS_*`` (steps)
    STAT: Any
    #: active contacts (steps)
    NACT: Any
    #: position projection residual (m; steps, or 1)
    PRES: Any
    #: Newton corrections the projection applied (steps, or 1)
    PITS: Any
    #: spatial: closure error at ``q_E``, max over the welds of ``|o_b − o_a|`` (m) and of the
    #: rotation error (rad) (steps, 2)
    DRIFT: Any = None
    #: planar: the impulses ``Λ_F`` of the set-valued joint friction rows (N m s; steps,
    #: n_joint_friction), columns in the order of ``FlatModel.jf_dof``; ``ξ_F`` is the joint
    #: velocity ``U[k + 1, jf_dof]`` at the step's end. None: no such rows (the loop then
    #: writes a placeholder)
    LF: Any = None
    #: contact group: the largest penetration ``max(0, −g_N(q_M))`` of the step's group
    #: contacts (m; steps). None: no group (the loop then writes a placeholder)
    PEN: Any = None


OPTION_TYPES = tuple(get_type_hints(StepOptions).values())


def normalized_options(opts: StepOptions) -> StepOptions:
    """``opts`` with each value converted to its field's type (one numba signature)."""
    return StepOptions(*(t(v) for t, v in zip(OPTION_TYPES, opts, strict=True)))


def normalized_control(ctrl: StepControl) -> StepControl:
    """``ctrl`` with integer codes and placeholder arrays for the unused fields."""
    def arr(x, dtype):
        return np.zeros(1, dtype=dtype) if x is None else x

    return StepControl(int(ctrl.mode), ctrl.tau, int(ctrl.law), arr(ctrl.fp, np.float64),
                       arr(ctrl.ip, np.int64), arr(ctrl.data, np.float64),
                       arr(ctrl.stop, np.int64))
