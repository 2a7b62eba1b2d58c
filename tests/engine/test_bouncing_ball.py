"""Bouncing ball: apex heights h0 e^{2k}, penetration, impact law, energy (issue 3 item 6)."""

import math

import numpy as np
import pytest

from nsmb.studies import run_scene


def apexes(y, n):
    i = np.nonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]) & (y[1:-1] > 1e-6))[0] + 1
    return y[i[:n]]


@pytest.fixture(scope="module")
def ball():
    return run_scene("bouncing-ball", h=1e-4, t_final=3.0)


def test_apex_heights_first_six(ball):
    p = ball.metadata["parameters"]
    y = ball.q[:, 1] - p["r"]
    a = apexes(y, 6)
    ref = p["h0"] * p["e"] ** (2 * np.arange(1, 7))
    assert a.size == 6
    rel = np.abs(a - ref) / ref
    assert rel.max() <= 1e-3, rel


def test_penetration_and_impact_law(ball):
    p = ball.metadata["parameters"]
    assert (ball.q[:, 1] - p["r"]).min() >= -1e-4
    assert ball.n_unconverged == 0
    imp = [e for e in ball.events if e["type"] == "impact"]
    first = imp[0]
    assert first["time"] == pytest.approx(math.sqrt(2 * p["h0"] / p["g"]), abs=2e-4)
    # Newton's law on the impact step: gamma+ = -e gamma- (gravity adds O(g h))
    for ev in imp[:6]:
        assert ev["gamma_n_post"] == pytest.approx(-p["e"] * ev["gamma_n_pre"], abs=2e-3)


def test_energy_never_increases_over_impacts(ball):
    E = ball.energy()
    for ev in ball.events:
        if ev["type"] == "impact":
            k = ev["step"]
            assert E[k + 1] <= E[k] + 1e-9


def test_penetration_over_the_whole_run_bouncing_and_resting():
    """Issue 3: penetration ≤ 1e-4 m at h = 1e-4, on the stored states q_k over the scene's
    whole default run (10 s: the bounces, the Zeno accumulation at t∞ ≈ 4.06 s, and rest).

    ``stats.json``'s ``min_gap`` is the minimum of the midpoint gaps g_N(q_M) the stepper
    tests for activation; for the ball g_N(q_M) = g_N(q_A) + h/2 γ_N^- exactly, so on an
    impact step it lies up to h/2 |γ_N^-| below every state (−1.66e-4 m against −9.3e-5 m);
    ``min_gap_states`` reports the states' penetration."""
    tr = run_scene("bouncing-ball", h=1e-4)
    p = tr.metadata["parameters"]
    h = tr.h
    y = tr.q[:, 1] - p["r"]
    assert tr.t[-1] == pytest.approx(10.0) and h == pytest.approx(1e-4)
    assert y.min() >= -1e-4
    st = tr.stats()
    assert st["min_gap_states"] == pytest.approx(y.min(), abs=1e-15)
    np.testing.assert_allclose(tr.gap[:, 0], y[:-1] + 0.5 * h * tr.gamma_n_pre[:, 0], atol=1e-12)
    assert st["min_gap"] == pytest.approx(tr.gap.min())
    # rest after t∞ = sqrt(2 h0/g)(1+e)/(1-e): no drift into the ground (no position projection)
    t_inf = math.sqrt(2 * p["h0"] / p["g"]) * (1 + p["e"]) / (1 - p["e"])
    early = (tr.t > t_inf + 0.2) & (tr.t < t_inf + 1.2)
    late = tr.t > tr.t[-1] - 1.0
    assert np.abs(y[early]).max() <= 1e-7
    assert np.abs(y[late]).max() <= np.abs(y[early]).max() + 1e-12
    assert np.abs(tr.u[late, 1]).max() <= 1e-8
