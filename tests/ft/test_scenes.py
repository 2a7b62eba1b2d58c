"""The two scenes end to end: settings, outputs (figures, Table 2.1 CSV/Markdown), bad input."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from nsmb.studies.ft_impedance.arm import CompliantWall, perturbed_chain
from nsmb.studies.ft_impedance.report import ROWS
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, build, run_scene

ROOT = Path(__file__).resolve().parents[2]


def test_settings_parse_and_reject():
    cfg = FTImpedanceConfig.from_settings("tracking", {"controller": "linear", "uncertainty": "0.5",
                                                       "seed": "3"})
    assert (cfg.controller, cfg.uncertainty, cfg.seed, cfg.duration) == ("linear", 0.5, 3, 20.0)
    assert cfg.flag("friction") and cfg.flag("saturation")
    assert not FTImpedanceConfig().flag("saturation")
    with pytest.raises(ValueError, match="controller"):
        FTImpedanceConfig.from_settings("setpoint", {"controller": "pid"})
    with pytest.raises(ValueError, match="unknown setting"):
        FTImpedanceConfig.from_settings("setpoint", {"gain": "1"})
    with pytest.raises(ValueError, match="uncertainty"):
        FTImpedanceConfig.from_settings("setpoint", {"uncertainty": "1.5"})
    with pytest.raises(ValueError, match="seed"):
        FTImpedanceConfig.from_settings("setpoint", {"seed": "x"})
    with pytest.raises(ValueError, match="k_e"):
        CompliantWall(k_e=-1.0)


def test_initial_states_match_the_spec():
    from nsmb.robots.dynamics import fk, jacobian

    for study, p0 in (("setpoint", [0.17, -0.55, 0.014]), ("tracking", [0.17, -0.6001, 0.014])):
        plant, wall, ctrl, q0 = build(FTImpedanceConfig(study=study))
        T = fk(plant, q0)[-1]
        np.testing.assert_allclose(T[:3, 3], p0, atol=1e-12)
        np.testing.assert_allclose(T[:3, :3], [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=1e-12)
        assert np.linalg.svd(jacobian(plant, q0))[1].min() > 0.2
        # the study-1 IK branch (tracking: the same branch, reached by Newton from it)
        tol = 1e-3 if study == "setpoint" else 10.0
        np.testing.assert_allclose(np.degrees(q0), np.degrees(plant.configuration("study1")),
                                   atol=tol)


def test_perturbation_is_seeded_and_bounded():
    from nsmb.robots import puma560

    ch = puma560(friction=False)
    a, b, c = perturbed_chain(ch, 0.5, 1), perturbed_chain(ch, 0.5, 1), perturbed_chain(ch, 0.5, 2)
    np.testing.assert_array_equal(a.masses, b.masses)
    assert not np.array_equal(a.masses, c.masses)
    nz = ch.masses > 0
    r = a.masses[nz] / ch.masses[nz]
    assert r.min() >= 0.5 and r.max() <= 1.5
    np.testing.assert_array_equal(a.armature, ch.armature)
    np.testing.assert_array_equal(a.dh, ch.dh)
    assert perturbed_chain(ch, 0.0, 1) is ch


def test_run_scene_writes_figures_and_table(tmp_path):
    m = run_scene("ft-impedance-tracking", tmp_path,
                  {"controller": "linear", "uncertainty": "0.5", "t_final": "0.5"})
    for f in ("trajectory.npz", "stats.json", "config.json", "metrics.csv", "metrics.md",
              "quaternion_error.png", "tangential_position.png", "normal_force.png",
              "joint_torques.png"):
        assert (tmp_path / f).stat().st_size > 0, f
    rows = list(csv.reader((tmp_path / "metrics.csv").open()))
    assert [r[0] for r in rows[1:]] == [k for k, _ in ROWS]
    assert float(rows[1 + 9][2]) == pytest.approx(m["max_tau"], rel=1e-3)
    md = (tmp_path / "metrics.md").read_text().splitlines()
    assert all(line.count("|") == 3 for line in md)
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert stats["steps"] == 1000 and stats["guard_count"] == 0
    z = np.load(tmp_path / "trajectory.npz")
    # one row per step (its midpoint), the step boundaries' states beside them
    assert z["q"].shape == (1000, 6) and z["q_steps"].shape == (1001, 6)
    with pytest.raises(ValueError, match="unknown scene"):
        run_scene("ft-impedance-nothing", tmp_path)
    from problems._ft_impedance import main

    assert main("ft-impedance-setpoint", "A run.", ["--out", str(tmp_path),
                                                    "--set", "controller=pid"]) == 2


def test_problem_script_cli(tmp_path):
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "problems/ft_impedance_setpoint.py", "--out", str(out),
                        "--set", "controller=linear", "t_final=0.2"],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (out / "metrics.md").exists() and (out / "normal_force.png").exists()
    assert "Max ‖τ‖" in r.stdout


@pytest.mark.parametrize("law", [False, True])
def test_engine_rejects_bad_run_arguments(law):
    from nsmb.studies.ft_impedance.engine import simulate_arm_engine

    chain, wall, ctl, q0 = build(FTImpedanceConfig(t_final=0.01))[:4]
    for kw, match in ((dict(q0=q0[:5]), "q0 and u0 must have shape"),
                      (dict(q0=np.full(6, np.nan)), "q0 and u0 must be finite"),
                      (dict(q0=q0, h=0.0), "h must be finite"),
                      (dict(q0=q0, t_final=-1.0), "t_final must be finite")):
        args = dict(t_final=0.01, h=1e-3, law=law) | kw
        with pytest.raises(ValueError, match=match):
            simulate_arm_engine(chain, wall, ctl, args.pop("q0"), **args)
    with pytest.raises(ValueError, match="loop must be one of"):
        FTImpedanceConfig(loop="compiled")


def test_compiled_law_rejects_a_controller_it_does_not_implement():
    """The law has ``τ̂_f = 0`` and the plant's kinematics: anything else is refused by name."""
    from nsmb.robots import puma560
    from nsmb.studies.ft_impedance.arm import SerialArmModel
    from nsmb.studies.ft_impedance.engine import fthic_data

    chain, wall, ctl, _ = build(FTImpedanceConfig(t_final=0.01))[:4]
    ctl.model = SerialArmModel(puma560(friction=True), compensate_friction=True)
    with pytest.raises(ValueError, match="compensate_friction"):
        fthic_data(chain, wall, ctl, n=10, h=1e-3)
    ctl.model = SerialArmModel(chain.replace(armature=chain.armature * 2))
    with pytest.raises(ValueError, match="share kinematics and armature"):
        fthic_data(chain, wall, ctl, n=10, h=1e-3)
