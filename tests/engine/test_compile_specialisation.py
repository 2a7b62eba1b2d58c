"""The compiled loops are specialised at compile time; a run compiles only what it uses.

The planar and the spatial ``run_steps`` each pick one specialisation of their loop from the
run's settings (:func:`nsmb.stepping.loop_key`, :func:`nsmb.spatial.step.loop_key`). numba
prunes the branches a specialisation does not take before typing, so their kernels (the
θ-method's finite differences, the position projection, the ``numba.objmode`` hooks) are
neither compiled nor linked. Checked on numba's own untyped IR after its dead-branch pruning
(no compilation needed), and by running: the same run twice gives the same bits, and a run
through the hook specialisation (a Python controller that applies no torque) gives the bits
of the plain one.
"""

import numpy as np
import pytest
from numba.core import ir, types
from numba.core.analysis import dead_branch_prune
from numba.core.compiler import run_frontend

from nsmb import stepping
from nsmb.simulate import simulate
from nsmb.spatial import Frame, FreeBody, PointContact, SpatialModel
from nsmb.spatial import simulate as spatial_simulate
from nsmb.spatial import step as spatial_step
from nsmb.studies import run_scene


def _referenced(dispatcher) -> set[str]:
    """Names of the globals and closure constants the loop still refers to after numba's
    dead-branch pruning (every argument typed as a plain, non-literal value)."""
    fn = dispatcher.py_func
    fir = run_frontend(fn)
    dead_branch_prune(fir, [types.float64] * fn.__code__.co_argcount)
    names = set()
    for block in fir.blocks.values():
        for stmt in block.find_insts(ir.Assign):
            if isinstance(stmt.value, ir.Global | ir.FreeVar):
                names.add(getattr(stmt.value.value, "__name__", ""))
    return names


@pytest.mark.parametrize("lu", [False, True])
@pytest.mark.parametrize("proj", [False, True])
@pytest.mark.parametrize("py", [False, True])
def test_planar_loop_refers_only_to_the_kernels_of_its_features(lu, proj, py):
    names = _referenced(stepping.compiled_loop((lu, proj, py)))
    assert ("_theta_free_velocity" in names) == lu
    assert ("_project" in names) == proj
    assert ("call_controller" in names) == py
    assert ("call_solver" in names) == py
    # the compiled solvers and the compiled control laws are in every specialisation
    assert {"_solve_problem", "eval_law"} <= names


@pytest.mark.parametrize("law", [spatial_step.LAW_NONE, spatial_step.LAW_CASCADE])
@pytest.mark.parametrize("proj", [False, True])
@pytest.mark.parametrize("py", [False, True])
def test_spatial_loop_refers_only_to_the_kernels_of_its_features(proj, py, law):
    names = _referenced(spatial_step.compiled_loop((proj, py, law)))
    assert ("project" in names) == proj
    assert ("call_controller" in names) == py
    assert ("call_solver" in names) == py
    assert ("cascade_law" in names) == (law == spatial_step.LAW_CASCADE)
    assert {"prox_spatial", "smooth_dynamics"} <= names


def test_planar_key_follows_the_run_settings():
    key = stepping.loop_key
    mid, th = stepping.SCHEME_MIDPOINT, stepping.SCHEME_THETA
    prox, lemke = stepping.SOLVER_PROX, stepping.SOLVER_LEMKE
    ext, cap = stepping.SOLVER_EXTERNAL, stepping.SOLVER_CAPTURE
    none, py, comp = stepping.CTRL_NONE, stepping.CTRL_PYTHON, stepping.CTRL_COMPILED
    assert key(mid, True, False, none, prox) == (False, False, False)
    assert key(mid, True, False, comp, lemke) == (False, False, False)
    assert key(th, False, False, none, prox) == (False, False, False)  # M_hat = M: no LU
    assert key(th, True, False, none, prox) == (True, False, False)
    assert key(mid, False, True, none, prox) == (False, True, False)
    assert key(mid, False, False, py, prox) == (False, False, True)
    assert key(mid, False, False, none, ext) == (False, False, True)
    assert key(mid, False, False, none, cap) == (False, False, True)
    assert stepping.compiled_loop((False, True, False)) is stepping.compiled_loop(
        (False, True, False))



def test_planar_options_of_other_python_types_reuse_the_signature():
    """``run_steps`` converts the options to their field types: an ``int`` step length or
    θ, a numpy scalar or a ``np.bool_`` flag call the loop's one compiled signature."""
    from nsmb.simulate import _scratch_records
    from nsmb.studies import get_scene

    setup = get_scene("bouncing-ball").build(get_scene("bouncing-ball").params())
    fm = setup.model.flatten()
    ctrl = stepping.StepControl(stepping.CTRL_NONE, 0, np.zeros(1), np.zeros(1, np.int64),
                                np.zeros(fm.n_u))
    as_floats = stepping.StepOptions(1e-3, 0, 0.5, False, 0, 1e-9, 200, 50, 0.5, 1e-9, False,
                                     1e-10, 10)
    as_others = stepping.StepOptions(np.float64(1e-3), np.int64(0), 1, np.bool_(False), 0,
                                     1e-9, np.int32(200), 50, 1, 1e-9, np.bool_(False), 1e-10,
                                     10)
    ends = []
    for opts in (as_floats, as_others):
        w = stepping.make_work(fm)
        rec = _scratch_records(fm, w, setup.state0)
        ends.append(stepping.run_steps(fm, w, opts, rec, 0, 1, 0, ctrl))
    key = stepping.loop_key(0, False, False, stepping.CTRL_NONE, 0)
    assert ends == [1, 1]
    assert len(stepping.compiled_loop(key).signatures) == 1

def test_spatial_key_follows_the_run_settings():
    key = spatial_step.loop_key
    none, cascade = spatial_step.LAW_NONE, spatial_step.LAW_CASCADE
    assert key(spatial_step.SOLVER_PROX, False, False) == (False, False, none)
    assert key(spatial_step.SOLVER_CHOLESKY, False, True) == (True, False, none)
    assert key(spatial_step.SOLVER_PROX, True, False) == (False, True, none)
    assert key(spatial_step.SOLVER_EXTERNAL, False, False) == (False, True, none)
    assert key(spatial_step.SOLVER_PROX, False, False, cascade) == (False, False, cascade)


_PLANAR_FIELDS = ("t", "q", "u", "lambda_n", "lambda_t", "gap", "gamma_n", "gamma_t",
                  "gamma_n_pre", "lambda_b", "kv_force", "residual", "iterations", "method",
                  "status", "n_active")


def _assert_same_bits(a, b, fields):
    for name in fields:
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert x.dtype == y.dtype and np.array_equal(x, y), name


def test_planar_run_is_bit_identical_run_against_run():
    a = run_scene("bouncing-ball", h=1e-3, t_final=1.5)  # two impacts (0.45 s, 1.17 s)
    b = run_scene("bouncing-ball", h=1e-3, t_final=1.5)
    assert a.n_unconverged == 0 and len([e for e in a.events if e["type"] == "impact"]) >= 2
    _assert_same_bits(a, b, _PLANAR_FIELDS)


def test_planar_hook_specialisation_reproduces_the_plain_loop():
    """A Python controller that applies no torque runs the PY specialisation (the objmode
    hook every step); its trajectory has the plain specialisation's bits."""
    from nsmb.studies import get_scene

    setup = get_scene("bouncing-ball").build(get_scene("bouncing-ball").params())
    plain = simulate(setup.model, setup.state0, h=1e-3, t_final=1.0)
    calls = []

    def zero(t, q, u, sensors):
        calls.append(t)
        return np.zeros(q.shape[0])

    zero.reset = lambda: None
    hooked = simulate(setup.model, setup.state0, h=1e-3, t_final=1.0, controller=zero)
    assert hooked.metadata["controller_path"] == "python" and len(calls) == 1000
    _assert_same_bits(plain, hooked, _PLANAR_FIELDS)


def _sphere_drop():
    body = FreeBody.solid_sphere(1.0, 0.1)
    model = SpatialModel(bodies=(body,),
                         contacts=(PointContact(Frame.body(0), 0.1, (0, 0, 0), (0, 0, 1),
                                                mu=0.3, e_N=0.5),))
    return model, model.state(body_x=[(0, 0, 0.3)], body_v=[(0.2, 0, 0)])


def test_spatial_run_is_bit_identical_run_against_run():
    model, s0 = _sphere_drop()
    a = spatial_simulate(model, s0, h=1e-3, t_final=0.6)
    b = spatial_simulate(model, s0, h=1e-3, t_final=0.6)
    assert a.status == "ok" and a.lambda_n.max() > 0.0  # it lands
    _assert_same_bits(a, b, ("q", "u", "lambda_n", "lambda_t", "gap", "residual"))


def test_spatial_options_of_other_python_types_reuse_the_signature():
    """The spatial ``run_steps`` converts its options too: numpy scalars (an ``np.int32``
    iteration cap, an ``np.float64`` tolerance) call the one compiled signature and give the
    same bits."""
    model, s0 = _sphere_drop()
    a = spatial_simulate(model, s0, h=1e-3, t_final=0.05)
    b = spatial_simulate(model, s0, h=np.float64(1e-3), t_final=0.05,
                         max_iter=np.int32(10_000), tol=np.float64(1e-9))
    key = spatial_step.loop_key(spatial_step.SOLVER_PROX, False, False)
    assert len(spatial_step.compiled_loop(key).signatures) == 1
    _assert_same_bits(a, b, ("q", "u", "lambda_n", "lambda_t", "gap", "residual"))
