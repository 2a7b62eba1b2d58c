"""Bouncing ball: apex heights h0 e^{2k}, penetration, impact law, energy (issue 3 item 6)."""

import math

import numpy as np
import pytest

from nsmb.scenes import run_scene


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
