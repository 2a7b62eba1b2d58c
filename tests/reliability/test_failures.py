"""Results never claim what was not measured: exit codes, finiteness, refused options."""

from __future__ import annotations

import json

from nsmb.cli import _parser
from tests.reliability.helpers import assert_one_line_error, in_process, nsmb, strict_load


def test_non_finite_state_stops_the_run_flagged(tmp_path):
    """disk-pile with omega = -1 diverges at step 227: the run stops there, flagged, exit 3."""
    out = tmp_path / "run"
    r = nsmb("run", "disk-pile", "--set", "omega=-1", "--t-final", "0.5", "--out", str(out),
             "--json")
    assert r.returncode == 3, r.stderr
    st = strict_load(out / "stats.json")  # strict JSON: no Infinity / NaN
    assert st["stopped_early"].startswith("non-finite state")
    assert st["unconverged_steps"] >= 1
    assert st["steps"] < 500
    last = json.loads(r.stdout.strip().splitlines()[-1])
    assert last["exit_status"] == 3 and last["stopped_early"] == st["stopped_early"]


def test_flagged_steps_give_exit_3_with_the_count_last(tmp_path):
    """The Anitescu relaxation (clarabel) is flagged on sliding steps (block at 40°)."""
    r = nsmb("run", "block-incline", "--solver", "clarabel", "--t-final", "0.05", "--set",
             "theta_deg=40", "--out", str(tmp_path / "run"), "--json")
    assert r.returncode == 3, r.stderr
    last = json.loads(r.stdout.strip().splitlines()[-1])
    assert last["unconverged_steps"] > 0 and last["exit_status"] == 3
    st = strict_load(tmp_path / "run" / "stats.json")
    assert st["unconverged_steps"] == last["unconverged_steps"]


def test_clean_run_exits_0(short_ball):
    st = strict_load(short_ball / "stats.json")
    assert st["unconverged_steps"] == 0 and st["stopped_early"] is None


def test_options_a_scene_does_not_use_are_refused(tmp_path, capsys):
    r = in_process(capsys, "run", "teleop-delay", "--h", "0.5", "--solver", "nonsense", "--out",
                   str(tmp_path / "a"))
    assert_one_line_error(r, "teleop-delay", "--h", "--solver")
    r = in_process(capsys, "run", "ft-impedance-setpoint", "--solver", "nonsense", "--out",
                   str(tmp_path / "b"))
    assert_one_line_error(r, "--solver", "--t-final")


def test_step_longer_than_the_run_is_refused(tmp_path, capsys):
    r = in_process(capsys, "run", "bouncing-ball", "--h", "1", "--t-final", "0.05", "--out",
                   str(tmp_path))
    assert_one_line_error(r, "h = 1", "t_final = 0.05")
    assert not (tmp_path / "trajectory.npz").exists()


def test_impossible_allocations_are_refused_with_the_estimate(tmp_path, capsys):
    for args in (("--t-final", "1e9"), ("--h", "1e-300")):
        r = in_process(capsys, "run", "bouncing-ball", *args, "--out", str(tmp_path / "x"))
        assert_one_line_error(r, "would need", "bound")


def test_set_takes_several_assignments_after_one_flag():
    a = _parser().parse_args(["run", "p", "--out", "d", "--set", "contact=kelvin-voigt-coulomb",
                              "k=1e6", "b=630", "--set", "mu=0.2"])
    assert a.set == ["contact=kelvin-voigt-coulomb", "k=1e6", "b=630", "mu=0.2"]
