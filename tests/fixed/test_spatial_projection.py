"""The spatial engine's opt-in position projection (nsmb.spatial.projection).

Physics checked: weld drift held below the projection tolerance over a long run in which the
velocity-level scheme lets it grow (welded pendulum without β-correction: ~1e-2 m in 20 s; the
fixed grasp's closed chain through ``--set projection=on``); a rigid sphere that lands or starts
inside the plane ends at g = 0 instead of keeping its penetration; a rod sliding on a
frictionless floor stays closed (no open/close cycles) and the projection never adds energy;
with nothing to project the trajectory is bit-identical to the plain step; status 4 when the
projection misses its tolerance; bad input. All cases reuse the one compiled ``run_steps``.
"""

import math

import numpy as np
import pytest

from nsmb.engine import STATUS_PROJECTION
from nsmb.overrides import parse_assignments
from nsmb.spatial import Frame, FreeBody, PointContact, SpatialModel, simulate
from tests.fixed.test_spatial_step import _period, _welded_pendulum

G = 9.81
R0 = 0.1
TOL = 1e-10


def _sphere(z0, v0=(0.0, 0.0, 0.0), mu=0.0):
    ct = PointContact(Frame.body(0), R0, (0, 0, 0), (0, 0, 1), mu=mu)
    m = SpatialModel(bodies=(FreeBody.solid_sphere(1.0, R0),), contacts=(ct,))
    return m, m.state(body_x=[(0, 0, z0)], body_v=[v0])


def _rod(phi0=0.3, half_length=0.5):
    """A thin rod (mass 1, length 2L) on a point foot at its lower end, frictionless floor,
    released at ``phi0`` from the vertical: the foot slides while the rod falls, so the normal
    row's Jacobian turns with the rod and the gap drifts by O(h² ω² L) per step."""
    L = half_length
    ct = PointContact(Frame.body(0, (0, 0, -L)), 0.0, (0, 0, 0), (0, 0, 1), mu=0.0)
    inertia = np.diag([(2 * L) ** 2 / 12, (2 * L) ** 2 / 12, 1e-3])
    m = SpatialModel(bodies=(FreeBody(1.0, inertia),), contacts=(ct,))
    quat = (math.cos(phi0 / 2), 0.0, math.sin(phi0 / 2), 0.0)
    x = (L * math.sin(phi0), 0.0, L * math.cos(phi0))
    return m, m.state(body_x=[x], body_quat=[quat]), inertia


def _energy(r, inertia):
    v, w = r.u[:, :3], r.u[:, 3:6]
    return (0.5 * np.sum(v * v, axis=1) + 0.5 * np.einsum("ki,ij,kj->k", w, inertia, w)
            + G * r.q[:, 2])


def test_weld_drift_grows_without_and_stays_below_tol_with_the_projection():
    from scipy.special import ellipk

    # amplitude 0.5 rad, ball welded 5 cm off its centre; beta = 0: velocity-level welds only
    th0 = 0.5
    m, s0, T0 = _welded_pendulum(q0=-np.pi / 2 + th0, off=0.05)
    T_exact = T0 * 2 / np.pi * ellipk(np.sin(th0 / 2) ** 2)
    plain = simulate(m, s0, h=1e-3, t_final=10.0, beta=0.0)
    d = plain.drift[:, 0]
    # the closure error accumulates (measured 5.6e-4 m at 1 s, 6.0e-3 m at 10 s)
    assert d[:1000].max() > 1e-4 and d.max() > 5.0 * d[:1000].max()
    for beta in (None, 1.0):  # None: the default with the projection, β = 0
        r = simulate(m, s0, h=1e-3, t_final=10.0, beta=beta, projection=True,
                     projection_tol=TOL)
        assert r.status == "ok" and r.unconverged_steps == 0
        assert r.drift.max() <= TOL  # every step, position (m) and rotation (rad)
        assert r.projection_residual.max() <= TOL
        assert r.meta["projection_unconverged_steps"] == 0
        # still the pendulum: its period to O(h) (measured −1.3e-4 (β = 0), −3.2e-5 (β = 1))
        assert abs(_period(r.t, r.q[:, 0] + np.pi / 2) / T_exact - 1) < 3e-4
    # beta = 1 alone keeps it bounded, O(h² |u|²) (measured 3.2e-7 m), and energy-consistent
    # (period error −3e-7): closing the welds costs O(h) (module doc of nsmb.spatial.projection)
    b1 = simulate(m, s0, h=1e-3, t_final=10.0, beta=1.0)
    assert 1e-8 < b1.drift[:, 0].max() < 1e-6
    assert abs(_period(b1.t, b1.q[:, 0] + np.pi / 2) / T_exact - 1) < 2e-6
    # "hold": welds only kept to first order and no contact: nothing to project
    hold = simulate(m, s0, h=1e-3, t_final=1.0, beta=1.0, projection=True,
                    projection_welds="hold")
    assert np.array_equal(hold.q, b1.q[:1001]) and np.all(hold.projection_iterations == 0)


def test_welded_pendulum_comes_to_rest_on_a_rigid_floor():
    # the welded pendulum (1 joint + a 6-DOF ball, 6 weld rows) swings from 0.5 rad onto a
    # frictionless floor that meets the ball at 0.3 rad (e = 0): 7 rows on 7 DOF at rest
    from nsmb.robots import ee_pose

    m0, s0, _ = _welded_pendulum(q0=-np.pi / 2 + 0.5)
    z_floor = ee_pose(m0.chains[0], [-np.pi / 2 + 0.3])[2, 3] - 0.05
    floor = PointContact(Frame.body(0), 0.05, (0, 0, z_floor), (0, 0, 1))
    m = SpatialModel(chains=m0.chains, bodies=m0.bodies, welds=m0.welds, contacts=(floor,))
    plain = simulate(m, s0, h=1e-3, t_final=1.0, beta=1.0)  # undamped midpoint mode
    r = simulate(m, s0, h=1e-3, t_final=1.0, projection=True, projection_tol=TOL)
    assert r.status == "ok" and r.unconverged_steps == 0 and r.meta["beta"] == 0.0
    rest = r.t[1:] > 0.3
    # at rest on the floor: g = 0, closed weld, zero velocity, Λ_N h⁻¹ carrying the torque
    assert np.abs(r.gap[rest, 0]).max() <= TOL and r.drift[rest].max() <= TOL
    assert np.abs(r.u[-1]).max() < 1e-12 and np.all(r.lambda_n[rest, 0] > 0)
    np.testing.assert_allclose(r.q[-1, 0] + np.pi / 2, 0.3, atol=1e-9)
    # plain β = 1: the impact step's 2.4e-4 m stays, and β = 1's alternating midpoint mode
    # g(q_M') = −g(q_M), rectified by the contact, walks the ball out at ≈ 8e-4 rad/s (the
    # plain default β = 1/2 rests: test_weld_beta.py)
    assert plain.gap[250, 0] < -2e-4 and np.abs(plain.u[-1]).max() > 1e-4
    assert np.count_nonzero(plain.lambda_n[rest, 0] == 0) > 0.4 * rest.sum()


def test_fixed_grasp_closed_chain_through_the_scene_option():
    from nsmb.studies.fixed_grasp.scene import DEFAULTS
    from nsmb.studies.fixed_grasp.scene import simulate as fixed_grasp

    on = parse_assignments(["projection=on"], DEFAULTS)
    assert on["projection"] is True
    # the same (velocity-level) weld rows without and with the projection: β = 0, which the
    # scene picks by itself when the projection closes the welds
    plain, _ = fixed_grasp(t_final=0.3, bilateral_beta=0.0)
    proj, p = fixed_grasp(t_final=0.3, **on)
    assert p["projection"] is True and p["bilateral_beta"] == 0.0 and proj.status == "ok"
    assert proj.meta["bilateral_beta"] == 0.0
    e0, e1 = plain.meta["engine"], proj.meta["engine"]
    assert e0["max_drift_p"] > 1e-7 and e0["max_drift_R"] > 1e-6  # measured 7e-7 m, 6e-6 rad
    assert e1["max_drift_p"] <= TOL and e1["max_drift_R"] <= TOL
    assert e1["projection_unconverged_steps"] == 0 and e1["unconverged_steps"] == 0
    # the closure error is position-only: the object's motion agrees to its size
    assert np.abs(np.asarray(proj.chi_o) - np.asarray(plain.chi_o)).max() < 1e-5


def test_cli_projection_option(tmp_path):
    import json

    from nsmb.cli import main

    assert main(["run", "fixed-grasp", "--out", str(tmp_path), "--t-final", "0.05",
                 "--set", "projection=on", "--set", "record_every=10"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["params"]["projection"] is True and s["params"]["bilateral_beta"] == 0.0
    assert s["engine"]["projection_steps"] > 0 and s["engine"]["projection_unconverged_steps"] == 0
    assert s["engine"]["max_drift_p"] <= TOL and s["engine"]["max_drift_R"] <= TOL
    assert main(["run", "fixed-grasp", "--out", str(tmp_path), "--t-final", "0.01",
                 "--set", "projection=on", "--set", "bilateral_beta=1",
                 "--set", "record_every=10"]) == 0
    assert json.loads((tmp_path / "summary.json").read_text())["params"]["bilateral_beta"] == 1.0


@pytest.mark.parametrize("z0", [0.2, R0 - 1e-4])
def test_rigid_sphere_rests_at_zero_gap(z0):
    # dropped 0.1 m (the detection step leaves ~h/2 |v| = 1 mm inside for ever) or started
    # 0.1 mm inside the plane; e_N = 0
    m, s0 = _sphere(z0)
    plain = simulate(m, s0, h=1e-3, t_final=1.0)
    r = simulate(m, s0, h=1e-3, t_final=1.0, projection=True, projection_tol=TOL)
    assert r.status == "ok" and r.projection_unconverged_steps == 0
    assert plain.gap[-1, 0] < -5e-5  # the plain scheme keeps its penetration
    landed = np.nonzero(r.lambda_n[:, 0] > 0)[0][0]
    assert np.all(r.gap[landed + 1:, 0] >= -TOL)  # g at every later midpoint
    assert abs(r.gap[-1, 0]) <= TOL and abs(r.q[-1, 2] - R0) <= TOL
    np.testing.assert_allclose(r.lambda_n[-1, 0], G * 1e-3, rtol=1e-9)  # m g h at rest
    # velocities are not touched: the projection only moved the sphere up along n
    np.testing.assert_allclose(r.u[-1], plain.u[-1], atol=1e-12)


def test_rod_on_a_frictionless_floor_stays_closed_and_gains_no_energy():
    m, s0, inertia = _rod()
    h = 1e-3
    plain = simulate(m, s0, h=h, t_final=0.4)
    r = simulate(m, s0, h=h, t_final=0.4, projection=True, projection_tol=TOL)
    assert r.status == "ok" and r.projection_unconverged_steps == 0
    loaded = plain.lambda_n[:, 0] > 0
    # plain: the centripetal drift lifts the foot past gap_tol, it falls back (e = 0 impacts
    # ~1e-5 m deep): 159 open/close switches in 0.4 s (∝ 1/h)
    assert np.count_nonzero(loaded[1:] != loaded[:-1]) > 100 and plain.gap.min() < -1e-6
    assert np.all(r.lambda_n[:, 0] > 0) and np.abs(r.gap).max() <= TOL
    # energy: the projection moves positions by at most the gaps it closes (|Δ| ≤ tol), so
    # E never exceeds E_0 by more than m g tol; the midpoint law with a closed contact
    # dissipates O(h) (measured 6.8e-4 J at h = 1e-3, halving with h)
    E = _energy(r, inertia)
    assert E.max() - E[0] <= G * TOL
    assert np.all(np.diff(E) <= G * TOL)
    assert 0.0 < E[0] - E[-1] < 2e-3
    # same motion to O(h): the rod's angle after 0.4 s
    phi = [2 * math.atan2(x.q[-1, 5], x.q[-1, 3]) for x in (plain, r)]
    assert abs(phi[0] - phi[1]) < 5e-4


def test_nothing_to_project_is_bit_identical_and_status_4_is_reported():
    # free flight until the landing: the on-branch changes nothing before the first contact
    m, s0 = _sphere(0.2)
    a = simulate(m, s0, h=1e-3, t_final=0.3)
    b = simulate(m, s0, h=1e-3, t_final=0.3, projection=True)
    first = np.nonzero(a.lambda_n[:, 0] > 0)[0][0]
    assert np.array_equal(a.q[: first + 1], b.q[: first + 1])
    assert np.array_equal(a.u, b.u)  # velocities are never changed (flat plane: same Λ)
    assert a.projection_residual is None and a.meta["projection"] is False
    assert np.all(b.projection_iterations[:first] == 0)
    # an unreachable tolerance in one pass on the rod: flagged 4, counted, the run goes on
    mr, sr, _ = _rod()
    r = simulate(mr, sr, h=1e-3, t_final=0.05, projection=True, projection_tol=1e-16,
                 projection_max_iter=1)
    assert r.status == "ok" and r.steps == 50
    flagged = r.step_status == STATUS_PROJECTION
    assert flagged.any() and np.all(r.projection_residual[flagged] > 1e-16)
    assert r.projection_unconverged_steps == int(flagged.sum()) == \
        r.meta["projection_unconverged_steps"]


def test_bad_projection_input_names_the_parameter():
    m, s0 = _sphere(0.2)
    for kw, word in (({"projection": "yes"}, "projection"),
                     ({"projection_tol": 0.0}, "projection_tol"),
                     ({"projection_tol": float("nan")}, "projection_tol"),
                     ({"projection_max_iter": 0}, "projection_max_iter"),
                     ({"projection_max_iter": 2.5}, "projection_max_iter"),
                     ({"projection_welds": "open"}, "projection_welds")):
        with pytest.raises(ValueError, match=word):
            simulate(m, s0, h=1e-3, t_final=0.01, **{"projection": True, **kw})
