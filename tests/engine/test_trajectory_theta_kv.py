"""Trajectory save/load and plots; θ-method; Kelvin–Voigt contacts; external solvers."""

import math
import pickle

import numpy as np
import pytest
from matplotlib.figure import Figure

from nsmb.model import CompliantContact, Disk, HalfPlane, Model, RigidBody, State
from nsmb.plots import plot_contacts, plot_coordinates, plot_energy, plot_solver
from nsmb.simulate import simulate
from nsmb.studies import get_scene, run_scene
from nsmb.trajectory import ARRAYS, Trajectory


def test_save_load_is_lossless_and_model_pickles(tmp_path):
    tr = run_scene("newtons-cradle", {"gap": 1e-3}, h=1e-4, t_final=0.01)
    p = tr.save(tmp_path / "t.npz")
    back = Trajectory.load(p)
    for k in ARRAYS:
        a, b = getattr(tr, k), getattr(back, k)
        assert a.dtype == b.dtype and np.array_equal(a, b), k
    assert back.events == tr.events and back.contact_labels == tr.contact_labels
    assert back.metadata["parameters"] == tr.metadata["parameters"]
    m2 = pickle.loads(pickle.dumps(tr.model))
    assert m2.flatten().ct_a.tolist() == tr.model.flatten().ct_a.tolist()


def test_plot_helpers_return_figures():
    tr = run_scene("bouncing-ball", {"h0": 0.05}, h=1e-3, t_final=0.3)
    for f in (plot_coordinates(tr), plot_contacts(tr), plot_solver(tr), plot_energy(tr)):
        assert isinstance(f, Figure) and f.axes


def test_theta_method_equals_midpoint_for_constant_forces():
    sc = get_scene("bouncing-ball")
    s = sc.build(sc.params())
    a = simulate(s.model, s.state0, h=1e-3, t_final=1.0)
    b = simulate(s.model, s.state0, h=1e-3, t_final=1.0, scheme="theta", theta=0.5)
    assert b.q == pytest.approx(a.q, abs=1e-12)


def kv_ball(k=1e5, d=0.0):
    ball = RigidBody("ball", 1.0, 0.004, Disk(0.1))
    return Model(bodies=(ball,), obstacles=(HalfPlane("ground"),),
                 compliant=(CompliantContact("ball", "ground", k=k, d=d),))


@pytest.mark.parametrize("scheme", ["midpoint", "theta"])
def test_kelvin_voigt_spring_bounce(scheme):
    """Undamped KV contact: the ball rebounds to its drop height (energy conserved to O(h))
    and the static penetration under gravity is m g / k."""
    m = kv_ball()
    tr = simulate(m, State(0.0, [0, 0.2, 0], [0, 0, 0]), h=1e-5, t_final=0.5, scheme=scheme)
    y = tr.q[:, 1] - 0.1
    i = np.nonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]))[0] + 1
    assert y[i[0]] == pytest.approx(0.1, rel=2e-3)
    assert tr.kv_force.max() > 9.81
    damped = simulate(kv_ball(d=200.0), State(0.0, [0, 0.1, 0], [0, 0, 0]), h=1e-4,
                      t_final=1.0, scheme=scheme)
    assert damped.q[-1, 1] - 0.1 == pytest.approx(-9.81 / 1e5, rel=1e-3)


def test_external_solver_matches_compiled():
    pytest.importorskip("osqp")
    sc = get_scene("disk-incline")
    s = sc.build(sc.params({"mu": 0.1}))
    a = simulate(s.model, s.state0, h=1e-3, t_final=0.05)
    b = simulate(s.model, s.state0, h=1e-3, t_final=0.05, solver="clarabel-desaxce")
    assert b.n_unconverged == 0 and set(np.unique(b.method)) == {3}
    assert a.q == pytest.approx(b.q, abs=1e-7)
    # Anitescu's relaxation violates Signorini in slip: the engine flags those steps
    c = simulate(s.model, s.state0, h=1e-3, t_final=0.05, solver="clarabel")
    assert c.n_unconverged > 0


def test_unconverged_steps_are_flagged_not_hidden():
    sc = get_scene("block-incline")
    s = sc.build(sc.params({"mu": 0.3, "theta_deg": 10.0}))
    tr = simulate(s.model, s.state0, h=1e-3, t_final=0.01, max_iter=1, max_pivots=1)
    assert tr.n_unconverged > 0
    assert np.all(tr.residual[tr.status != 0] > 0)
    assert math.isfinite(tr.stats()["max_residual"])
