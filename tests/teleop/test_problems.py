"""The two problems run from python and from their scripts, with --set overrides."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from nsmb.studies.teleop import delay as teleop_delay
from nsmb.studies.teleop import robots as teleop_robots
from nsmb.teleop.problem import parse_sets

ROOT = Path(__file__).resolve().parents[2]


def test_teleop_delay_script(tmp_path):
    out = tmp_path / "td"
    cmd = [sys.executable, "problems/teleop_delay.py", "--out", str(out), "--set", "case=fig4.8",
           "horizon=250", "Td=1.0", "--set", "eps=0.25"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, timeout=300)
    s = json.loads((out / "summary.json").read_text())
    assert (out / "fig4_8.png").stat().st_size > 10_000
    assert s["fig4.8"]["impact_slave_residual"] < 1e-5
    assert s["fig4.8"]["smith_slave_residual"] > 10.0
    assert s["params"]["horizon"] == 250.0


def test_teleop_delay_overrides_reach_the_design():
    res = teleop_delay.run(dict(case="fig4.9", horizon=300.0, a0="interpolate", n=6, T0=2.5))
    s = res.summary["fig4.9"]
    assert s["n"] == 6 and s["T0"] == 2.5 and len(s["A0"]) == 4
    assert s["impact_slave_residual"] < 1e-4 < s["smith_slave_residual"]
    assert set(res.figures) == {"fig4_9", "fig4_9_compare"}


def test_teleop_delay_robustness_part():
    res = teleop_delay.run(dict(case="robustness"))
    r = res.summary["robustness"]
    assert r["fig4_10 n=3 T0=1"]["min_beta_over_la"] == pytest.approx(0.77, abs=0.01)
    assert {"fig4_10", "fig4_11", "nyquist_n3_T0_1"} <= set(res.figures)


def test_teleop_robots_parts():
    res = teleop_robots.run(dict(part="ramp"))
    assert res.summary["ramp"]["impact_slave_residual_80_100"] < 1e-5
    res = teleop_robots.run(dict(part="experiment", cycles=3))
    e = res.summary["experiment"]
    assert all(v["stable"] for v in e.values())
    assert e["fig4_21"]["slave_max_abs_error_m"] > 2 * e["fig4_22"]["slave_max_abs_error_m"]
    res = teleop_robots.run(dict(part="compare", cycles=2, Td=0.25))
    c = res.summary["compare"]
    assert c["Td"] == 0.25 and np.isfinite(c["scattering"]["slave_max_abs_error"])
    assert {"fig4_17", "fig4_18"} <= set(res.figures)


def test_teleop_robots_cli(tmp_path, capsys):
    """``nsmb run teleop-robots`` through the engine's registry and CLI (:func:`nsmb.cli.main`
    in process: the command, its exit status and files are tested, not a process start-up)."""
    from nsmb.cli import main

    out = tmp_path / "tr"
    status = main(["run", "teleop-robots", "--out", str(out), "--set", "part=robustness",
                   "--set", "eps=0.03"])
    assert status == 0, capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    assert s["robustness"]["fig4_14 n=3 T0=0.15"]["min_beta_over_la"] == pytest.approx(1.90,
                                                                                       abs=0.01)
    assert (out / "trajectory.npz").exists() and (out / "fig4_14.png").exists()
    capsys.readouterr()
    assert main(["problems"]) == 0
    listing = capsys.readouterr().out
    for name in ("teleop-delay", "teleop-robots", "teleop-contact"):
        assert name in listing


def test_bad_sets():
    with pytest.raises(ValueError, match="unknown parameter 'delay'"):
        parse_sets(["delay=1"], teleop_delay.DEFAULTS)
    with pytest.raises(ValueError, match="key=value"):
        parse_sets(["Td"], teleop_delay.DEFAULTS)
    with pytest.raises(ValueError, match="Td must be a number"):
        parse_sets(["Td=abc"], teleop_delay.DEFAULTS)
    with pytest.raises(ValueError, match="T must|Td|delay"):
        teleop_delay.run(dict(case="fig4.8", Td=-1.0, horizon=10.0))
    with pytest.raises(ValueError, match="eps"):
        teleop_robots.run(dict(part="ramp", eps=0.0))
    with pytest.raises(ValueError, match="part"):
        teleop_robots.run(dict(part="nope"))
    with pytest.raises(ValueError, match="cycles must be >= 2"):  # not a numpy reduction error
        teleop_robots.run(dict(part="experiment", cycles=1))
    r = subprocess.run([sys.executable, "problems/teleop_delay.py", "--set", "bogus=1"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "bogus" in r.stderr
