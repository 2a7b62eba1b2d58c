"""Closed-loop runs of the whiteboard study on a shortened §2.8.2 timeline.

The timeline keeps every phase of §2.8.2 (moves, hold, FT-HIC switch, force set-point,
contact, the half circle twice, rest, push-off, release, return) with shorter durations so
that each run takes a few seconds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from nsmb.studies.rrr_whiteboard import arm
from nsmb.studies.rrr_whiteboard.controller import Timeline
from nsmb.studies.rrr_whiteboard.study import WhiteboardConfig, comparison, run, summary, table

SHORT = Timeline(t_move1=0.2, d_move1=1.0, d_move2=0.5, t_hic=1.8, t_force=2.3, t_circle=3.8,
                 d_circle=4.5, t_push=8.5, d_push=0.5, t_back=9.0, back_duration=1.0)


@pytest.fixture(scope="module")
def frictionless():
    return run(WhiteboardConfig(timeline=SHORT, joint_friction=0.0))


@pytest.fixture(scope="module")
def with_friction():
    # light joint friction (a quarter of the default levels): the arm reaches the set-point
    return run(WhiteboardConfig(timeline=SHORT, joint_friction=0.25))


@pytest.fixture(scope="module")
def sticking():
    # the default levels, up to the first contact and a little after
    return run(WhiteboardConfig(timeline=SHORT, t_final=SHORT.t_circle))


def predicted_contact_time(r_n0: float) -> float:
    """Free-space normal approach under (2.56) with an exact model: ``M r̈ = B Sig(−ṙ)^α2
    − K_f (e_f + Sig(e_f)^α1)`` with ``e_f = 0 − f_d,n = 10`` N, from rest at ``r_n0``; the
    probe (centre ``r_n``) touches at ``r_n = PROBE_RADIUS``."""
    m, b, kf, a1, a2 = 2.0, 27.0, 0.9, 0.8, 8.0 / 9.0
    push = kf * (10.0 + 10.0**a1)

    def rhs(_t, y):
        v = y[1]
        return [v, (b * math.copysign(abs(v) ** a2, -v) - push) / m]

    def touch(_t, y):
        return y[0] - arm.PROBE_RADIUS
    touch.terminal = True
    sol = solve_ivp(rhs, (0.0, 5.0), [r_n0, 0.0], events=touch, rtol=1e-10, atol=1e-12,
                    max_step=1e-3)
    return float(sol.t_events[0][0])


def test_contact_time_agrees_with_the_task_space_prediction(frictionless):
    # without joint friction and with the exact model, (2.45) makes r̈_n = u_n exactly; the
    # sampled-data loop (zero-order hold, reference at t_k, state at the step's midpoint)
    # differs by O(h) per event: allow 4 steps (2 ms)
    s = summary(frictionless)
    lg = frictionless.log
    k = int(np.searchsorted(lg["t"][:, 0], SHORT.t_force))
    t_pred = SHORT.t_force + predicted_contact_time(float(lg["r_e"][k, 0]))
    assert s["contact_time_s"] == pytest.approx(t_pred, abs=4 * frictionless.config.h)


def test_drawn_radius(frictionless, with_friction):
    # the tangential impedance (K_d = 1100 N/m) against a contact friction of μ|f_n| ≈ 2 N,
    # most of which the J^T F_e term of (2.45) cancels, moves the path by less than 2 mm,
    # i.e. 3 % of R = 62.5 mm
    for r in (frictionless, with_friction):
        s = summary(r)
        assert s["circle_contact_fraction"] == 1.0
        assert s["circle_radius_m"] == pytest.approx(SHORT.radius, rel=0.03)
        assert s["circle_rms_m"] < 2e-3


def _check_complementarity(r, *, circle: bool = True):
    res, model = r.res, r.model
    h = r.config.h
    tol = 1e-8  # 10 x the step problems' natural-map tolerance (1e-9), impulses in N s
    assert res.unconverged_steps == 0 and res.residual.max(initial=0.0) <= 1e-9
    mu = model.contacts[0].mu
    ln, lt = res.lambda_n[:, 0], res.lambda_t[:, 0, :]
    gn, gt = res.gamma_n[:, 0], res.gamma_t[:, 0, :]
    act = res.n_active > 0
    assert np.all(ln[~act] == 0.0) and np.all(lt[~act] == 0.0)
    # Signorini at velocity level on the active steps: Λ_N ≥ 0 ⊥ γ_N,E ≥ 0
    assert np.all(ln[act] >= -tol) and np.all(gn[act] >= -tol)
    assert np.all(np.minimum(ln[act], gn[act]) <= tol)
    # Coulomb: |Λ_T| ≤ μ Λ_N, and sliding gives Λ_T = −μ Λ_N γ_T/|γ_T|; the direction of a
    # slip velocity known to the solver's tolerance is accurate to tol/|γ_T|, so sliding is
    # checked where |γ_T| > 0.1 mm/s (the circle slides at ~4 cm/s)
    nt, ngt = np.linalg.norm(lt, axis=1), np.linalg.norm(gt, axis=1)
    assert np.all(nt <= mu * ln + tol)
    slide = act & (ngt > 1e-4)
    assert slide.sum() > (1000 if circle else 0)
    dirn = -gt[slide] / ngt[slide, None]
    assert np.all(np.abs(lt[slide] - mu * ln[slide, None] * dirn) <= tol)
    # joint friction rows: −Λ_F ∈ h τ_c Sign(u_E)
    jc = np.array(model.joint_coulomb[0]) if model.joint_coulomb else np.zeros(0)
    if jc.size:
        lf, uE = res.lambda_f, res.u[1:]
        bound = np.broadcast_to(h * jc, lf.shape)
        assert np.all(np.abs(lf) <= bound + tol)
        # sliding joints carry the full bound against their motion, sticking ones do not move
        moving = np.abs(uE) > 1e-6
        assert moving.sum() > 1000
        assert np.all(np.abs(lf[moving] + bound[moving] * np.sign(uE[moving])) <= tol)
        stuck = np.abs(lf) < bound - tol
        assert stuck.sum() > 1000
        assert np.all(np.abs(uE[stuck]) <= 1e-6)
    return act.sum()


def test_every_step_is_complementary(frictionless, with_friction, sticking):
    for r in (frictionless, with_friction):
        assert _check_complementarity(r) > 1000  # the contact phase is covered
    assert _check_complementarity(sticking, circle=False) > 100  # contact after the approach


def test_sequence_and_outputs(with_friction):
    r = with_friction
    lg, tl = r.log, SHORT
    t = lg["t"][:, 0]
    # the probe leaves the board during the push-off and the arm ends back at θ_A
    k_rel = int(np.searchsorted(t, tl.t_back))
    assert lg["r_e"][k_rel, 0] > arm.PROBE_RADIUS + 0.01
    assert np.allclose(lg["q"][-1], arm.CONFIGURATIONS["A"], atol=0.05)
    assert np.all(np.abs(lg["tau"]) <= np.array(arm.TORQUE_LIMITS) + 1e-12)
    s = summary(r)
    md = table(s, title="short")
    assert "contact time" in md and f"{s['contact_time_s']:.3f}" in md


def test_scene_writes_the_study_outputs(with_friction, tmp_path):
    import json

    from nsmb.studies import get_scene
    from nsmb.studies.base import parse_overrides
    from nsmb.studies.rrr_whiteboard.scene import to_trajectory

    scene = get_scene("rrr-whiteboard")
    p = parse_overrides(scene, ["joint_friction=0", "fast=true", "mu=0.3"])
    assert p == {"joint_friction": 0.0, "fast": True, "mu": 0.3}
    assert WhiteboardConfig(fast=True).timeline.d_circle == pytest.approx(8.958)
    with pytest.raises(ValueError, match="joint_friction"):
        WhiteboardConfig(joint_friction=-1.0)
    out = to_trajectory(with_friction).write_dir(tmp_path / "run")
    s = json.loads((out / "summary.json").read_text())
    assert s["contact_time_s"] == pytest.approx(summary(with_friction)["contact_time_s"])
    md = (out / "table.md").read_text()
    assert "| drawn circle radius (m; thesis: the reference R) |" in md
    for f in ("whiteboard_circle.png", "whiteboard_forces.png", "whiteboard_log.npz",
              "trajectory.npz", "stats.json"):
        assert (out / f).is_file()
    st = json.loads((out / "stats.json").read_text())
    assert st["unconverged_steps"] == 0


def test_default_friction_slows_the_approach(sticking, frictionless):
    # the free-space push of (2.56) at θ_C asks for |τ| ≈ (4.9, 2.4, 2.6) N m (arm.py), about
    # the default levels (6, 4, 2) N m: joint 1 sticks throughout, the others slide with
    # little net torque, and the probe arrives much later than without friction
    s, s0 = summary(sticking), summary(frictionless)
    assert s["contact_time_s"] > s0["contact_time_s"] + 0.5
    res = sticking.res
    steps = (res.t[1:] > SHORT.t_force) & (res.t[1:] < s["contact_time_s"])
    uE = res.u[1:][steps]
    assert np.all(np.abs(uE[:, 0]) <= 1e-6)
    assert np.all(np.abs(res.lambda_f[steps, 0]) < sticking.config.h * 6.0)
    assert np.max(np.abs(uE[:, 2])) > 0.01


def test_comparison_has_one_column_per_run(frictionless, with_friction):
    s0, s1 = summary(frictionless), summary(with_friction)
    md = comparison({"none": s0, "light": s1})
    head, rule, *rows = md.strip().splitlines()
    assert head.count("|") == 5 and rule.count("---") == 4
    contact = next(r for r in rows if r.startswith("| contact time"))
    assert f"{s0['contact_time_s']:.3f}" in contact and f"{s1['contact_time_s']:.3f}" in contact
