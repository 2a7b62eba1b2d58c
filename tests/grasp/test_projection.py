"""S1 with the engine's position projection (``--set projection=on``): first order in h
after stick–slip, no open/close cycles of the sliding fingertip, gaps within tolerance.

Without it (the thesis's velocity-level scheme) a sliding fingertip's midpoint gap creeps
open by O(h²) per step, the contact leaves the index set for one step and recloses with an
e = 0 impact, ∝ 1/h times per second, and the successive differences in h stop halving
after ≈ 0.21 s. The long sweep (f = 1 … 16 to 1 s) is problems/nonfixed_grasp_projection.py.
"""

import numpy as np
import pytest

from nsmb.studies import get_scene
from nsmb.studies.base import parse_overrides, run_scene
from nsmb.studies.nonfixed_grasp.checks import acceptance, step_data
from nsmb.studies.nonfixed_grasp.scene import scenario_params, simulate_grasp

T = 0.3


@pytest.fixture(scope="module")
def projected():
    """S1 to 0.3 s at h = 4e-5 / f, f = 1, 2, 4, tolerance 1e-13 (as in test_convergence)."""
    return {f: simulate_grasp(scenario_params("S1", h=4e-5 / f, tol=1e-13, t_final=T,
                                              projection=True)) for f in (1, 2, 4)}


def _window(tr, kinds=("open", "close", "impact")):
    return [e for e in tr.events if 0.2 <= e["time"] <= 0.3 and e["type"] in kinds]


def test_first_order_in_h_after_stick_slip_with_the_projection(projected):
    for t in (0.1, 0.25, 0.3):
        x = {f: tr.q[int(round(t * f / 4e-5))] for f, tr in projected.items()}
        e1 = np.max(np.abs(x[1] - x[2]))
        e2 = np.max(np.abs(x[2] - x[4]))
        # measured 1.99-2.04 (and 2.00 up to f = 16, 1 s, in the problems script); the
        # plain scheme gives 1.34 / 5.4 at 0.25 s
        assert 1.8 < e1 / e2 < 2.2, (t, e1, e2)


def test_the_sliding_fingertip_stays_closed_and_within_tolerance(projected):
    for f, tr in projected.items():
        h = 4e-5 / f
        assert _window(tr) == [], f
        # the real transitions stay: both contacts slip at the step, then re-stick
        kinds = [e["type"] for e in tr.events if 0.2 <= e["time"] <= 0.3]
        assert kinds.count("stick_to_slip") >= 2 and kinds.count("slip_to_stick") >= 2
        after = tr.gap[int(round(0.21 / h)):]
        assert after.min() >= -1e-10 and after.max() <= 1e-10
        assert tr.projection_residual.max() <= 1e-10
        assert np.all(tr.status == 0) and tr.residual.max() <= 1e-13


def test_a1_to_a4_hold_on_every_step_with_the_projection(projected):
    """The per-step checks recomputed from the saved states (the projection moved them):
    complementarity, friction cone, zero impulse on inactive contacts (active set with the
    projection's hysteresis), residual."""
    p = scenario_params("S1", h=4e-5, tol=1e-13, t_final=T, projection=True)
    tr = projected[1]
    a = acceptance(p, tr, step_data(p, tr))
    violations = {k: v for k, v in a.items() if k.endswith("_viol") and v > 0.0}
    assert violations == {}, violations
    assert a["inactive_impulse_max"] == 0.0
    assert a["n_sliding_contact_steps"] > 1000


def test_without_the_projection_the_contact_opens_and_recloses(projected):
    plain = simulate_grasp(scenario_params("S1", h=4e-5, tol=1e-13, t_final=T))
    cycles = _window(plain, ("impact",))
    assert len(cycles) >= 2
    assert plain.gap[int(round(0.21 / 4e-5)):].min() < -1e-8       # the reclosing impacts
    # the projection costs positions only: before the step (t < 0.2 s) both runs agree to
    # the size of the penetrations it removes
    k = int(round(0.19 / 4e-5))
    assert np.max(np.abs(plain.q[k] - projected[1].q[k])) < 1e-6


def test_scene_option_through_the_set_parser():
    sc = get_scene("nonfixed-grasp")
    over = parse_overrides(sc, ["projection=on"])
    assert over == {"projection": True}
    tr = run_scene(sc, over, t_final=0.004)
    assert tr.metadata["projection"] is True and tr.projection_residual.shape == (100,)
    assert tr.metadata["grasp_parameters"]["projection"] is True
    assert run_scene(sc, {}, t_final=0.004).projection_residual is None
    with pytest.raises(ValueError, match="projection"):
        parse_overrides(sc, ["projection=maybe"])
    with pytest.raises(ValueError, match="projection"):
        scenario_params("S1", projection="on")


def test_impact_scenario_settles_with_the_projection():
    """S2 (e_N = 0.99): the bounce train keeps its restitution and ends; no open/close
    cycles after it (the plain scheme's last impact is at 0.126 s, 859 impacts to 1 s)."""
    tr = simulate_grasp(scenario_params("S2", t_final=0.3, projection=True))
    imp = [e for e in tr.events if e["type"] == "impact"]
    assert imp[0]["time"] == pytest.approx(0.0341, abs=2e-4)
    assert imp[-1]["time"] < 0.11
    assert [e for e in tr.events if e["time"] > 0.11 and e["type"] in ("open", "close")] == []
    first = imp[0]
    assert first["gamma_n_post"] / first["gamma_n_pre"] == pytest.approx(-0.99, abs=0.01)
    assert np.all(tr.status == 0) and tr.projection_residual.max() <= 1e-10
