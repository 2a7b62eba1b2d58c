"""The engine's compiled control law (nsmb.actuation) against the Python controller call."""

import pickle

import numpy as np
import pytest

from nsmb.actuation import LAW_PD_GRAVITY_STEP, LAWS, ControlLaw, law_of
from nsmb.control.pd import PDGravityController
from nsmb.simulate import simulate
from nsmb.studies.nonfixed_grasp.control import JOINTS, grasp_arms, grasp_reference
from nsmb.studies.nonfixed_grasp.scene import build, scenario_params, simulate_grasp

RECORDS = ("q", "u", "lambda_n", "lambda_t", "gamma_n", "gamma_t", "residual", "iterations",
           "status", "n_active")


class Counting(PDGravityController):
    """The grasp's controller, counting Python calls."""

    calls = 0

    def __call__(self, t, q, u, sensors=None):
        self.calls += 1
        return super().__call__(t, q, u, sensors)


def _counting(p):
    ref = grasp_reference(p)
    a1, a3 = grasp_arms(p)
    return Counting(7, JOINTS, p.Kp, p.Kd, ref, planar_chains=((0, a1), (5, a3)))


@pytest.mark.parametrize("scenario, t_final", [("S1", 0.3), ("S2", 0.06)])
def test_compiled_law_gives_the_python_controllers_trajectory(scenario, t_final):
    """S1 through the reference step at 0.2 s and the stick-slip-stick that follows; S2
    through its first impacts (0.034 s on). The compiled law gets the same (t_M, q_M, u_A)
    and runs the same arithmetic as the Python call, so every record is bit-identical; and
    the Python controller is not called at all on the compiled path."""
    p = scenario_params(scenario, t_final=t_final)
    fast, slow = _counting(p), _counting(p)
    a = simulate_grasp(p, controller=fast)
    b = simulate_grasp(p, controller=slow, compiled_controller=False)
    assert a.metadata["controller_path"] == "compiled"
    assert a.metadata["controller_law"] == LAWS[LAW_PD_GRAVITY_STEP]
    assert b.metadata["controller_path"] == "python" and b.metadata["controller_law"] is None
    assert fast.calls == 0 and slow.calls == b.lambda_n.shape[0]
    assert np.all(a.status == 0) and a.lambda_n.shape[0] == round(t_final / p.h)
    for name in RECORDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    # the runs are not trivial: S1 holds the disk and slips after the step, S2 bounces
    if scenario == "S1":
        assert np.min(a.lambda_n[-10:]) > 0.0
        assert any(e["type"] == "stick_to_slip" and e["time"] > 0.2 for e in a.events)
    else:
        assert sum(e["type"] == "impact" for e in a.events) >= 2


def test_generic_python_law_matches_the_compiled_law():
    """Independent arithmetic: (3.136) in numpy with a lambda reference (not the kernel)
    on the Python path, against the compiled law: same S1 trajectory to round-off."""
    p = scenario_params("S1", t_final=0.25)
    ref = grasp_reference(p)
    a1, a3 = grasp_arms(p)
    generic = PDGravityController(7, JOINTS, p.Kp, p.Kd, lambda t: ref(t),
                                  planar_chains=((0, a1), (5, a3)))
    assert generic.compiled_law() is None
    a = simulate_grasp(p)
    c = simulate_grasp(p, controller=generic)
    assert c.metadata["controller_path"] == "python"
    np.testing.assert_allclose(c.q, a.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(c.lambda_n, a.lambda_n, rtol=0, atol=1e-12)


def test_compiled_law_is_plain_data_and_validated():
    p = scenario_params("S1")
    ctrl = _counting(p)
    law = law_of(ctrl)
    assert law.kind == LAW_PD_GRAVITY_STEP and law.name == "pd-gravity-step"
    fp, ip, _ = ctrl.kernel_args()
    np.testing.assert_array_equal(law.fp, fp)
    np.testing.assert_array_equal(law.ip, ip)
    assert law.fp is not fp  # the engine's copy: scratch writes do not reach the controller
    assert law.n_u == 7
    back = pickle.loads(pickle.dumps(law))
    np.testing.assert_array_equal(back.fp, law.fp)
    K = LAW_PD_GRAVITY_STEP
    with pytest.raises(ValueError, match="kind must be one of"):
        ControlLaw(99, 7, law.fp, law.ip)
    with pytest.raises(ValueError, match="kind must be an integer"):
        ControlLaw(True, 7, law.fp, law.ip)
    with pytest.raises(ValueError, match="n_u must be a positive integer"):
        ControlLaw(K, 0, law.fp, law.ip)
    with pytest.raises(ValueError, match="ip must be a 1-D int64 array"):
        ControlLaw(K, 7, law.fp, law.ip.astype(float))
    with pytest.raises(ValueError, match="fp must be finite"):
        ControlLaw(K, 7, np.full(3, np.nan), law.ip)
    # the compiled code does not check indices: the layout is checked up front
    with pytest.raises(ValueError, match=r"joints \[0, 1, 5, 6\] outside 0..5"):
        ControlLaw(K, 6, law.fp, law.ip)
    with pytest.raises(ValueError, match="fp has .* entries, the sizes need"):
        ControlLaw(K, 7, law.fp[:-1], law.ip)
    with pytest.raises(ValueError, match="ip has .* entries, the sizes need"):
        ControlLaw(K, 7, law.fp, law.ip[:-1])
    bad_step = law.ip.copy()
    bad_step[8] = 4  # the step's joint position in `joints` (n_j = 4)
    with pytest.raises(ValueError, match="step joints"):
        ControlLaw(K, 7, law.fp, bad_step)

    class Bad:
        def reset(self):
            pass

        def __call__(self, t, q, u, sensors):
            return np.zeros(7)

        def compiled_law(self):
            return (law.fp, law.ip)

    model, state0, _ = build(p)
    with pytest.raises(ValueError, match="compiled_law\\(\\) must return a ControlLaw"):
        simulate(model, state0, h=p.h, t_final=0.001, controller=Bad())
    with pytest.raises(ValueError, match="compiled_controller must be a bool"):
        simulate(model, state0, h=p.h, t_final=0.001, controller=ctrl, compiled_controller="no")
    with pytest.raises(ValueError, match="needs a Python controller, got a ControlLaw"):
        simulate(model, state0, h=p.h, t_final=0.001, controller=law, compiled_controller=False)
    wide = ControlLaw(K, 9, np.concatenate([law.fp]), law.ip)
    with pytest.raises(ValueError, match="compiled law is for n_u = 9, the model has n_u = 7"):
        simulate(model, state0, h=p.h, t_final=0.001, controller=wide)


def test_a_control_law_is_accepted_as_plain_data():
    """simulate(controller=ControlLaw) — no Python controller object — gives the run of the
    controller it was taken from, bit for bit."""
    p = scenario_params("S1", t_final=0.22)
    law = _counting(p).compiled_law()
    a = simulate_grasp(p, controller=pickle.loads(pickle.dumps(law)))
    b = simulate_grasp(p)
    assert a.metadata["controller_path"] == "compiled" and a.metadata["controller"] == "ControlLaw"
    for name in RECORDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
