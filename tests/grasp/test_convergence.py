"""A12: convergence of S1 in the time step, and rigid vs Kelvin–Voigt contact."""

import numpy as np
import pytest

from nsmb.studies.nonfixed_grasp.scene import scenario_params, simulate_grasp


@pytest.fixture(scope="module")
def s1_h_sequence(s1_run):
    """S1 to 1 s at h, h/2 (h/4 in the slow test), tolerance 1e-13 so that the solver's
    absolute tolerance does not mask the discretization error at small h."""
    runs = {}
    for f in (1, 2):
        p = scenario_params("S1", h=4e-5 / f, tol=1e-13, t_final=1.0)
        runs[f] = simulate_grasp(p)
    return runs


def _at(tr, t, h):
    return tr.q[int(round(t / h))]


def test_a12_halving_h_changes_the_final_object_pose_by_less_than_1_percent(s1_run):
    p = scenario_params("S1", h=2e-5, t_final=1.0)
    half = simulate_grasp(p)
    full = s1_run.traj.q[s1_run.index(1.0), 2:5]
    rel = np.linalg.norm(half.q[-1, 2:5] - full) / np.linalg.norm(full)
    assert rel < 0.01
    assert np.all(half.status == 0)


@pytest.mark.slow
def test_first_order_in_the_sticking_phase_and_convergent_after_stick_slip(s1_h_sequence):
    """Before the step (persistent sticking contact) the error halves with h (order 1).

    After the stick–slip transitions the observed order is lower (error ratio ≈ 1.3–1.6
    per halving, spec-independent finding reported in the closing note); the test only
    asserts that it still converges there.
    """
    runs = dict(s1_h_sequence)
    runs[4] = simulate_grasp(scenario_params("S1", h=1e-5, tol=1e-13, t_final=1.0))
    for t, lo, hi in ((0.1, 1.6, 2.6), (1.0, 1.1, 4.0)):
        x = {f: _at(runs[f], t, 4e-5 / f) for f in runs}
        e1 = np.max(np.abs(x[1] - x[2]))
        e2 = np.max(np.abs(x[2] - x[4]))
        assert lo <= e1 / e2 <= hi, (t, e1, e2)


def test_kelvin_voigt_grasp_converges_to_the_rigid_one_as_k_grows():
    """Frictionless comparison (the engine's Kelvin–Voigt contact has no friction): the
    compliant trajectory approaches the rigid μ = 0 one, error ∝ 1/k at the end (static
    deflection F/k) and shrinking over the whole run."""
    t_final = 0.3
    rigid = simulate_grasp(scenario_params("S1", mu=0.0, t_final=t_final))
    assert np.all(rigid.status == 0)
    err_run, err_end = [], []
    for k in (1e4, 1e5, 1e6, 1e7):
        b = 0.63 * np.sqrt(k)                       # ≈ 0.7 of critical for m_eff ≈ 0.2 kg
        kv = simulate_grasp(scenario_params("S1", contact="kelvin-voigt", k=k, b=b,
                                            t_final=t_final))
        err_run.append(np.max(np.abs(kv.q - rigid.q)))
        err_end.append(np.max(np.abs(kv.q[-1] - rigid.q[-1])))
    assert all(b < a / 3 for a, b in zip(err_run, err_run[1:], strict=False)), err_run
    assert all(b < a / 5 for a, b in zip(err_end, err_end[1:], strict=False)), err_end
    assert err_run[-1] < 2e-5


def test_frictional_kelvin_voigt_grasp_converges_to_the_rigid_one_as_k_grows():
    """With friction (μ = 0.3, the grasp's default): compliant rows with Coulomb friction in
    the step problem (``contact=kelvin-voigt-coulomb``) approach the rigid frictional grasp
    through the step at 0.2 s, every step solved to the grasp's tolerance."""
    t_final = 0.3
    rigid = simulate_grasp(scenario_params("S1", t_final=t_final))
    errs = []
    for k in (1e4, 1e5, 1e6, 1e7):
        kv = simulate_grasp(scenario_params("S1", contact="kelvin-voigt-coulomb", k=k,
                                            b=0.63 * np.sqrt(k), t_final=t_final))
        assert np.all(kv.status == 0) and kv.residual.max() <= 1e-9
        errs.append(np.max(np.abs(kv.q - rigid.q)))
    # measured: 3.0e-3, 1.2e-3, 2.2e-4, 3.1e-5 rad/m
    assert all(b < a / 2 for a, b in zip(errs, errs[1:], strict=False)), errs
    assert errs[-1] < 5e-5
