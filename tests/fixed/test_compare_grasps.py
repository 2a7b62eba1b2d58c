"""Fixed (welded) vs non-fixed (contact) grasp of the planar disk: physics of both and the sweep."""

import json

import numpy as np
import pytest

from nsmb.control.base import Sensors
from nsmb.model import Weld
from nsmb.studies.compare_grasps.scene import (
    DC_TOL,
    SLIP_TOL,
    _tip,
    breakdown,
    build_model,
    grasp_forces,
    run_pair,
    sweep,
)
from nsmb.studies.nonfixed_grasp.control import grasp_controller
from nsmb.studies.nonfixed_grasp.params import ARM_JOINTS, s1_params

T_FINAL = 0.35



def weld_forces_acceleration_level(p, model, q, u, tau) -> np.ndarray:
    """Constraint forces of the welded model from the acceleration-level closed-chain solve
    (Cholesky, Baumgarte-stabilised).

    Independent of the engine's step: ``M`` and ``h`` from the closed-form model of
    :mod:`nsmb.studies.nonfixed_grasp.kinematics`, the constraint ``g_B(q)`` from the scene's
    fingertip kinematics ``_tip`` (rows as the engine orders them: (x, y) of p_arm − p_disk per
    weld, then φ_arm − φ_disk − angle), ``W = ∂g_B/∂qᵀ`` and ``Ẇᵀu`` by central differences, and
    ``(Wᵀ M⁻¹ W) λ = −Ẇᵀ u − Wᵀ M⁻¹ h``. Returns λ (forces on the arms, N and N m).
    """
    from nsmb.studies.nonfixed_grasp.kinematics import mass_matrix, smooth_forces

    cons = model.constraints

    def g(qq):
        out = []
        c, phi = qq[2:4], qq[4]
        Rm = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
        for con, (i1, i2), base in zip(cons, ARM_JOINTS, (p.base1, p.base3), strict=True):
            out.extend(_tip(p, base, qq[i1], qq[i2]) - (c + Rm @ np.asarray(con.b_point)))
        for con, (i1, i2) in zip(cons, ARM_JOINTS, strict=True):
            if isinstance(con, Weld):
                out.append(qq[i1] + qq[i2] - phi - con.angle)
        return np.array(out)

    def jac(qq, eps=1e-6):
        return np.column_stack([(g(qq + eps * e) - g(qq - eps * e)) / (2 * eps)
                                for e in np.eye(len(qq))])  # fmt: skip

    q, u = np.asarray(q, float), np.asarray(u, float)
    WT = jac(q)
    eps = 1e-6
    WdTu = (jac(q + eps * u) - jac(q - eps * u)) / (2 * eps) @ u
    M = mass_matrix(p, q)
    hv = smooth_forces(p, q, u, np.asarray(tau, float))
    Minv_W = np.linalg.solve(M, WT.T)
    A = WT @ Minv_W
    return np.linalg.solve(A, -WdTu - WT @ np.linalg.solve(M, hv))


@pytest.fixture(scope="module")
def results():
    return sweep((0.0, 0.02, 0.1, 0.2), t_final=T_FINAL)


def test_static_grasp_both_models_balance_gravity(results):
    r = results[0]
    p = s1_params(step=0.0)
    assert r.fixed.n_unconverged == 0 and r.contact.n_unconverged == 0
    h = np.diff(r.fixed.t)[-1]
    F = -(r.fixed.lambda_b[-1, 0:2] + r.fixed.lambda_b[-1, 2:4]) / h  # weld forces on the disk
    np.testing.assert_allclose(F, [0.0, p.m_o * p.g], atol=1e-4)
    assert np.abs(r.fixed.u[-1]).max() < 1e-8  # welded: at rest (solver tolerance 1e-9 N s)
    assert np.abs(r.contact.u[-1]).max() < 1e-5  # contacts: still creeping at ~2e-6 at 0.35 s
    m = r.metrics
    assert m["max_dphi_rad"] < 1e-6 and max(m["slip_m"]) < 1e-6 and not m["contact_opened"]
    fn_c, _ = grasp_forces(p, r.contact, "contact")
    np.testing.assert_allclose(fn_c[-1, 0], fn_c[-1, 1], rtol=1e-6)  # symmetric (solver tol 1e-9)
    assert fn_c[-1, 0] > 0
    # the weld carries a moment a fingertip contact cannot: the squeeze turns into bending
    assert m["max_weld_moment_Nm"] > 1.0
    assert m["squeeze_before_step_fixed_N"] < 0 < m["squeeze_before_step_contact_N"]


def test_engine_weld_keeps_the_grasp_closed(results):
    p = s1_params()
    for r in results:
        q = r.fixed.q
        for (i1, i2), base in zip(((0, 1), (5, 6)), (p.base1, p.base3), strict=True):
            th12 = q[:, i1] + q[:, i2]
            rel = th12 - q[:, 4]
            assert np.abs(rel - rel[0]).max() < 1e-8  # weld angle held
            tip = np.column_stack(
                [
                    base[0] + p.l1 * np.cos(q[:, i1]) + p.l2 * np.cos(th12),
                    base[1] + p.l1 * np.sin(q[:, i1]) + p.l2 * np.sin(th12),
                ]
            )
            d = np.linalg.norm(tip - q[:, 2:4], axis=1)
            assert np.abs(d - (p.R + p.r_f)).max() < 1e-8  # fingertip stays on the disk


def test_sweep_finds_where_the_rigid_grasp_assumption_breaks(results):
    m = [r.metrics for r in results]
    assert [x["max_dc_m"] for x in m] == sorted(x["max_dc_m"] for x in m)
    assert m[0]["rigid_assumption_holds"]
    # 0.02 rad: no slip and no separation, but the disk rolls on the fingertips
    assert max(m[1]["slip_m"]) < SLIP_TOL and not m[1]["contact_opened"]
    assert m[1]["max_dphi_rad"] > 1e-2
    # 0.1 rad: the contact grasp slips, but the fingertips stay on the disk: its unloaded
    # steps are micro-releases (midpoint gaps below 1e-9 m), not openings
    assert max(m[2]["slip_m"]) > 10 * SLIP_TOL and not m[2]["contact_opened"]
    assert m[2]["max_dc_m"] > 10 * DC_TOL
    tc = results[2].contact
    unloaded = (tc.t[1:, None] > 0.05) & (tc.lambda_n <= 0.0)
    assert unloaded.any() and tc.gap[unloaded].max() < 1e-9
    # 0.2 rad: a fingertip lets go (the gap opens by millimetres)
    assert m[3]["contact_opened"] and results[3].contact.gap.max() > 1e-3
    b = breakdown(results)
    assert b["rigid_assumption_fails_at_step_rad"] == 0.02
    assert b["first_slip_step_rad"] == 0.1
    assert b["first_open_step_rad"] == 0.2


def test_engine_weld_forces_match_acceleration_level_solve():
    """Cross-check of the engine's weld impulses against the acceleration-level solve (planar)."""
    for step, t_end, rtol in ((0.0, 0.15, 1e-4), (0.05, 0.21, 2e-3)):
        p = s1_params(step=step)
        r = run_pair(p, t_end)
        tw, h = r.fixed, p.h
        qm, u = 0.5 * (tw.q[-2] + tw.q[-1]), tw.u[-1]
        ctrl = grasp_controller(p)
        ctrl.reset()
        tau = ctrl(tw.t[-2] + 0.5 * h, qm, u, Sensors(h=h))
        lam = weld_forces_acceleration_level(p, build_model(p, "weld"), qm, u, tau)
        eng = tw.lambda_b[-1] / h
        assert np.abs(lam - eng).max() < rtol * np.abs(eng).max()


def test_bad_input():
    with pytest.raises(ValueError, match="grasp"):
        build_model(s1_params(), "glue")
    with pytest.raises(ValueError, match="steps"):
        sweep(())


def test_cli_compare_grasps(tmp_path, capsys):
    # nsmb.cli.main in process: the command's --set, exit status and files are tested
    from nsmb.cli import main

    out = tmp_path / "cmp"
    status = main(["run", "compare-grasps", "--out", str(out), "--t-final", "0.25", "--set",
                   "steps=(0.0, 0.1)"])
    assert status == 0, capsys.readouterr().err
    files = ("compare_table.md", "compare_table.csv", "compare_summary.json",
             "fig_compare_grasps.png", "trajectory.npz", "pair_1_fixed/trajectory.npz")
    for f in files:
        assert (out / f).exists(), f
    s = json.loads((out / "compare_summary.json").read_text())
    assert s["breakdown"]["rigid_assumption_fails_at_step_rad"] == 0.1
    assert len((out / "compare_table.md").read_text().strip().splitlines()) == 4


def test_run_ending_before_the_step_is_a_clear_error():
    """A comparison that ends before the commanded step has nothing to compare: it is refused
    by name instead of failing inside the metrics (it used to raise a numpy reduction error)."""
    from nsmb.studies.compare_grasps.scene import sweep

    with pytest.raises(ValueError, match="t_final must exceed t_step"):
        sweep((0.0,), t_final=0.05)


def test_an_early_step_still_gives_a_table():
    """A step before the 0.1 s squeeze-settling window used to crash the table (None
    formatted as a number); the pre-step squeeze is now taken over the pre-step window."""
    from nsmb.studies.compare_grasps.scene import table_markdown

    res = sweep((0.0,), t_final=0.08, t_step=0.05)
    m = res[0].metrics
    assert m["squeeze_before_step_contact_N"] > 0.0
    assert "| 0.000 |" in table_markdown(res)
