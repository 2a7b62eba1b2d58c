"""The robustness quantities of thesis Sec. 2.6 and the max force error of Table 2.1.

* ``Ξ = v̇ − u`` logged by the loops equals (2.71) evaluated from the two models;
  ``Ξ̃ = 𝔗Ξ``, ``‖𝔗‖ = 1`` (2.86); the bound (2.90) holds along nominal and perturbed runs.
* In study 2 the normal force error is a memoryless function of the normal component of
  ``Ξ``: the wall is stiff (``r_n = f/k_e``, so ``r̈_n ≈ 0``), hence ``u_n ≈ −Ξ_n`` and
  ``G(e_f) ≈ Ξ_n`` with ``G(e) = e + sig(e)^α1`` (FT, (2.56)), ``2e`` (linear, (2.56) at α1 = 1)
  or ``e`` (the (2.47) reading). ``G_FT(e) < 2e`` for ``|e| > 1`` N, which is why the FT
  maximum can exceed the linear one when ``|Ξ_n|`` peaks above 2 m/s².
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from nsmb.robots import JointFriction
from nsmb.studies.ft_impedance.engine import simulate_arm_engine
from nsmb.studies.ft_impedance.robust import robustness, xi_from_models
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, build, run


def _run(study="tracking", t_final=5.0, **kw):
    cfg = FTImpedanceConfig(study=study, t_final=t_final, **kw)
    plant, wall, ctrl, q0 = build(cfg)
    return run(cfg), plant, ctrl, cfg


@pytest.fixture(scope="module")
def study2():
    """Study 2, 50 % uncertainty, seed 0, first 5 s (contains both controllers' peaks)."""
    return {(ctl, ft): _run(controller=ctl, uncertainty=0.5, seed=0, force_term=ft)
            for ctl, ft in (("linear", "double"), ("linear", "single"),
                            ("finite-time", "double"))}


def _G(e, ctl, ft):
    if ctl == "finite-time":
        return e + np.sign(e) * np.abs(e) ** 0.4
    return 2 * e if ft == "double" else e


def test_logged_xi_is_2_71_from_the_models():
    """Smooth friction on the engine: every force of the step is explicit at ``(q_M, u_A)``,
    so the step's mean acceleration ``(u_E − u_A)/h`` is the pointwise ``θ̈`` there and
    the logged ``v̇ − u`` equals (2.71) from the two models to round-off."""
    cfg = FTImpedanceConfig(study="tracking", controller="finite-time", uncertainty=0.5,
                            seed=1, t_final=0.3)
    plant, wall, ctrl, q0 = build(cfg)
    f = plant.friction
    plant = plant.replace(friction=JointFriction(f.viscous, f.coulomb, f.offset,
                                                 smoothing=200.0))
    res = simulate_arm_engine(plant, wall, ctrl, q0, t_final=cfg.duration, h=cfg.h)
    assert res.meta["joint_coulomb"] == ()  # smooth: no box rows
    assert not res.saturated.any()
    model = ctrl.model.chain
    for k in range(0, len(res.t), 60):
        ref = xi_from_models(plant, model, ctrl.frame.J_r, res.q[k], res.u[k], res.u_task[k],
                             plant.friction.torque(res.u[k]))
        np.testing.assert_allclose(res.xi_vec[k], ref, rtol=1e-9, atol=1e-9)
    assert np.abs(res.xi_vec).max() > 1.0          # the perturbation is not negligible


def test_nominal_xi_vanishes_in_the_thesis_mode():
    """App. B.1 (exact model, no friction, no saturation) on the engine: the law decouples
    the arm exactly, ``Ξ = 0`` to round-off, in study 2 and through study 1's contact
    transition (the engine's wall force and the sensor's are the same number)."""
    res = _run(controller="finite-time", t_final=1.0)[0]
    assert res.xi.max() < 1e-9 and res.xi_tilde.max() < 1e-9
    res = _run(study="setpoint", controller="finite-time", t_final=1.0)[0]
    assert res.f_n.min() < -100 and (res.f_n == 0).any()  # free motion and contact
    assert res.xi.max() < 1e-9 and res.xi_tilde.max() < 1e-9


def test_xi_tilde_and_bound_2_90(study2):
    """‖Ξ̃‖ ≤ ‖Ξ‖ (‖𝔗‖ = 1) and ‖Ξ̃‖ ≤ ϱ(x, t) on every in-contact sample, nominal and perturbed."""
    runs = list(study2.values()) + [_run(controller="linear", t_final=1.0)]
    for res, plant, ctrl, cfg in runs:
        xt = np.linalg.norm(res.xi_tilde, axis=1)
        assert np.all(xt <= res.xi * (1 + 1e-12) + 1e-15)
        rb = robustness(res, plant, ctrl.model.chain, ctrl, cfg.k_e, stride=25, n_uniform=100)
        s = rb["summary"]
        assert s["samples_in_scope"] == s["samples"]           # study 2 stays in contact
        assert s["violations_in_scope"] == 0
        assert np.all(rb["xi_tilde_norm"] <= rb["varrho"])
        b = rb["bounds"]
        assert 0 < b["M_m"] < b["M_M"] and b["Jinv_M"] >= 1 / b["J_M"]
        if cfg.uncertainty == 0:
            assert b["alpha_M"] < 1e-12 and s["max_xi_tilde"] < 1e-9
        else:
            assert 0.05 < b["alpha_M"] < 1 and s["max_xi_tilde"] > 1.0


def test_force_error_follows_the_normal_disturbance_through_the_force_law(study2):
    peaks = {}
    for (ctl, ft), (res, *_rest) in study2.items():
        e_f = res.f_n - res.f_d
        xin = res.xi_vec[:, 0]
        k = int(np.argmax(np.abs(e_f)))
        # quasi-static: G(e_f) = Xi_n up to the damping and r_n'' terms
        assert abs(_G(e_f[k], ctl, ft) - xin[k]) < 0.03 * abs(xin[k]), (ctl, ft)
        assert np.median(np.abs(_G(e_f, ctl, ft) - xin)) < 0.1
        peaks[ctl, ft] = (abs(e_f[k]), np.abs(xin).max())
    xi_lin, xi_ft = peaks["linear", "double"][1], peaks["finite-time", "double"][1]
    # both controllers see the same peak normal disturbance (~3.2 m/s^2) ...
    assert abs(xi_lin / xi_ft - 1) < 0.1 and xi_ft > 2.0
    # ... and the force law maps it: FT's G(e) = e + e^0.4 < 2e above 1 N
    e_ft = brentq(lambda e: e + e**0.4 - xi_ft, 0, 10)
    assert peaks["finite-time", "double"][0] == pytest.approx(e_ft, rel=0.05)
    assert peaks["finite-time", "double"][0] > 1.0
    assert peaks["linear", "double"][0] < peaks["finite-time", "double"][0]
    assert peaks["linear", "single"][0] > 1.3 * peaks["finite-time", "double"][0]
