"""The Puma + wall loop on the engine's spatial Moreau step against the oracle's loop.

The oracle (``tests/ft/oracle_plant.py``, semi-implicit scheme) is a plain Python loop with the
controller object, independent of the engine. The midpoint step with an explicit
Kelvin–Voigt force is, in the midpoint variables ``q_M,k``, the oracle's symplectic Euler
step: from rest (``q_M,0 = q_0``) the two runs are the same sequence, sampled half a step
apart. With a constant reference (study 1) they agree to round-off; with study 2's
time-varying references sampled at ``t_k + h/2`` instead of ``t_k`` the Table 2.1 metrics
agree to ~1e-4. The engine runs the compiled law (the studies' default) unless said.
"""

import numpy as np
import pytest

from nsmb.studies.ft_impedance.report import metrics
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, build, run
from tests.ft.oracle_plant import simulate_arm


def oracle(cfg: FTImpedanceConfig, plant=None):
    """The oracle's semi-implicit loop on a study's setting (optionally another plant)."""
    p, wall, ctrl, q0 = build(cfg)
    return simulate_arm(p if plant is None else plant, wall, ctrl, q0, t_final=cfg.duration,
                        h=cfg.h, scheme="semi-implicit")


def test_setpoint_contact_transition_is_the_same_discrete_system():
    cfg = FTImpedanceConfig(study="setpoint", controller="finite-time", t_final=0.4)
    a = oracle(cfg)
    b = run(cfg)
    n = len(b.t)
    assert n == len(a.t) - 1 and b.meta["integrator"] == "engine-midpoint"
    np.testing.assert_allclose(b.t, a.t[:n] + 2.5e-4, atol=1e-12)
    np.testing.assert_allclose(b.q, a.q[:n], atol=1e-12)
    np.testing.assert_allclose(b.u, a.u[:n], atol=1e-9)
    np.testing.assert_allclose(b.f_n, a.f_n[:n], atol=1e-8)
    np.testing.assert_allclose(b.meta["kv_force"], -b.f_n, atol=1e-8)   # engine = sensor
    assert b.f_n.min() < -100 and b.xi.max() < 1e-9


def test_wall_force_is_the_compliant_law_at_every_step():
    """The wall's complementarity at every step of the engine run: the engine's Kelvin–Voigt
    force is ``k_e max(−φ(q_M), 0)`` (no force in free space, no pull), the law's sensor
    reads the same force, and the contact both closes and opens in the window."""
    cfg = FTImpedanceConfig(study="setpoint", controller="linear", t_final=0.6)
    b = run(cfg)
    f, gap = b.meta["kv_force"], b.meta["gap"]
    np.testing.assert_allclose(f, cfg.k_e * np.maximum(-gap, 0.0), rtol=1e-12, atol=1e-9)
    assert np.all(f >= 0.0) and np.all(f[gap > 0] == 0.0)
    np.testing.assert_allclose(-b.f_n, f, rtol=1e-12, atol=1e-9)
    closed = gap < 0
    assert np.any(closed[1:] & ~closed[:-1]) and np.any(~closed[1:] & closed[:-1])


def test_tracking_uncertain_metrics_agree():
    kw = dict(study="tracking", uncertainty=0.5, friction="off", seed=0, t_final=2.0)
    for ctl in ("linear", "finite-time"):
        cfg = FTImpedanceConfig(controller=ctl, **kw)
        ma = metrics(oracle(cfg))
        mb = metrics(run(cfg))
        for key in ("max_quat", "max_pos", "iae_pos", "max_tau"):
            assert mb[key] == pytest.approx(ma[key], rel=2e-3), (ctl, key)
        # the force reference moves by at most sup|f_d'| h/2 = 5 N/s * 0.25 ms between the
        # two sampling instants
        df = 5.0 * 2.5e-4
        assert abs(mb["max_force"] - ma["max_force"]) <= 1.1 * df
        assert abs(mb["iae_force"] - ma["iae_force"]) <= 1.1 * df * 2.0


def _pair(h: float, viscous: bool, tol: float = 1e-9, t_final: float = 1.0):
    """Study 1 with 50 % uncertainty (the plant with set-valued joint friction, saturated
    torques) on the oracle's loop and on the engine; ``viscous=False`` drops the plant's
    viscous friction (the Coulomb terms and the offset stay)."""
    from nsmb.robots import JointFriction
    from nsmb.studies.ft_impedance.engine import simulate_arm_engine

    cfg = FTImpedanceConfig(study="setpoint", controller="finite-time", uncertainty=0.5,
                            seed=0, h=h, t_final=t_final)
    plant, wall, ctrl, q0 = build(cfg)
    f = plant.friction
    assert f.smoothing == 0.0 and np.all(f.coulomb > 0)  # set-valued on every joint
    if not viscous:
        plant = plant.replace(friction=JointFriction(np.zeros(6), f.coulomb, f.offset))
    a = oracle(cfg, plant)
    b = simulate_arm_engine(plant, wall, build(cfg)[2], q0, t_final=t_final, h=h, tol=tol)
    return a, b


def test_set_valued_friction_without_viscous_term_is_the_same_discrete_system():
    """Without the viscous term the oracle's step (explicit offset, set-valued Coulomb
    friction solved on ``u⁺`` with ``M(q_k)``) and the engine's midpoint step (the friction
    as box rows with ``M(q_M)``) are, in the midpoint variables, one discrete system: they
    differ by the friction solvers' tolerances only (the engine's natural-map residual
    ``tol = 1e-11``, the oracle's PGS stop at ``|ΔP| <= 1e-12``). Accumulated linearly over the
    2000 steps, per-step impulse errors of 1e-11 N m s through ``M⁻¹`` (smallest diagonal
    0.17 kg m²) give ``|Δu| <= 2000 · 1e-11 / 0.17 ≈ 1.2e-7`` rad/s and ``|Δq| <= 1 s ·
    1.2e-7`` rad."""
    a, b = _pair(5e-4, viscous=False, tol=1e-11)
    n = len(b.t)
    assert a.friction_unconverged == 0 and b.friction_unconverged == 0
    np.testing.assert_allclose(b.q, a.q[:n], rtol=0, atol=1.2e-7)
    np.testing.assert_allclose(b.u, a.u[:n], rtol=0, atol=1.2e-7)
    # the wall force 1e5 N/m × |Δp| (|Δp| <= 1 m × |Δq|)
    np.testing.assert_allclose(b.f_n, a.f_n[:n], rtol=0, atol=1e5 * 1.2e-7)
    assert a.f_n.min() < -40  # the contact transition is in the window


def test_set_valued_friction_on_the_engine_path_meets_the_relay_law():
    """Every step's joint friction impulses on the engine: ``|Λ_F| <= h τ_c``; a row
    below the bound (sticking) has ``θ̇_E = 0`` to the step tolerance (1e-9, impulse units
    over ``M`` ~ 0.2–4 kg m²: 1e-8 rad/s); a slipping joint has ``Λ_F = −h τ_c sign θ̇_E``."""
    h = 5e-4
    _, b = _pair(h, viscous=True, t_final=0.5)
    lf = b.meta["lambda_f"]
    bound = h * np.asarray(b.meta["joint_coulomb"][0])
    ue = b.meta["u_steps"][1:]  # u_E of step k
    assert lf.shape == ue.shape == (len(b.t), 6)
    assert b.friction_unconverged == 0 and b.meta["max_residual"] <= 1e-9
    assert np.all(np.abs(lf) <= bound * (1 + 1e-12))
    stick = np.abs(lf) < bound * (1 - 1e-6)
    assert 0.1 < stick.mean() < 0.9, stick.mean()  # both regimes occur
    assert np.all(np.abs(ue[stick]) <= 1e-8), np.abs(ue[stick]).max()
    slip = np.abs(ue) > 1e-8
    np.testing.assert_allclose(lf[slip], -np.broadcast_to(bound, lf.shape)[slip]
                               * np.sign(ue[slip]), rtol=1e-6)


def test_engine_agrees_with_the_oracle_to_first_order_in_h():
    """With the viscous term the two steps differ: the oracle takes it implicitly
    (``M + h diag(τ_visc)``), the engine explicitly at ``u_A``; per step that is
    ``O(h² τ_visc M⁻¹ θ̈)``, over a run ``O(h)``. Halving ``h`` halves the largest
    differences of the wall force and of the joint velocities over the contact transition
    (the force peaks at 58 N): the test asks for a ratio between 1.6 and 2.6 (first order:
    2; second order would give 4)."""
    d = {}
    for h in (5e-4, 2.5e-4):
        a, b = _pair(h, viscous=True)
        n = len(b.t)
        assert a.friction_unconverged == 0 and b.friction_unconverged == 0
        d[h] = (np.abs(b.f_n - a.f_n[:n]).max(), np.abs(b.u - a.u[:n]).max())
    for i in range(2):
        ratio = d[5e-4][i] / d[2.5e-4][i]
        assert 1.6 < ratio < 2.6, (i, d)
