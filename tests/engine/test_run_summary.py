"""The end of ``nsmb run``: a summary a person reads, or one JSON line with ``--json``."""

import json

from nsmb.cli import main
from nsmb.summary import docs_page, file_note, scene_checks


def test_grasp_run_summary_names_the_verdict_contacts_files_and_page(tmp_path, capsys):
    out = tmp_path / "s1"
    assert main(["run", "nonfixed-grasp", "--out", str(out), "--t-final", "0.3"]) == 0
    text = capsys.readouterr().out
    assert "every step solved" in text
    # after the step on link 2 each fingertip leaves the active set for one step with a gap
    # of picometres (nsmb.events: a micro-release), the grasp holds
    for label in ("disk/arm1", "disk/arm3"):
        line = next(x for x in text.splitlines() if x.strip().startswith(label + ":"))
        assert "closed" in line and "micro-release" in line and "opened" not in line
        assert "sliding steps" in line
    assert "grasp_report.json" in text and "trajectory.npz" in text
    assert "read: docs/nonfixed-grasp.md" in text
    rep = json.loads((out / "grasp_report.json").read_text())
    assert all(c["openings"] == 0 and c["maintained"] for c in rep["per_contact"].values())
    # the scene's verdict is the report's: no bound exceeded, every contact maintained
    assert not [k for k, v in rep["acceptance"].items() if k.endswith("_viol") and v > 0]
    assert "  checks: contact laws hold at every step" in text
    assert "  grasp held: every contact maintained (grasp_report.json)" in text


def test_scene_checks_name_a_violated_bound_and_a_lost_contact(tmp_path):
    rep = {"acceptance": {"friction_cone_viol": 3e-9, "residual_viol": -1e-9,
                          "residual_max": 9e-9},
           "per_contact": {"disk/arm1": {"maintained": True},
                           "disk/arm3": {"maintained": False}}}
    (tmp_path / "grasp_report.json").write_text(json.dumps(rep))
    assert scene_checks(tmp_path, ["grasp_report.json"]) == [
        "checks: contact laws VIOLATED: friction_cone_viol > 0",
        "grasp lost: disk/arm3 opened (grasp_report.json)"]
    assert scene_checks(tmp_path, ["trajectory.npz"]) == []  # no report, no verdict
    (tmp_path / "grasp_report.json").write_text("{")
    assert scene_checks(tmp_path, ["grasp_report.json"]) == []  # unreadable: no verdict


def test_bouncing_ball_summary_counts_openings_and_impacts(tmp_path, capsys):
    assert main(["run", "bouncing-ball", "--out", str(tmp_path / "b"), "--t-final", "1.0"]) == 0
    text = capsys.readouterr().out
    line = next(x for x in text.splitlines() if x.strip().startswith("ball/ground:"))
    ev = json.loads((tmp_path / "b" / "events.json").read_text())
    n_open = sum(e["type"] == "open" for e in ev)
    n_imp = sum(e["type"] == "impact" for e in ev)
    assert n_open >= 1 and f"opened {n_open} time" in line and f"{n_imp} impacts" in line


def test_json_and_quiet(tmp_path, capsys):
    assert main(["run", "bouncing-ball", "--out", str(tmp_path / "j"), "--t-final", "0.1",
                 "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1 and json.loads(lines[0])["exit_status"] == 0
    assert main(["run", "bouncing-ball", "--out", str(tmp_path / "q"), "--t-final", "0.1",
                 "--quiet"]) == 0
    assert capsys.readouterr().out == ""


def test_file_notes_and_pages():
    assert "replay" in file_note("replay.html") and "Fig. 3.6" in file_note("fig_3_6_motion.png")
    assert file_note("my_plot.png") == "figure"
    assert file_note("unknown.bin") == ""
    assert docs_page("ft-impedance-setpoint") == "docs/ft-impedance.md"
    assert docs_page("my-own-scene") == "docs/index.md"
