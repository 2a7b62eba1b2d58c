"""Fixed grasp through the spatial engine (welds in the step problem) — check B12 and drift.

B12 here: the engine closure (Moreau midpoint step, welds as bilateral rows solved by prox)
against the independent acceleration-level solve (Cholesky + Baumgarte): object
trajectories agree to 1e-6 m over 0.1 s at h = 1e-4, and the difference is first order in h.
"""

import numpy as np
import pytest

from nsmb.control.cascade_tuning import lemma35_W
from nsmb.studies.fixed_grasp.engine_closure import simulate_engine, spatial_model
from nsmb.studies.fixed_grasp.scene import build, simulate
from tests.fixed.oracle_accel import simulate_joint_space


def _pair(h, t_final=0.1):
    rec = int(round(1e-3 / h))
    s, c, _, _ = build()
    a = simulate_engine(s, c, h=h, t_final=t_final, record_every=rec)
    s, c, _, _ = build()
    b = simulate_joint_space(s, c, h=h, t_final=t_final, record_every=rec)
    return a, b


def test_B12_engine_closure_vs_acceleration_level_solve():
    d = {}
    for h in (2e-4, 1e-4):
        a, b = _pair(h)
        assert a.status == "ok" and b.status == "ok"
        np.testing.assert_allclose(a.t, b.t, atol=1e-12)
        d[h] = np.abs(a.chi_o - b.chi_o).max()
        eng = a.meta["engine"]
        assert eng["unconverged_steps"] == 0 and eng["max_residual"] <= 1e-9
        # the engine's closure drift is O(h²) and far below the Baumgarte solve's
        assert eng["max_drift_p"] < 0.05 * b.e_p.max()
    assert d[1e-4] < 1e-6  # spec B12 tolerance (measured 6.5e-7 m)
    assert 1.6 < d[2e-4] / d[1e-4] < 2.5  # first order in h (measured 1.30e-6 / 6.5e-7)


def test_engine_model_is_the_closed_chain():
    system, _, _, _ = build()
    m, s0 = spatial_model(system)
    assert m.n_u == 18 and m.n_bilateral == 12 and len(m.kelvin_voigt) == 1
    # at t = 0 the welds are closed exactly and the object frame sits at χ_o(0)
    from nsmb.spatial import step as S
    from nsmb.spatial.kinematics import chain_fk, frames_at, weld_rows

    fl = m.flatten()
    w = S.make_work(fl)
    chain_fk(fl, s0.q, w.Tbuf, w.qbuf)
    frames_at(fl, s0.q, w.Tbuf, w.FP, w.FR, w.FJ, True)
    weld_rows(fl, w.FP, w.FR, w.FJ, w.gB, w.WB, True)
    assert np.abs(w.gB).max() < 1e-12
    # weld rows = J_object_frame − J_arm: the arm block is −J_i (geometric Jacobian)
    from nsmb.robots import jacobian
    from nsmb.robots.models import coop_arm_pair

    for i, c in enumerate(coop_arm_pair()):
        np.testing.assert_allclose(w.WB[6 * i:6 * i + 6, 6 * i:6 * i + 6],
                                   -jacobian(c, s0.q[6 * i:6 * i + 6]), atol=1e-12)


def test_solver_choice_is_honoured():
    a, _ = simulate(t_final=0.003, record_every=1)
    b, p = simulate(solver="clarabel", t_final=0.003, record_every=1)
    assert p["solver"] == "clarabel" and b.meta["solver"] == "clarabel"
    assert b.meta["engine"]["unconverged_steps"] == 0
    np.testing.assert_allclose(b.chi_o, a.chi_o, atol=1e-10)
    c, _ = simulate(solver="cholesky", t_final=0.003, record_every=1)
    assert c.meta["engine"]["direct_steps"] == 30 and c.meta["engine"]["max_residual"] < 1e-14
    np.testing.assert_allclose(c.chi_o, a.chi_o, atol=1e-10)
    with pytest.raises(ValueError, match="planar-only"):
        simulate(solver="lemke", t_final=0.001)
    with pytest.raises(ValueError, match="closure"):
        build(closure="accel")  # the acceleration-level solve is the tests' oracle only
    with pytest.raises(ValueError, match="bilateral_beta"):
        build(bilateral_beta=1.5)


def test_lemma35_W_formula():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    S1 = A @ A.T + 6 * np.eye(6)
    B = rng.normal(size=(6, 6))
    S2 = B @ B.T + 6 * np.eye(6)
    from scipy.spatial.transform import Rotation

    R1r = Rotation.from_rotvec([0.3, -0.2, 0.1]).as_matrix()
    R1d = Rotation.from_rotvec([0.01, 0.02, -0.015]).as_matrix() @ R1r
    p12 = np.array([-0.068404, 0.0, 0.187939])
    w = lemma35_W(S1, S2, R1d, R1r, p12)
    # third row of (3.110) = (R_1d p) × (R_1r p) (App. E)
    np.testing.assert_allclose(w.W[2], np.cross(R1d @ p12, R1r @ p12), atol=1e-14)
    assert w.dR_norm > 0 and abs(w.det_normalized) <= 1.0
    assert lemma35_W(S1, S2, R1r, R1r, p12).det == 0.0  # ΔR̃_1 = 0: W vanishes (t = 0)


def test_compiled_controller_matches_the_python_controller():
    # the compiled law inside the engine loop (nsmb.control.cascade_law) vs the
    # CascadeController object + Python glue
    a, _ = simulate(t_final=0.02, record_every=5)
    b, _ = simulate(t_final=0.02, record_every=5, compiled=False)
    assert a.meta["controller_path"] == "compiled" and b.meta["controller_path"] == "python"
    for key in ("chi_o", "q", "x_od", "h_Iid"):
        np.testing.assert_allclose(getattr(a, key), getattr(b, key), rtol=0, atol=1e-12)
    # weld wrenches: equal to the step problem's tolerance (1e-9 N s residual / h)
    np.testing.assert_allclose(a.h, b.h, rtol=0, atol=1e-4)
    assert a.meta["lemma35_W"]["samples"] == b.meta["lemma35_W"]["samples"]
