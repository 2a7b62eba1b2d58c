"""The validation scenes' initial-velocity keys on the command line (``--set v0=...``).

Each run goes through ``nsmb run`` and is checked against the scene's analytic answer with
the launch velocity: the bouncing ball thrown up, the block launched down a rough slope
until friction stops it, the disk launched rolling, Newton's cradle with a faster striker.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from nsmb.cli import main
from nsmb.studies import resolve_scene
from nsmb.trajectory import Trajectory

G0 = 9.81


@pytest.fixture
def _run(capsys):
    """``nsmb run NAME --out DIR --t-final T --quiet --set SETS`` through :func:`nsmb.cli.main`
    in this process (the command line's parsing of the keys is what is tested, not a process
    start-up); the trajectory it wrote."""

    def run(tmp_path: Path, name: str, *sets: str, t_final: float) -> Trajectory:
        out = tmp_path / name
        status = main(["run", name, "--out", str(out), "--t-final", str(t_final), "--quiet",
                       "--set", *sets])
        assert status == 0, capsys.readouterr().err
        return Trajectory.load(out / "trajectory.npz")

    return run


def _params(name: str, **kw) -> dict:
    p = dict(resolve_scene(name).defaults)
    p.update(kw)
    return p


@pytest.mark.parametrize("name", ["bouncing-ball", "block-incline", "disk-incline",
                                  "newtons-cradle"])
def test_nsmb_problems_lists_v0(name, capsys):
    capsys.readouterr()
    assert main(["problems"]) == 0
    lines = capsys.readouterr().out.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith(name + " "))
    assert "v0=" in lines[i + 1]
    assert resolve_scene(name).defaults["v0"] == (1.0 if name == "newtons-cradle" else 0.0)


def test_bouncing_ball_thrown_up_flies_and_bounces_as_analytic(tmp_path, _run):
    v0 = 2.0
    tr = _run(tmp_path, "bouncing-ball", f"v0={v0}", t_final=1.5)
    p = _params("bouncing-ball", v0=v0)
    assert tr.u[0, 1] == v0
    v1 = math.sqrt(v0 ** 2 + 2 * G0 * p["h0"])
    t1 = (v0 + v1) / G0
    y = tr.q[:, 1]
    ya = resolve_scene("bouncing-ball").analytic(p, tr.t)["ball.y"]
    # the flight before the first impact: constant gravity, the midpoint step is exact
    fl = tr.t < t1 - 2 * 1e-4
    assert np.abs(y[fl] - ya[fl]).max() < 1e-12
    assert y.max() == pytest.approx(p["r"] + p["h0"] + v0 ** 2 / (2 * G0), abs=1e-8)
    # the impact: in the step where the gap prediction closes (within 2 steps of t1), and
    # Newton's law there, γ_E = -e γ_A, exactly (one contact)
    k = int(np.nonzero((tr.u[:-1, 1] < 0) & (tr.u[1:, 1] > 0))[0][0])
    assert abs(tr.t[k] - t1) < 2e-4
    assert tr.u[k + 1, 1] == pytest.approx(-p["e"] * tr.u[k, 1], rel=1e-9)
    assert -tr.u[k, 1] == pytest.approx(v1, abs=G0 * 1e-4)
    # the first rebound apex: (e v1)² / 2g above the ground (to the same step)
    after = tr.t > t1 + 1e-3
    assert y[after].max() - p["r"] == pytest.approx((p["e"] * v1) ** 2 / (2 * G0),
                                                     abs=2 * v1 * 1e-4)


def test_block_launched_down_a_rough_slope_stops_where_friction_says(tmp_path, _run):
    v0 = 1.0
    tr = _run(tmp_path, "block-incline", f"v0={v0}", t_final=1.5)
    p = _params("block-incline", v0=v0)
    th = math.radians(p["theta_deg"])
    a = G0 * (math.sin(th) - p["mu"] * math.cos(th))
    assert a < 0  # tan θ < μ: kinetic friction decelerates it
    d = tr.q[:, :2] - tr.q[0, :2]
    s = -(d @ np.array([math.cos(th), math.sin(th)]))
    ts = v0 / -a
    # decelerating slide: constant forces, exact up to rounding until the stopping step
    sl = tr.t < ts - 2e-3
    assert s[sl] == pytest.approx(v0 * tr.t[sl] - 0.5 * -a * tr.t[sl] ** 2, abs=1e-12)
    # stopped for good after v0²/(2|a|): the stopping step is off by at most |a| h² (1e-6 m)
    assert s[-1] == pytest.approx(v0 ** 2 / (2 * -a), abs=abs(a) * 1e-6 + 1e-9)
    assert np.abs(tr.u[tr.t > ts + 2e-3]).max() < 1e-8
    ana = resolve_scene("block-incline").analytic(p, tr.t)
    assert np.abs(tr.q[:, 0] - ana["block.x"]).max() < 2e-6


def test_disk_launched_rolling_keeps_rolling_as_analytic(tmp_path, _run):
    v0 = 1.5
    tr = _run(tmp_path, "disk-incline", f"v0={v0}", t_final=1.0)
    p = _params("disk-incline", v0=v0)
    ana = resolve_scene("disk-incline").analytic(p, tr.t)
    # rolling: constant forces, the step is exact up to the solver tolerance (1e-9 N s over
    # 1000 steps of a 1 kg disk: 1e-6 m/s, 1e-6 m)
    for key, col in (("disk.x", 0), ("disk.y", 1)):
        assert np.abs(tr.q[:, col] - ana[key]).max() < 1e-6
    assert np.abs(tr.q[:, 2] - ana["disk.phi"]).max() < 1e-5  # the same over r = 0.1 m
    th = math.radians(p["theta_deg"])
    speed = np.hypot(tr.u[-1, 0], tr.u[-1, 1])
    assert speed == pytest.approx(v0 + 2 / 3 * G0 * math.sin(th) * tr.t[-1], rel=1e-6)
    assert tr.u[-1, 2] * p["r"] == pytest.approx(speed, rel=1e-6)  # no slip


def test_newtons_cradle_with_gaps_hands_v0_to_the_last_ball(tmp_path, _run):
    v0 = 2.5
    tr = _run(tmp_path, "newtons-cradle", f"v0={v0}", "gap=0.001", t_final=0.2)
    assert tr.u[0, 0] == v0
    vx = tr.u[-1, 0::3]
    assert vx == pytest.approx([0.0, 0.0, v0], abs=1e-9)
