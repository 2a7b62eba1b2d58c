"""Each example in ``examples/`` runs with ``nsmb run examples/NAME.py`` and gets its physics
right against the closed-form answer its docstring states.

``incline_stop.py``: a box released on a rough incline (θ = 30°, μ = 0.3, so tan θ > μ) slides
with ``a = g (sin θ - μ cos θ)`` and hits a plastic end stop after ``L = 0.5`` m at
``t* = sqrt(2 L / a)`` = 0.651 s with ``v* = sqrt(2 a L)`` = 1.54 m/s.

``spring_friction.py``: a box on a rough floor (μ = 0.1) on a spring (k = 100 N/m, a
:class:`nsmb.model.Spring` force element) released at x0 = 0.1 m turns at
``x_n = (-1)^n (x0 - 2 n δ)``, ``δ = μ m g / k``, every ``π sqrt(m / k)`` = 0.314 s and stays
at the first ``|x_n| <= δ`` (x_5 = -1.9 mm).

``box_tower.py``: five boxes stacked on the ground rest carrying the weights above each
interface until a thrown disk hits the top box, then fall (vertex–edge contacts).
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def _example(name: str):
    spec = importlib.util.spec_from_file_location(f"_example_{name}", EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nsmb", "run", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def incline_stop(tmp_path_factory):
    """The default run of the example (1000 steps of 1 ms) through the CLI."""
    from nsmb.trajectory import Trajectory

    out = tmp_path_factory.mktemp("incline_stop")
    r = _run("examples/incline_stop.py", "--out", str(out), "--t-final", "1.0", "--json")
    assert r.returncode == 0, r.stderr
    return out, Trajectory.load(out / "trajectory.npz"), json.loads(r.stdout)


def _slope(traj, p):
    """Distance down the slope of the box centre and its offset normal to the slope."""
    ex = _example("incline_stop")
    n, down = ex._frame(math.radians(p["theta_deg"]))
    d = np.asarray(traj.q[:, :2]) - np.asarray(traj.q[0, :2])
    return d @ down, d @ n


def test_incline_stop_slides_as_coulomb_says_then_rests_at_the_stop(incline_stop):
    _, traj, summary = incline_stop
    ex = _example("incline_stop")
    p = dict(ex.DEFAULTS)
    a, t_star, v_star = ex.slide(p)
    assert summary["unconverged_steps"] == 0 and summary["stopped_early"] is None
    h = float(traj.t[1] - traj.t[0])
    t = np.asarray(traj.t)
    s, off = _slope(traj, p)
    # before the stop: the midpoint step integrates a constant acceleration exactly, so the
    # distance matches a t²/2 to rounding (1e-14 m measured; 1e-9 m is the solver tolerance
    # times the 1 ms step scale), and the box neither lifts off nor tilts
    before = t < t_star - h
    assert np.max(np.abs(s[before] - 0.5 * a * t[before] ** 2)) < 1e-9
    assert np.max(np.abs(off)) < 1e-9
    assert np.max(np.abs(np.asarray(traj.q[:, 2]) - math.radians(p["theta_deg"]))) < 1e-9
    # the stop first pushes in the step containing t*
    info = ex.summarize(traj, p)
    assert abs(info["t_stop_s"] - t_star) <= h
    # after the plastic impact: at rest against the stop; the velocity-level impact law lets
    # the corners pass the stop face by at most one step's travel h v* (65 µm measured of 1.5 mm)
    after = t > t_star + h
    assert np.all(s[after] >= p["L"]) and np.all(s[after] <= p["L"] + h * v_star)
    assert np.ptp(s[after]) < 1e-9
    assert np.max(np.abs(np.asarray(traj.u)[after])) < 1e-6 * v_star


def test_incline_stop_sticks_when_tan_theta_is_below_mu(tmp_path):
    from nsmb.trajectory import Trajectory

    r = _run("examples/incline_stop.py", "--out", str(tmp_path / "r"), "--t-final", "0.3",
             "--set", "mu=0.7", "--quiet")  # tan 30° = 0.577 < 0.7
    assert r.returncode == 0, r.stderr
    traj = Trajectory.load(tmp_path / "r" / "trajectory.npz")
    assert traj.metadata["parameters"]["mu"] == 0.7
    s, off = _slope(traj, traj.metadata["parameters"])
    assert np.max(np.abs(s)) < 1e-9 and np.max(np.abs(off)) < 1e-9
    # static friction holds it: the velocities are the solver's tolerance (1e-9 N s on the
    # impulses) through the box's mobility, at most lever / inertia = 0.1 / 4.2e-3 = 24 per
    # kg m, so 2.4e-8 (2.7e-9 measured); at μ = 0.3 the box moves at 2.4e-3 m/s after one step
    assert np.max(np.abs(np.asarray(traj.u))) < 2.4e-8


def test_example_run_records_the_file_and_writes_the_replay_geometry(incline_stop):
    import hashlib

    out, traj, _ = incline_stop
    digest = hashlib.sha256((EXAMPLES / "incline_stop.py").read_bytes()).hexdigest()
    source = {"path": "examples/incline_stop.py", "sha256": digest}
    assert traj.metadata["scene_file"] == source
    assert traj.metadata["problem"] == "incline-stop"
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["scene_file"] == source and manifest["problem"] == "incline-stop"
    visual = json.loads((out / "visual.json").read_text())
    assert visual["planar"] is True
    assert [b["name"] for b in visual["bodies"]] == ["box", "incline", "stop"]
    assert len(visual["contacts"]) == len(traj.contact_labels) == 8


def test_spring_friction_turns_where_coulomb_damping_says_then_sticks(tmp_path):
    from nsmb.trajectory import Trajectory

    r = _run("examples/spring_friction.py", "--out", str(tmp_path / "r"), "--t-final", "2.0",
             "--quiet")
    assert r.returncode == 0, r.stderr
    traj = Trajectory.load(tmp_path / "r" / "trajectory.npz")
    # the spring is a force element of the model (compiled smooth force), not a controller
    assert traj.metadata["controller_path"] is None
    ex = _example("spring_friction")
    p = dict(ex.DEFAULTS)
    ts, xs = ex.turning_points(p)
    assert len(ts) == 6 and abs(xs[-1]) <= p["mu"] * p["m"] * p["g"] / p["k"]
    t, x, u = np.asarray(traj.t), np.asarray(traj.q[:, 0]), np.asarray(traj.u)
    h = float(t[1] - t[0])
    # at the step nearest each turning time the box is at x_n: a cosine is flat there, so
    # sampling up to h/2 off the turn moves it by at most |x_n| (k/m) (h/2)^2 / 2 (1.3e-6 m for
    # x0); 5e-6 m also covers the step's turn detection (1e-6 m measured)
    for tn, xn in zip(ts, xs, strict=True):
        i = int(round(tn / h))
        assert abs(x[i] - xn) < 5e-6, (tn, x[i], xn)
    # between turns it moves toward the other side without stopping
    for n in range(len(ts) - 1):
        inside = (t > ts[n] + 2 * h) & (t < ts[n + 1] - 2 * h)
        assert np.all(np.sign(u[inside, 0]) == -np.sign(xs[n]))
    # after the last turn static friction holds it against the spring: the velocities are the
    # solver tolerance (1e-9 N s) through lever / inertia = 0.05 / 1.04e-3 = 48 per kg m
    # (2.4e-9 measured), the box neither lifts nor tilts
    rest = t > ts[-1] + 2 * h
    assert np.max(np.abs(u[rest])) < 4.8e-8
    assert abs(x[-1] - xs[-1]) < 5e-6
    assert np.max(np.abs(traj.q[:, 1] - 0.5 * p["height"])) < 1e-9
    assert np.max(np.abs(traj.q[:, 2])) < 1e-9


def test_box_tower_rests_carrying_the_weights_then_falls_after_the_hit(tmp_path):
    """``box_tower.py``: five 1 kg boxes stacked on the ground carry, until the disk hits at
    ``t_hit`` = 0.5 s, the weight above each interface, ``(5 - i) m g h`` per step, and do not
    move; after the hit the tower falls: the top box ends on the ground and the energy
    drops (the throw's impacts and the falls are plastic, e_N = 0)."""
    from nsmb.energy import total_energy
    from nsmb.trajectory import Trajectory

    out = tmp_path / "r"
    r = _run("examples/box_tower.py", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    traj = Trajectory.load(out / "trajectory.npz")
    ex = _example("box_tower")
    p = dict(ex.DEFAULTS)
    n, h = p["n_boxes"], float(traj.t[1] - traj.t[0])
    t, q, u = np.asarray(traj.t), np.asarray(traj.q), np.asarray(traj.u)
    LN = np.asarray(traj.lambda_n)
    before = t[1:] < p["t_hit"] - 2 * h
    for i in range(n):
        load = LN[:, ex.interface_columns(traj.contact_labels, i)].sum(axis=1)[before]
        # the solver's tolerance is 1e-9 N s on impulses of 1e-2 N s; warm-started rest
        # steps reproduce the weights to round-off (1e-15 relative measured)
        w = (n - i) * p["m"] * p["g"] * h
        np.testing.assert_allclose(load, w, rtol=1e-9)
    rest = t < p["t_hit"] - 2 * h
    assert np.max(np.abs(q[rest, :3 * n] - q[0, :3 * n])) < 1e-10
    assert np.max(np.abs(u[rest, :3 * n])) < 1e-9
    summary = ex.summarize(traj, p)
    assert summary["rest_load_error"] < 1e-9
    # the top box ends lying on the ground: its centre at half a side above it, within the
    # scheme's penetration (h/2 |γ_N^-| <= 5 mm at the 10 m/s of the fall)
    top = 3 * (n - 1) + 1
    assert abs(q[-1, top] - 0.5 * min(p["width"], p["height"])) < 5e-3
    assert summary["top_drop_m"] > 0.7
    E = total_energy(ex.build(p).model, q, u)
    k_hit = int(np.searchsorted(t, p["t_hit"] - 2 * h))
    # flight: the midpoint step conserves the energy of free bodies to round-off
    assert np.max(np.abs(E[:k_hit] - E[0])) < 1e-9 * E[0]
    # the hit and the falls dissipate most of it: 82.2 J before, 14.9 J at rest (measured)
    assert E[-1] < 0.25 * E[k_hit]
    visual = json.loads((out / "visual.json").read_text())
    assert len(visual["contacts"]) == len(traj.contact_labels)


def _grasp_columns(labels, side):
    return [k for k, lab in enumerate(labels) if lab.startswith(side + "[")]


def _complementarity(traj, p) -> tuple[int, int]:
    """Signorini–Coulomb complementarity (e_N = 0) at every step and contact of a grasp_3d
    run: Λ_N >= 0, the impulse in its cone, a closed contact (Λ_N > 0) neither approaching
    nor separating after the step, a sliding one (|γ_T| > 0) on its cone's rim. Bounds: the
    solver's tolerance, 1e-9 in the natural-map residual (impulses of 1e-3 N s, velocities
    through a Delassus diagonal of ~10 1/kg). Returns the closed and the sliding counts."""
    labels = traj.contact_labels
    LN = np.asarray(traj.lambda_n)
    LT = np.linalg.norm(np.asarray(traj.lambda_t).reshape(len(LN), -1, 2), axis=2)
    GN = np.asarray(traj.gamma_n)
    GT = np.linalg.norm(np.asarray(traj.gamma_t).reshape(len(LN), -1, 2), axis=2)
    mu = np.array([p["mu_floor"] if lab.startswith("floor") else p["mu"] for lab in labels])
    assert LN.min() >= 0.0
    assert np.all(LT <= mu * LN + 1e-9)
    closed = LN > 1e-9
    assert np.abs(GN[closed]).max() < 1e-7
    sliding = closed & (GT > 1e-6)
    np.testing.assert_allclose(LT[sliding], (mu * LN)[sliding], rtol=1e-6, atol=1e-9)
    return int(closed.sum()), int(sliding.sum())


def test_grasp_3d_holds_and_lifts_the_box_through_the_cli(tmp_path):
    """``grasp_3d.py`` with its defaults (μ = 0.5, F = 5 N: the pads can carry
    2 μ F = 5 N, more than m (g + a_max) = 3.42 N): the box leaves the floor and rises with
    the fingers, each pad pressing a four-corner patch with the squeeze force; every step's
    problem converged and is complementary, nothing slipping; the replay geometry is
    written."""
    from nsmb.trajectory import Trajectory

    out = tmp_path / "r"
    r = _run("examples/grasp_3d.py", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    traj = Trajectory.load(out / "trajectory.npz")
    ex = _example("grasp_3d")
    p = dict(ex.DEFAULTS)
    s = ex.summarize(traj, p)
    assert s["held"] and s["friction_capacity_ratio"] > 1.0
    assert abs(s["pad_slip_m"]) < 1e-8 and s["box_rise_m"] > 0.99 * p["lift"]
    assert np.all(np.asarray(traj.status) == 0) and s["max_residual"] <= 1e-9
    labels, LN = traj.contact_labels, np.asarray(traj.lambda_n)
    h = float(traj.t[1] - traj.t[0])
    lifted = np.asarray(traj.q)[1:, 2] > p["half"] + 1e-3
    for side in ("left", "right"):
        pad = LN[lifted][:, _grasp_columns(labels, side)]
        assert np.all((pad > 0).sum(axis=1) == 4)  # the pad's four face corners
        # force control along the grasp axis, and the fingers do not move along it while
        # they hold: each pad presses with the squeeze force (solver tolerance: 1e-9 N s
        # on 5e-3 N s)
        np.testing.assert_allclose(pad.sum(axis=1), p["squeeze"] * h, rtol=1e-6)
    assert np.all(LN[lifted][:, _grasp_columns(labels, "floor")] == 0)  # off the floor
    assert _complementarity(traj, p)[1] == 0  # nothing slips while it holds
    visual = json.loads((out / "visual.json").read_text())
    assert visual["bodies"] and len(visual["contacts"]) == len(traj.contact_labels)
    ex.plot(traj, p, str(tmp_path / "grasp.png"))  # the docs figure's command
    assert (tmp_path / "grasp.png").stat().st_size > 10_000


def test_grasp_3d_slips_when_the_squeeze_is_too_weak():
    """F = 2 N: 2 μ F = 2 N < m g = 2.94 N. The box stays on the floor while the pads slide
    up its faces at their Coulomb bound, so the floor carries the weight less μ times the
    pads' normal impulses, ``m g h − μ Σ Λ_N,pad`` per step (to the solver tolerance); the
    pads' corners then pass the box's top edge and let go (the bounded faces)."""
    ex = _example("grasp_3d")
    p = dict(ex.DEFAULTS, squeeze=2.0)
    traj = ex.run(p, h=1e-3, t_final=1.2)
    s = ex.summarize(traj, p)
    assert not s["held"] and abs(s["box_rise_m"]) < 1e-9 and s["pad_slip_m"] > 0.99 * p["lift"]
    assert np.all(np.asarray(traj.status) == 0)
    h = float(traj.t[1] - traj.t[0])
    LN = np.asarray(traj.lambda_n)
    labels = traj.contact_labels
    pads = _grasp_columns(labels, "left") + _grasp_columns(labels, "right")
    vz = np.array([ex.lift_path(p, tk)[1] for tk in np.asarray(traj.t)[1:]])
    sliding = (vz > 0.05) & ((LN[:, pads] > 0).sum(axis=1) > 0)
    assert sliding.sum() > 100
    floor = LN[sliding][:, _grasp_columns(labels, "floor")].sum(axis=1)
    np.testing.assert_allclose(floor, p["m_box"] * p["g"] * h
                               - p["mu"] * LN[sliding][:, pads].sum(axis=1), rtol=0, atol=1e-9)
    closed = (LN[:, pads] > 0).sum(axis=1)
    assert closed.max() == 8 and closed[-1] == 0  # 4 + 4 corners, then none: let go
    assert _complementarity(traj, p)[1] > 100  # the pads' corners slide on their cones


def test_urdf_push_slides_the_box_with_the_tables_friction_then_glides(tmp_path):
    """``urdf_push.py``: the arm of ``examples/pusher.urdf`` pushes the 1 kg box at 0.1 m/s
    for 0.1 m (μ_table = 0.3, frictionless tool). Pushed, the box moves at the tool's speed
    without turning and the tool's mean normal force is the table's friction μ m g; after
    the tool stops the box glides ``v²/(2 μ g)`` and rests; every step converged."""
    from nsmb.trajectory import Trajectory

    out = tmp_path / "r"
    r = _run("examples/urdf_push.py", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    traj = Trajectory.load(out / "trajectory.npz")
    ex = _example("urdf_push")
    p = dict(ex.DEFAULTS)
    s = ex.summarize(traj, p)
    assert np.all(np.asarray(traj.status) == 0) and s["max_residual"] <= 1e-9
    mu, m, g, v = p["mu_table"], p["m_box"], p["g"], p["speed"]
    # the mean over the middle half of the push; the box's speed ripples with the arm's PD
    # (±0.3 % of the force), which averages out to 4e-4 relative (measured)
    assert s["push_force_N"] == pytest.approx(mu * m * g, rel=2e-3)
    # the glide is one constant deceleration μ g: the midpoint steps reproduce v²/(2 μ g)
    # up to the last step's fraction (4e-6 relative measured)
    assert s["glide_m"] == pytest.approx(v ** 2 / (2 * mu * g), rel=1e-4)
    assert s["box_rotation_rad"] < 1e-8
    t, u = np.asarray(traj.t), np.asarray(traj.u)
    dur = p["push"] / v
    pushed = (t > p["t_push"] + 0.25 * dur) & (t < p["t_push"] + dur)
    # the box moves with the tool: the PD's transient after the contact decays over the
    # push (0.6 % a quarter into it, 1e-5 at its end, measured)
    assert np.abs(u[pushed, 3] - v).max() < 1e-2 * v
    assert abs(u[np.flatnonzero(pushed)[-1], 3] - v) < 1e-4 * v
    assert np.abs(u[-1, 3:]).max() < 1e-9  # the box at rest at the end (the arm settles)
    # the replay draws the arm from its joint table and every contact column
    from nsmb.viz.serialize import load_scene

    scene = load_scene(out / "visual.json")
    assert len(scene.contacts) == len(traj.contact_labels)
    tool = next(b for b in scene.bodies if b.name == "tool")
    np.testing.assert_allclose(tool.source.pose(traj.q[-1])[:3, 3],
                               ex.ee_pose(ex.arm(p), traj.q[-1, :3])[:3, 3], atol=1e-12)
    ex.plot(traj, p, str(tmp_path / "push.png"))  # the docs figure's command
    assert (tmp_path / "push.png").stat().st_size > 10_000
