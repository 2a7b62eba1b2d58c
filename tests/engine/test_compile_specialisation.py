"""The compiled loop is specialised at compile time; a run compiles only what it uses.

:func:`nsmb.engine.run_steps` picks one specialisation ``(SPATIAL, LU, PROJ, PY, LAW, SPARSE)``
of the one loop from the run's family, its contact group and settings
(:func:`nsmb.engine.loop_key`). numba prunes the branches a specialisation does not take
before typing, so their kernels (the other family's, the θ-method's finite differences, the
position projection, the ``numba.objmode`` hooks, the dense rows of a contact group run, the
compiled cascade law) are neither compiled nor linked. Checked on numba's own untyped IR after
its dead-branch pruning (no compilation needed), and by running: the same run twice gives the
same bits, and a run through the hook specialisation (a Python controller that applies no
torque) gives the bits of the plain one.
"""

import numpy as np
import pytest
from numba.core import ir, types
from numba.core.analysis import dead_branch_prune
from numba.core.compiler import run_frontend

from nsmb import engine, stepping
from nsmb.simulate import simulate
from nsmb.spatial import Frame, FreeBody, PointContact, SpatialModel
from nsmb.spatial import simulate as spatial_simulate
from nsmb.studies import run_scene


def _referenced(dispatcher) -> set[str]:
    """Names of the globals and closure constants the loop still refers to after numba's
    dead-branch pruning (every argument typed as a plain, non-literal value), and
    ``family.kernel`` for the attributes it reads of the family modules."""
    fn = dispatcher.py_func
    fir = run_frontend(fn)
    dead_branch_prune(fir, [types.float64] * fn.__code__.co_argcount)
    globs: dict[str, str] = {}
    names = set()
    assigns = [st for b in fir.blocks.values() for st in b.find_insts(ir.Assign)]
    for st in assigns:
        if isinstance(st.value, ir.Global | ir.FreeVar):
            globs[st.target.name] = st.value.name
            names.add(st.value.name)
    for st in assigns:
        v = st.value
        if isinstance(v, ir.Expr) and v.op == "getattr" and v.value.name in globs:
            names.add(f"{globs[v.value.name]}.{v.attr}")
    return names


@pytest.mark.parametrize("lu", [False, True])
@pytest.mark.parametrize("proj", [False, True])
@pytest.mark.parametrize("py", [False, True])
def test_planar_loop_refers_only_to_the_kernels_of_its_features(lu, proj, py):
    names = _referenced(engine.compiled_loop((False, lu, proj, py, engine.LAW_NONE, 0)))
    assert "spatial" not in names and not any(n.startswith("spatial.") for n in names)
    assert ("planar.theta_free_velocity" in names) == lu
    assert ("planar.lu_solve" in names) == lu
    assert ("planar.project" in names) == proj
    assert ("call_controller" in names) == py
    assert ("call_solver" in names) == py
    # the compiled solvers and the compiled control laws are in every specialisation
    assert {"planar.solve_problem", "planar.eval_law", "right_hand_side"} <= names
    assert "sparse" not in names and not any(n.startswith("sparse.") for n in names)


@pytest.mark.parametrize("py", [False, True])
@pytest.mark.parametrize("sparse", [1, 2])
def test_sparse_loop_refers_to_the_sparse_step_and_no_dense_rows(py, sparse):
    """The contact-group specialisations: the sparse step, none of the dense assembly."""
    names = _referenced(engine.compiled_loop((False, False, False, py, engine.LAW_NONE,
                                              sparse)))
    assert "sparse.step" in names
    assert not {"planar.compute_frames", "planar.mass_matrix", "planar.all_contacts",
                "planar.delassus", "planar.solve_problem", "active_set"} & names
    assert "spatial" not in names and not any(n.startswith("spatial.") for n in names)


@pytest.mark.parametrize("law", [engine.LAW_NONE, engine.LAW_CASCADE, engine.LAW_FTHIC])
@pytest.mark.parametrize("proj", [False, True])
@pytest.mark.parametrize("py", [False, True])
def test_spatial_loop_refers_only_to_the_kernels_of_its_features(proj, py, law):
    names = _referenced(engine.compiled_loop((True, False, proj, py, law, 0)))
    assert "planar" not in names and not any(n.startswith("planar.") for n in names)
    assert ("spatial.project" in names) == proj
    assert ("call_controller" in names) == py
    assert ("call_solver" in names) == py
    assert ("spatial.cascade_law" in names) == (law == engine.LAW_CASCADE)
    assert ("spatial.fthic_law" in names) == (law == engine.LAW_FTHIC)
    assert {"spatial.solve_problem", "spatial.smooth_dynamics", "right_hand_side"} <= names


def _key(spatial=False, scheme=engine.SCHEME_MIDPOINT, stdep=False, proj=False,
         mode=engine.CTRL_NONE, solver=engine.SOLVER_PROX, law=0, sparse=0):
    opts = engine.StepOptions(h=1e-3, solver=solver, tol=1e-9, max_iter=10, beta=0.5,
                              gap_tol=1e-9, proj=proj, scheme=scheme, stdep=stdep)
    return engine.loop_key(spatial, opts, engine.StepControl(mode=mode, tau=None, law=law),
                           sparse)


def test_planar_key_follows_the_run_settings():
    th = engine.SCHEME_THETA
    assert _key(stdep=True) == (False, False, False, False, 0, 0)
    assert _key(stdep=True, mode=engine.CTRL_COMPILED, solver=engine.SOLVER_LEMKE,
                law=3) == (False, False, False, False, 0, 0)  # planar laws: evaluated by kind
    assert _key(scheme=th) == (False, False, False, False, 0, 0)  # M_hat = M: no LU
    assert _key(scheme=th, stdep=True) == (False, True, False, False, 0, 0)
    assert _key(proj=True) == (False, False, True, False, 0, 0)
    assert _key(mode=engine.CTRL_PYTHON) == (False, False, False, True, 0, 0)
    assert _key(solver=engine.SOLVER_EXTERNAL) == (False, False, False, True, 0, 0)
    assert _key(solver=engine.SOLVER_CAPTURE) == (False, False, False, True, 0, 0)
    assert _key(sparse=1) == (False, False, False, False, 0, 1)
    assert _key(sparse=2) == (False, False, False, False, 0, 2)
    assert _key(True, sparse=2) == (True, False, False, False, 0, 0)
    assert engine.compiled_loop((False, False, True, False, 0, 0)) is engine.compiled_loop(
        (False, False, True, False, 0, 0))


def test_planar_options_of_other_python_types_reuse_the_signature():
    """``run_steps`` converts the options to their field types: an ``int`` step length or
    θ, a numpy scalar or a ``np.bool_`` flag call the loop's one compiled signature."""
    from nsmb.simulate import _scratch_records
    from nsmb.studies import get_scene

    setup = get_scene("bouncing-ball").build(get_scene("bouncing-ball").params())
    fm = setup.model.flatten()
    ctrl = engine.StepControl(mode=engine.CTRL_NONE, tau=np.zeros(fm.n_u))
    as_floats = engine.StepOptions(1e-3, 0, 1e-9, 200, 0.5, 1e-9, False, 1e-10, 10, 0, 0.5,
                                   False, 50, 0)
    as_others = engine.StepOptions(np.float64(1e-3), np.int64(0), 1e-9, np.int32(200), 1,
                                   1e-9, np.bool_(False), 1e-10, 10, 0, 1, np.bool_(False), 50,
                                   np.int64(0))
    ends = []
    for opts in (as_floats, as_others):
        w = stepping.make_work(fm)
        rec = _scratch_records(fm, w, setup.state0)
        ends.append(engine.run_steps(fm, w, opts, rec, 0, 1, 0, ctrl))
    assert ends == [1, 1]
    assert len(engine.compiled_loop(_key()).signatures) == 1


def test_spatial_key_follows_the_run_settings():
    cascade = engine.LAW_CASCADE
    assert _key(True) == (True, False, False, False, 0, 0)
    assert _key(True, solver=engine.SOLVER_CHOLESKY, proj=True) == (True, False, True, False, 0,
                                                                    False)
    assert _key(True, mode=engine.CTRL_PYTHON) == (True, False, False, True, 0, 0)
    assert _key(True, solver=engine.SOLVER_EXTERNAL) == (True, False, False, True, 0, 0)
    assert _key(True, mode=engine.CTRL_COMPILED, law=cascade) == (True, False, False, False,
                                                                  cascade, 0)
    # the θ-method's LU specialisation is the planar family's
    assert _key(True, scheme=engine.SCHEME_THETA, stdep=True) == (True, False, False, False, 0,
                                                                  False)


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
    assert len(engine.compiled_loop(_key(True)).signatures) == 1
    _assert_same_bits(a, b, ("q", "u", "lambda_n", "lambda_t", "gap", "residual"))
