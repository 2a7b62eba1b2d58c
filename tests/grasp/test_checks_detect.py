"""The per-step acceptance checks catch corrupted runs (so the A1–A4 tests can fail)."""

import numpy as np

from nsmb.studies.nonfixed_grasp.checks import SLIP, acceptance, step_data


def _copy(run):
    tr = run.traj
    return {k: np.array(getattr(tr, k)) for k in
            ("t", "q", "u", "lambda_n", "lambda_t", "gamma_n", "gamma_t", "gap", "residual")}


def _viol(run, d):
    a = acceptance(run.p, d, step_data(run.p, d))
    return {k for k, v in a.items() if k.endswith("_viol") and v > 0}


def test_clean_run_has_no_violation(s1_run):
    assert _viol(s1_run, _copy(s1_run)) == set()


def test_friction_pointing_with_the_slip_is_caught(s1_run):
    d = _copy(s1_run)
    k, c = np.argwhere(s1_run.s.mode == SLIP)[500]
    d["lambda_t"][k, c] *= -1.0
    assert "sliding_direction_viol" in _viol(s1_run, d)


def test_negative_normal_impulse_and_cone_exit_are_caught(s1_run):
    d = _copy(s1_run)
    d["lambda_n"][1000, 0] = -1e-9
    d["lambda_t"][2000, 1] = 1.01 * s1_run.p.mu * d["lambda_n"][2000, 1]
    v = _viol(s1_run, d)
    assert {"normal_impulse_sign_viol", "friction_cone_viol"} <= v


def test_impulse_on_an_open_contact_is_caught(s2_run):
    d = _copy(s2_run)
    d["lambda_n"][10, 0] = 1e-12          # 10 mm gap at step 10
    assert "inactive_impulse_viol" in _viol(s2_run, d)


def test_penetrating_post_step_velocity_is_caught(s1_run):
    d = _copy(s1_run)
    k = 3000
    d["u"][k + 1, 3] -= 1e-5              # disk pushed into both fingers after the step
    assert "active_normal_velocity_viol" in _viol(s1_run, d)
