"""The fixed grasp's environment (3.119) with each contact model (``--set contact=...``).

Short runs (h = 4e-4 to 0.7 s: free motion, contact at ≈ 0.5 s, force settling) through the
same compiled engine/controller as the scene's other tests. The implicit compliant row without
friction reproduces the explicit thesis force; with friction the Coulomb bound holds at every
step and the object's impulse balance (which includes the row's impulse) closes; the rigid plane
is not penetrated.
"""

import json

import numpy as np
import pytest

from nsmb.overrides import parse_assignments
from nsmb.studies.fixed_grasp.scene import DEFAULTS, build, simulate, summarize

H, T = 4e-4, 0.7


@pytest.fixture(scope="module")
def runs():
    out = {}
    cases = (("kv", {}), ("row0", {"contact": "kelvin-voigt-coulomb", "mu_env": 0.0}),
             ("row", {"contact": "kelvin-voigt-coulomb"}), ("rigid", {"contact": "rigid"}))
    for name, over in cases:
        res, p = simulate(h=H, t_final=T, record_every=2, **over)
        out[name] = (res, summarize(res, f_contact=p["f_contact"], b_env=p["b_env"]), p)
    return out


@pytest.fixture(scope="module")
def saved(runs, tmp_path_factory):
    """The run directories of ``kv`` and ``row`` written by ``save_trajectory`` (what
    ``nsmb run`` writes); the tests only read them, so each is written once."""
    from nsmb.studies.fixed_grasp.scene import save_trajectory

    root = tmp_path_factory.mktemp("saved")
    return {name: save_trajectory(runs[name][0], root / name, runs[name][2])
            for name in ("kv", "row")}


def test_frictionless_row_reproduces_the_explicit_thesis_force(runs):
    kv, s_kv, _ = runs["kv"]
    row, s_row, p = runs["row0"]
    assert p["mu_env"] == 0.0 and s_row["environment"]["max_friction_force"] == 0.0
    assert row.status == "ok" and s_row["engine"]["unconverged_steps"] == 0
    assert s_row["first_contact_t"] == s_kv["first_contact_t"]
    # same s_env, b_env: the end-of-step force vs the force at (q_M, u_A) differ at O(h)
    assert np.abs(row.chi_o - kv.chi_o).max() < 3e-7  # m (measured 9.9e-8 over 1 s)
    assert np.abs(row.h_ext[:, 2] - kv.h_ext[:, 2]).max() < 0.1  # N (of 5; measured 0.076)
    assert abs(s_row["end_h_ext_z"] + 5.0) < 0.01
    assert s_row["contact_force_1pct_settled_t"] < 0.65


def test_frictional_row_respects_coulomb_and_the_object_balance(runs):
    res, s, p = runs["row"]
    env = s["environment"]
    assert p["mu_env"] == 0.3 and env["contact"] == "kelvin-voigt-coulomb"
    assert res.status == "ok" and s["engine"]["unconverged_steps"] == 0
    assert s["engine"]["max_residual"] <= 1.6e-8 * (1 + 1e-9)  # auto tol at h = 4e-4
    assert env["max_friction_force"] > 0.1  # the plane does carry a tangential load
    assert env["max_friction_ratio"] <= 1.0 + 1e-6
    # impulse-momentum balance of the object, with the row's impulse at the contact point
    assert s["max_newton_euler_residual"] < 1e-9
    assert abs(s["end_h_ext_z"] + 5.0) < 0.05
    assert res.h_ext[res.sigma == 0, :].max() == 0.0  # no force while separated


def test_trajectory_file_carries_the_rows_tangential_impulse(runs, saved):
    from nsmb.trajectory import Trajectory

    # the file save_trajectory writes: as_trajectory(res, z_env, 0.1, {"problem":
    # "fixed-grasp", "parameters": p}), written and read back
    res, _, p = runs["row"]
    tr = Trajectory.load(saved["row"] / "trajectory.npz")
    ln, lt = tr.lambda_n[:, 0], np.linalg.norm(tr.lambda_t, axis=1)
    assert lt.max() / (2 * H) > 0.1  # the plane carries a tangential load (N; record_every=2)
    assert np.all(lt <= p["mu_env"] * ln * (1 + 1e-6) + 1e-15)  # inside the Coulomb cone
    assert np.all(lt[ln == 0.0] == 0.0)
    # the thesis's explicit force has no friction
    assert np.abs(Trajectory.load(saved["kv"] / "trajectory.npz").lambda_t).max() == 0.0


@pytest.mark.parametrize("name", ["row", "rigid"])
def test_per_step_impulses_satisfy_the_contact_law(runs, name):
    # every step of the run (contact_steps): Λ_N ≥ 0 ⊥ ξ_N ≥ 0 and the Coulomb disk, within
    # each step's recorded natural-map residual; ξ_N = γ_N (rigid, e_N = 0) or the compliant
    # row's γ_N + Λ_N/(h s) + k g/s
    res, _, p = runs[name]
    s = res.contact_steps
    ln, lt, xi, gt, r = s["lambda_n"], s["lambda_t"], s["xi_n"], s["gamma_t"], s["residual"]
    a = s["active"] > 0
    # xi_n is recomputed from the step's rounded terms (gamma_N, and Lambda_N/(h s) + k g/s for
    # the compliant row, s = d + h k/2): besides the solver's residual it carries the round-off
    # of that sum, a few ulps of its terms, which an exact (direct) solve's residual of 1e-17
    # does not cover
    terms = np.abs(s["gamma_n"])
    if name == "row":
        s_c = p["b_env"] + 0.5 * H * p["s_env"]
        terms = terms + ln / (H * s_c) + p["s_env"] * np.abs(s["gap"]) / s_c
    r = r + 8 * np.finfo(float).eps * terms
    assert len(ln) == res.steps == round(T / H) and np.allclose(np.diff(s["t"]), H)
    assert a.sum() > 400 and np.count_nonzero(ln > 0) > 400  # in contact from ≈ 0.5 s
    assert np.all(ln >= 0.0) and np.all(r <= 1.6e-8 * (1 + 1e-9))
    assert np.all(ln[~a] == 0.0) and np.all(lt[~a] == 0.0) and np.all(s["gap"][~a] > 1e-9)
    lt_n = np.linalg.norm(lt, axis=1)
    assert np.all(lt_n <= p["mu_env"] * ln + r + 1e-15)  # inside the Coulomb disk
    assert lt_n.max() > 0.1 * H  # the plane carries a tangential load (> 0.1 N)
    assert np.all(xi[a] >= -r[a] - 1e-15)
    assert np.all(np.abs(np.minimum(ln[a], xi[a])) <= r[a] + 1e-15)  # complementarity
    assert np.all(ln[a] * np.abs(xi[a]) <= r[a] * np.maximum(ln[a], np.abs(xi[a])) + 1e-30)
    # sticking inside the disk: no slip; slipping: on the disk's rim, opposing the slip
    gt_n = np.linalg.norm(gt, axis=1)
    stick = a & (lt_n < p["mu_env"] * ln - 2 * r)
    assert stick.sum() > 400 and np.all(gt_n[stick] <= r[stick] + 1e-15)
    slip = a & (gt_n > 1e-6)
    assert slip.sum() >= 1  # the landing step
    assert np.all(lt_n[slip] >= p["mu_env"] * ln[slip] - r[slip])
    assert np.all(np.sum(lt[slip] * gt[slip], axis=1) < 0.0)


def test_trajectory_intervals_are_the_sums_of_the_steps(runs, saved):
    from nsmb.trajectory import Trajectory

    for name in ("kv", "row"):
        res, _, p = runs[name]
        out = saved[name]
        tr = Trajectory.load(out / "trajectory.npz")
        with np.load(out / "contact_steps.npz") as z:
            s = {k: z[k] for k in z.files}
        idx = s["record_steps"]
        assert len(idx) == len(tr.t) and idx[-1] == res.steps
        np.testing.assert_allclose(s["t"][idx], tr.t, rtol=0, atol=1e-12)
        for j in range(len(idx) - 1):  # the interval's impulse = Σ of its steps' impulses
            a, b = idx[j], idx[j + 1]
            assert tr.lambda_n[j, 0] == pytest.approx(s["lambda_n"][a:b].sum(), abs=1e-15)
            np.testing.assert_allclose(tr.lambda_t[j], s["lambda_t"][a:b].sum(axis=0),
                                       rtol=0, atol=1e-15)
        k = idx[:-1]
        # independent paths: with the row, the recorded wrench h_ext at a record is that step's
        # mean contact force (kv: the force at the recorded state, checked step by step below);
        # the gap the step tested is the object's height at q_M = q_A + (h/2) u_A
        if name == "row":
            np.testing.assert_allclose(s["lambda_n"][k] / H, -res.h_ext[:-1, 2], rtol=0,
                                       atol=1e-9)
            np.testing.assert_allclose(s["lambda_t"][k] / H, -res.h_ext[:-1, 0:2], rtol=0,
                                       atol=1e-9)
        z_M = res.chi_o[:-1, 2] + 0.5 * H * res.nu_o[:-1, 2]
        np.testing.assert_allclose(s["gap"][k], z_M - 0.1 - p["z_env"], rtol=0, atol=1e-14)
    # the explicit thesis force (3.119) at (q_M, u_A), step by step: Λ_N = h (−s g − b ġ) in
    # contact (ġ = the previous step's γ_N), 0 when separated
    res, _, p = runs["kv"]
    s = res.contact_steps
    g, gn, ln = s["gap"][1:], s["gamma_n"][:-1], s["lambda_n"][1:]
    f = np.where(g <= 0.0, -p["s_env"] * g - p["b_env"] * gn, 0.0)
    assert np.count_nonzero(g <= 0.0) > 400
    np.testing.assert_allclose(ln, H * f, rtol=0, atol=1e-12)
    assert "xi_n" not in s and np.all(s["lambda_t"] == 0.0)


def test_rigid_plane_is_not_penetrated(runs):
    res, s, _ = runs["rigid"]
    assert res.status == "ok" and s["engine"]["unconverged_steps"] == 0
    assert s["first_contact_t"] == runs["kv"][1]["first_contact_t"]
    # velocity-level Signorini: only the impact step's penetration (measured 2.7e-6 m)
    assert s["environment"]["max_penetration"] < 3e-6
    assert s["max_newton_euler_residual"] < 1e-9
    # the controller commands 0.5 mm below the surface (its model (3.120) with s_env): a rigid
    # plane never yields it and the pressing force keeps growing (≈ 5 kN/s, docs/fixed-grasp.md)
    after = res.t > 0.55
    assert np.all(np.diff(res.h_ext[after, 2]) < 0.0) and res.h_ext[-1, 2] < -100.0


def test_contact_option_is_parsed_and_checked():
    sets = parse_assignments(["contact=rigid", "mu_env=auto"], DEFAULTS)
    assert build(**sets)[3]["mu_env"] == 0.3
    sets = parse_assignments(["contact=kelvin-voigt-coulomb", "mu_env=0.5"], DEFAULTS)
    assert build(**sets)[3]["mu_env"] == 0.5
    assert build()[3]["mu_env"] == 0.0 and build()[3]["contact"] == "kelvin-voigt"
    for over, word in (({"contact": "soft"}, "contact must be one of"),
                       ({"contact": "rigid", "mu_env": -1.0}, "mu_env"),
                       ({"contact": "rigid", "mu_env": "x"}, "mu_env"),
                       ({"mu_env": 0.3}, "frictionless")):
        with pytest.raises(ValueError, match=word):
            build(**over)


def test_comparison_script_rows(tmp_path):
    # the table of docs/fixed-grasp.md comes from this script; a 0.1 s run (free motion only)
    from problems.fixed_grasp_contact_models import MODELS, main

    assert main(["--out", str(tmp_path), "--set", "t_final=0.1", "h=4e-4", "s_env=1e4"]) == 0
    rows = json.loads((tmp_path / "fixed_grasp_contact_models.json").read_text())
    assert [r["model"] for r in rows] == [m[0] for m in MODELS]
    assert rows[0]["dev_chi"] == 0.0 and all(r["status"] == "ok" for r in rows)
    # no contact before 0.5 s: every model gives the same free motion
    assert max(r["dev_chi"] for r in rows) < 1e-12
    md = (tmp_path / "fixed_grasp_contact_models.md").read_text().strip().splitlines()
    assert len(md) == 2 + len(MODELS)
    with pytest.raises(SystemExit, match="unknown key 'mu'"):
        main(["--out", str(tmp_path), "--set", "mu=1"])


def test_trajectory_weld_impulses_close_the_objects_momentum(runs, saved):
    # trajectory.npz's lambda_b per interval is the sum of the interval's weld impulses: with
    # the interval's contact impulse and gravity it is the change of the object's linear
    # momentum, m Δv = Σ_k (f_1 + f_2 + Λ_c)_k + m g Δt (each step's balance is exact, the
    # velocity update applies the solved impulses; measured 9e-17 N s; one recorded step's
    # wrench × the interval misses by 3e-5 N s of ≤ 9e-5)
    from nsmb.studies.fixed_grasp.engine_closure import spatial_model
    from nsmb.studies.fixed_grasp.scene import build
    from nsmb.trajectory import Trajectory

    for name in ("kv", "row"):
        res, _, p = runs[name]
        system = build(**{k: p[k] for k in ("contact", "mu_env")})[0]
        model, _ = spatial_model(system, p["contact"], p["mu_env"])
        tr = Trajectory.load(saved[name] / "trajectory.npz")
        dt = np.diff(tr.t)
        assert tr.lambda_b.shape == (len(dt), 12) and np.allclose(dt, 2 * H)
        P = tr.lambda_b[:, 0:3] + tr.lambda_b[:, 6:9] + system.obj.mass * np.outer(
            dt, model.gravity)
        P[:, 2] += tr.lambda_n[:, 0]
        P[:, 0:2] += tr.lambda_t
        dp = system.obj.mass * np.diff(tr.u[:, 12:15], axis=0)  # object centre velocity
        f_w = tr.lambda_b[:, 0:3] + tr.lambda_b[:, 6:9]
        assert np.abs(f_w[:, 2]).max() > 5e-4  # the welds carry the object (≈ 1 N · 2h)
        np.testing.assert_allclose(dp, P, rtol=0, atol=1e-14)


def test_trajectory_weld_impulses_are_the_per_step_record(runs, saved):
    # the same run recorded at every step: each interval is one step, whose recorded wrench
    # h = Λ_B/h (force and moment per arm) gives lambda_b = h·h_rec; recorded every 2 steps,
    # the interval's lambda_b is the sum of the two steps' (moments included). The run
    # recorded every 2 steps is the module's "kv" run (the same simulate call) and its
    # lambda_b that of its trajectory file (as_trajectory's, written and read back)
    from nsmb.studies.fixed_grasp.replay import as_trajectory
    from nsmb.trajectory import Trajectory

    r1, p1 = simulate(h=H, t_final=T, record_every=1)
    r2 = runs["kv"][0]
    lb1 = as_trajectory(r1, p1["z_env"], 0.1, {}).lambda_b
    lb2 = Trajectory.load(saved["kv"] / "trajectory.npz").lambda_b
    assert r1.steps == r2.steps == 2 * len(lb2) == len(lb1)
    np.testing.assert_allclose(lb1, H * r1.h[:-1], rtol=1e-12, atol=1e-20)
    np.testing.assert_allclose(lb2, lb1[0::2] + lb1[1::2], rtol=0, atol=1e-15)
    assert np.abs(lb1[0::2] - lb1[1::2]).max() > 1e-7  # the steps differ (what a copy misses)
