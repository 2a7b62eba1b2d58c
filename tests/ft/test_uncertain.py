"""Uncertain-model checks: the uncertain studies reproduce Table 2.1's direction and magnitude.

Perturbed controller model (seeded U[0.5, 1.5] factors), uncompensated thesis-form joint
friction, torque saturation; semi-implicit Euler with a 0.5 ms ZOH controller (the thesis's
setting). Three seeds here (the full 10-seed ensemble is ``problems/ft_impedance_table.py``).
"""

import pytest

from nsmb.studies.ft_impedance.report import metrics
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, run

SEEDS = (0, 1, 2)


def _pair(study, seed):
    out = {}
    for ctl in ("linear", "finite-time"):
        r = run(FTImpedanceConfig(study=study, controller=ctl, uncertainty=0.5, seed=seed))
        m = metrics(r)
        m["peak_force"] = -r.f_n.min()
        m["friction_unconverged"] = r.friction_unconverged
        out[ctl] = m
    return out


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_u_study2_table_2_1_ratios(seed):
    m = _pair("tracking", seed)
    lin, ft = m["linear"], m["finite-time"]
    assert lin["friction_unconverged"] == ft["friction_unconverged"] == 0
    # U1: no exact convergence under uncertainty
    assert ft["final_pos"] > 1e-6 and ft["final_quat"] > 1e-6
    # U2: >= 5x smaller max and IAE of quaternion difference and position error (thesis 19x, 73x)
    for key in ("max_quat", "iae_quat", "max_pos", "iae_pos"):
        assert lin[key] / ft[key] >= 5.0, key
    # and the same order of magnitude as the thesis's ratios
    assert 19 / 4 < lin["max_quat"] / ft["max_quat"] < 19 * 4
    assert 73 / 4 < lin["max_pos"] / ft["max_pos"] < 73 * 4
    # U3: the force error is smaller with FT (integral measure), by a smaller factor than position
    r_force = lin["iae_force"] / ft["iae_force"]
    assert 1.0 < r_force < lin["iae_pos"] / ft["iae_pos"]
    # U5: torques within ±25 % of each other
    for key in ("max_tau", "rms_tau"):
        assert 0.75 < ft[key] / lin[key] < 1.25, key
    # same order of magnitude as Table 2.1's absolute values
    assert 0.03 < lin["max_pos"] < 0.3 and 2e-4 < ft["max_pos"] < 4e-3
    assert 25 < lin["max_tau"] < 100 and 25 < ft["max_tau"] < 100


@pytest.mark.slow
def test_u_study1_contact_transition():
    """U1, U2, U4, U6 on study 1 (3 seeds)."""
    for seed in SEEDS:
        m = _pair("setpoint", seed)
        lin, ft = m["linear"], m["finite-time"]
        assert ft["final_pos"] > 1e-7 and lin["final_pos"] > 1e-7           # U1
        assert lin["final_pos"] / ft["final_pos"] > 10                       # U2
        assert lin["final_quat"] / ft["final_quat"] > 10
        # U4: the lower peak; FT/linear is 0.62-0.72 over seeds 0-9 with the K_f e_f baseline
        # (0.15-0.21 with 2 K_f e_f)
        assert ft["peak_force"] < 0.8 * lin["peak_force"]
        assert ft["iae_force"] < lin["iae_force"]
        for mm in (lin, ft):                                                 # U6
            assert 0 < mm["saturated_fraction"] < 0.05
