"""A scene file (a ``.py`` defining ``SCENE = Scene(...)``) runs, lists, replays and sweeps like
a built-in problem; every fault of the file is one ``nsmb: error:`` line and exit 2."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.reliability.helpers import assert_one_line_error

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "incline_stop.py"

#: a valid scene file whose Scene leaves the name empty: the file's stem names it
UNNAMED = '''
from nsmb.model import Contact, Disk, HalfPlane, Model, RigidBody, State
from nsmb.studies.base import Scene, SceneSetup


def build(p):
    disk = RigidBody("disk", 1.0, 0.5 * p["r"] ** 2, Disk(p["r"]))
    model = Model(bodies=(disk,), obstacles=(HalfPlane("ground"),),
                  contacts=(Contact("disk", "ground", mu=0.5),))
    return SceneSetup(model, State(0.0, [0.0, p["r"], 0.0], [0.0, 0.0, 0.0]))


SCENE = Scene("", "a disk resting on the ground", {"r": 0.1}, build, h=1e-3, t_final=0.5)
'''


def _nsmb(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nsmb", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=600, env=_env())


def _main(capsys, *args: str) -> subprocess.CompletedProcess:
    """``nsmb ARGS`` in process (:func:`nsmb.cli.main`, output from ``capsys``), for tests of
    the command's messages, exit status and files rather than of the process; the same
    ``returncode``/``stdout``/``stderr`` fields as :func:`_nsmb`."""
    from nsmb.cli import main

    capsys.readouterr()
    status = main(list(args))
    out, err = capsys.readouterr()
    return subprocess.CompletedProcess(["nsmb", *args], status, out, err)


def _env() -> dict[str, str]:
    import os

    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


@pytest.mark.parametrize("body, words", [
    (None, ["does not exist"]),
    ("X = 1\n", ["defines no SCENE"]),
    ("SCENE = 3\n", ["SCENE must be an nsmb.studies.base.Scene, got int"]),
    ("raise RuntimeError('boom in the file')\n", ["failed to import", "RuntimeError",
                                                  "boom in the file"]),
    ("def broken(:\n", ["failed to import", "SyntaxError"]),
    ("import a_module_nobody_has\n", ["failed to import", "ModuleNotFoundError",
                                      "a_module_nobody_has"]),
    ("from nsmb.studies.base import Scene\nSCENE = Scene('x', 'd', {})\n",
     ["neither a build nor a run"]),
])
def test_a_faulty_scene_file_is_one_line_naming_it_and_exit_2(tmp_path, capsys, body, words):
    path = tmp_path / "my_scene.py"
    if body is not None:
        path.write_text(body)
    r = _main(capsys, "run", str(path), "--out", str(tmp_path / "out"))
    assert_one_line_error(r, "nsmb: error: scene file", str(path), *words)
    assert not (tmp_path / "out").exists()  # nothing written


def test_not_a_py_file_and_plain_names_keep_their_meaning(tmp_path, capsys, monkeypatch):
    txt = tmp_path / "scene.txt"
    txt.write_text("SCENE = 1\n")
    assert_one_line_error(_main(capsys, "run", str(txt), "--out", str(tmp_path / "o")),
                          str(txt), "is not a .py file")
    assert_one_line_error(_main(capsys, "run", str(tmp_path), "--out", str(tmp_path / "o")),
                          "is not a .py file")
    # a name without a separator or .py ending is a built-in problem, never a file
    (tmp_path / "block-incline").write_text("raise SystemExit(9)\n")
    monkeypatch.chdir(tmp_path)
    assert_one_line_error(_main(capsys, "run", "no-such-problem", "--out", str(tmp_path / "o")),
                          "unknown problem 'no-such-problem'")


def test_set_on_a_scene_file_is_checked_against_its_defaults(tmp_path, capsys):
    out = tmp_path / "o"
    assert_one_line_error(_main(capsys, "run", str(EXAMPLE), "--out", str(out), "--set",
                                "nope=1"), "unknown parameter 'nope'", "incline-stop",
                          "valid keys")
    assert_one_line_error(_main(capsys, "run", str(EXAMPLE), "--out", str(out), "--set",
                                "mu=abc"), "mu")
    assert_one_line_error(_main(capsys, "run", str(EXAMPLE), "--out", str(out), "--set",
                                "theta_deg=95"), "theta_deg must lie in [0, 90), got 95.0")


def test_a_scene_file_run_summary_names_the_file_and_its_docs_page(tmp_path, capsys):
    """The end-of-run summary of a file scene names the file (not only its stem) and sends
    the reader to the page on scene files."""
    r = _main(capsys, "run", str(EXAMPLE), "--out", str(tmp_path / "o"), "--t-final", "0.05")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0].startswith(f"nsmb: {EXAMPLE} -> ")
    assert "read: docs/own-system.md" in r.stdout


def test_problems_dir_lists_scene_files_and_notes_the_others(tmp_path, capsys):
    shutil.copy(EXAMPLE, tmp_path / "incline_stop.py")
    (tmp_path / "rest_disk.py").write_text(UNNAMED)
    (tmp_path / "helpers.py").write_text("def f():\n    return 1\n")
    (tmp_path / "broken.py").write_text("raise ValueError('not today')\n")
    (tmp_path / "notes.txt").write_text("not python\n")
    r = _main(capsys, "problems", str(tmp_path))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].split()[0] == "incline-stop" and "end stop" in lines[0]
    assert "h=0.001 t_final=1; --set mu=0.3 theta_deg=30.0 L=0.5" in lines[1]
    assert lines[2].split()[0] == "rest_disk"  # the unnamed scene takes the file's stem
    assert "h=0.001 t_final=0.5; --set r=0.1" in lines[3]
    assert len(lines) == 4
    notes = r.stderr.splitlines()
    assert len(notes) == 2
    assert "broken.py" in notes[0] and "ValueError: not today" in notes[0]
    assert "helpers.py" in notes[1] and "defines no SCENE" in notes[1]
    # the built-in listing is unchanged and a directory that is not one is exit 2
    assert _main(capsys, "problems").stdout.splitlines()[0].split()[0] == "block-incline"
    assert_one_line_error(_main(capsys, "problems", str(tmp_path / "missing")),
                          "is not a directory")


def test_a_scene_file_run_replays_from_its_saved_files_alone(tmp_path, capsys):
    """Run a copy of the example, delete the file, replay the directory (visual.json holds
    the planar box and both obstacles); ``--record-every`` works as for built-in scenes.
    The replay runs in a process of its own, which has never imported the scene file."""
    pytest.importorskip("meshcat")
    from nsmb.trajectory import Trajectory

    scene = tmp_path / "src" / "stop_copy.py"
    scene.parent.mkdir()
    shutil.copy(EXAMPLE, scene)
    out = tmp_path / "run"
    r = _main(capsys, "run", str(scene), "--out", str(out), "--t-final", "0.8",
              "--record-every", "10", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["steps"] == 800
    traj = Trajectory.load(out / "trajectory.npz")
    assert traj.q.shape[0] == 81 and traj.metadata["scene_file"]["path"] == str(scene)
    shutil.rmtree(scene.parent)
    r = _nsmb("replay", str(out), "--html", str(tmp_path / "r.html"))
    assert r.returncode == 0, r.stderr
    html = (tmp_path / "r.html").read_text()
    assert "<title>nsmb replay: incline-stop</title>" in html
    for k in range(4):  # the box's corner contacts with both obstacles, from visual.json
        assert f'"box|incline#{k}"' in html and f'"box|stop#{k}"' in html


def test_sweep_over_a_scene_file_uses_its_summarize(tmp_path, capsys, monkeypatch):
    """Two grid points: μ = 0.3 slides onto the stop at t*, μ = 0.7 (> tan 30°) sticks."""
    from nsmb.sweep import read_csv

    out = tmp_path / "sw"
    monkeypatch.chdir(ROOT)  # the scene file's path is relative to the checkout
    r = _main(capsys, "sweep", "examples/incline_stop.py", "--grid", "mu=0.3,0.7", "--out",
              str(out), "--workers", "1", "--t-final", "1.0", "--no-progress")
    assert r.returncode == 0, r.stderr
    rows = read_csv(out / "sweep.csv")
    assert [r["mu"] for r in rows] == [0.3, 0.7]
    slide, stick = rows
    assert abs(slide["slid_m"] - slide["slid_analytic_m"]) < 1.6e-3  # h v*: one step's travel
    assert abs(slide["t_stop_s"] - slide["t_stop_analytic_s"]) <= 1e-3  # one step h
    assert abs(stick["slid_m"]) < 1e-9 and stick["slid_analytic_m"] == 0.0
    assert np.isnan(stick["t_stop_s"]) and np.isnan(stick["t_stop_analytic_s"])


def test_load_scene_file_imports_once_without_touching_sys_path(tmp_path):
    from nsmb.studies import load_scene_file, run_scene

    path = tmp_path / "rest_disk.py"
    path.write_text(UNNAMED)
    before = list(sys.path)
    a, b = load_scene_file(path), load_scene_file(str(path))
    assert sys.path == before
    assert a.name == b.name == "rest_disk" and a.build is b.build  # imported once
    assert a.source["sha256"] == b.source["sha256"] and b.source["path"] == str(path)
    path.write_text(UNNAMED.replace("mu=0.5", "mu=0.25"))  # new contents: imported anew
    c = load_scene_file(path)
    assert c.source["sha256"] != a.source["sha256"] and c.build is not a.build
    traj = run_scene(str(path), t_final=0.01)
    assert traj.metadata["scene_file"] == c.source and traj.metadata["problem"] == "rest_disk"
    again = run_scene(str(path), t_final=0.01)  # same file, same inputs: the same bits
    assert np.array_equal(traj.q, again.q) and np.array_equal(traj.lambda_n, again.lambda_n)
