"""The Puma + wall loop on the generic spatial Moreau step (nsmb.spatial) against the room's loop.

The midpoint step with an explicit Kelvin–Voigt force is, in the midpoint variables
``q_M,k``, the symplectic Euler step of :mod:`nsmb.studies.ft_impedance.plant`: from rest
(``q_M,0 = q_0``) the two runs are the same sequence, sampled half a step apart. With a
constant reference (study 1) they agree to round-off; with study 2's time-varying references
sampled at ``t_k + h/2`` instead of ``t_k`` the Table 2.1 metrics agree to ~1e-4.
"""

import numpy as np
import pytest

from nsmb.studies.ft_impedance.report import metrics
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, run


def test_setpoint_contact_transition_is_the_same_discrete_system():
    a = run(FTImpedanceConfig(study="setpoint", controller="finite-time", t_final=0.4))
    b = run(FTImpedanceConfig(study="setpoint", controller="finite-time", t_final=0.4,
                              loop="spatial"))
    n = len(b.t)
    assert n == len(a.t) - 1 and b.meta["integrator"] == "spatial-midpoint"
    np.testing.assert_allclose(b.t, a.t[:n] + 2.5e-4, atol=1e-12)
    np.testing.assert_allclose(b.q, a.q[:n], atol=1e-12)
    np.testing.assert_allclose(b.u, a.u[:n], atol=1e-9)
    np.testing.assert_allclose(b.f_n, a.f_n[:n], atol=1e-8)
    np.testing.assert_allclose(b.meta["kv_force"], -b.f_n, atol=1e-8)   # engine = sensor
    assert b.f_n.min() < -100 and b.xi.max() < 1e-9


def test_tracking_uncertain_metrics_agree():
    kw = dict(study="tracking", uncertainty=0.5, friction="off", seed=0, t_final=2.0)
    for ctl in ("linear", "finite-time"):
        ma = metrics(run(FTImpedanceConfig(controller=ctl, **kw)))
        mb = metrics(run(FTImpedanceConfig(controller=ctl, loop="spatial", **kw)))
        for key in ("max_quat", "max_pos", "iae_pos", "max_tau"):
            assert mb[key] == pytest.approx(ma[key], rel=2e-3), (ctl, key)
        # the force reference moves by at most sup|f_d'| h/2 = 5 N/s * 0.25 ms between the
        # two sampling instants
        df = 5.0 * 2.5e-4
        assert abs(mb["max_force"] - ma["max_force"]) <= 1.1 * df
        assert abs(mb["iae_force"] - ma["iae_force"]) <= 1.1 * df * 2.0


def test_spatial_loop_refuses_set_valued_friction():
    with pytest.raises(ValueError, match="friction"):
        run(FTImpedanceConfig(study="tracking", uncertainty=0.5, t_final=0.01, loop="spatial"))
