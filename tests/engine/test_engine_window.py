"""The loop's row window (``kb``): a run split into windows of rows gives the bits of one call.

A window holds rows ``0 .. n`` of a longer run whose first row is step ``kb``; the loop's time
``t0 + (kb + k) h`` and the step index the controller hook gets are the run's, not the
window's. Checked for both families with a time-dependent Python controller (any error in
the time or in the index changes the actuation and so the bits of the state).
"""

from __future__ import annotations

import numpy as np
import pytest

from nsmb import engine, hooks
from nsmb.model import State
from nsmb.simulate import _scratch_records
from nsmb.spatial import Frame, FreeBody, PointContact, SpatialModel
from nsmb.spatial import step as spatial_step
from nsmb.spatial.projection import make_proj_work
from nsmb.stepping import make_work
from nsmb.studies import get_scene

H, N, N1, T0 = 1e-3, 120, 47, 0.25


def _records(rows: int, nq: int, nu: int, nc: int, nb: int, nkv: int, spatial: bool):
    z = np.zeros
    tang = (rows, nc, 2) if spatial else (rows, nc)

    def iz(n):
        return np.zeros(n, np.int64)

    return engine.Records(
        Q=z((rows + 1, nq)), U=z((rows + 1, nu)), LN=z((rows, nc)), LT=z(tang), LB=z((rows, nb)),
        GAP=z((rows, nc)), GN=z((rows, nc)), GT=z(tang),
        GNPRE=None if spatial else z((rows, nc)), KV=z((rows, nkv)), RES=z(rows), ITS=iz(rows),
        METH=iz(rows), STAT=iz(rows), NACT=iz(rows), PRES=z(1), PITS=iz(1),
        DRIFT=z((rows, 2)) if spatial else None)


def _planar():
    sc = get_scene("bouncing-ball")
    setup = sc.build(sc.params({"h0": 0.05, "mu": 0.3}))
    fm = setup.model.flatten()
    u0 = np.array(setup.state0.u, dtype=float)
    u0[0] = 0.2
    return fm, make_work, setup.state0.q, u0, None, (fm.n_u, fm.n_u, fm.ct_kind.shape[0], 0, 0)


def _spatial():
    body = FreeBody.solid_sphere(1.0, 0.1)
    model = SpatialModel(bodies=(body,),
                         contacts=(PointContact(Frame.body(0), 0.1, (0, 0, 0), (0, 0, 1),
                                                mu=0.3, e_N=0.5),))
    s0 = model.state(body_x=[(0, 0, 0.15)], body_v=[(0.2, 0, 0)])
    fl = model.flatten()
    return (fl, spatial_step.make_work, s0.q, s0.u, make_proj_work(fl, False),
            (fl.n_q, fl.n_u, fl.ct_fr.shape[0], 0, 0))


@pytest.mark.parametrize("family", ["planar", "spatial"])
def test_windows_with_an_offset_reproduce_one_call(family):
    fm, make, q0, u0, pw, dims = _planar() if family == "planar" else _spatial()
    spatial = family == "spatial"
    nu = dims[1]
    tau = np.zeros(nu)
    calls: list[tuple[int, float]] = []

    def controller(k, t):
        calls.append((k, t))
        tau[0] = 0.5 * np.sin(40.0 * t)  # N: a horizontal push that depends on t_M

    opts = engine.StepOptions(h=H, solver=engine.SOLVER_PROX, tol=1e-10, max_iter=500,
                              beta=0.5, gap_tol=1e-9)
    ctrl = engine.StepControl(mode=engine.CTRL_PYTHON, tau=tau)
    prev = hooks.CONTROLLER_SLOT[0]
    hooks.CONTROLLER_SLOT[0] = controller
    try:
        one = _records(N, *dims, spatial)
        one.Q[0], one.U[0] = q0, u0
        assert engine.run_steps(fm, make(fm), opts, one, 0, N, T0, ctrl, pw=pw) == N
        calls_one, calls[:] = list(calls), []
        w = make(fm)  # one work for both windows: the warm starts carry over
        first = _records(N1, *dims, spatial)
        first.Q[0], first.U[0] = q0, u0
        assert engine.run_steps(fm, w, opts, first, 0, N1, T0, ctrl, pw=pw) == N1
        second = _records(N - N1, *dims, spatial)
        second.Q[0], second.U[0] = first.Q[N1], first.U[N1]
        assert engine.run_steps(fm, w, opts, second, 0, N - N1, T0, ctrl, kb=N1,
                                pw=pw) == N - N1
    finally:
        hooks.CONTROLLER_SLOT[0] = prev
    assert one.LN.max() > 0.0  # the body lands within the run (contact rows are exercised)
    assert calls == calls_one
    assert [k for k, _ in calls_one] == list(range(N))
    assert calls_one[N1][1] == T0 + N1 * H + 0.5 * H
    for name in ("Q", "U", "LN", "LT", "GAP", "RES"):
        a, b = getattr(one, name), (getattr(first, name), getattr(second, name))
        k = N1 + 1 if name in ("Q", "U") else N1
        assert np.array_equal(a[:k], b[0][:k]) and np.array_equal(a[N1:], b[1]), name


def test_scratch_records_fit_the_one_records_type():
    fm, _, q0, u0, _, _ = _planar()
    rec = _scratch_records(fm, make_work(fm), State(0.0, q0, u0))
    assert isinstance(rec, engine.Records) and rec.DRIFT is None
