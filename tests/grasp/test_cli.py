"""`nsmb run nonfixed-grasp[-impact]` writes the engine's files plus the scene's figures."""

import json
import subprocess

import numpy as np
import pytest


@pytest.fixture
def _run(capsys):
    """``nsmb run ARGS`` through :func:`nsmb.cli.main` in this process (output from
    ``capsys``); returns ``returncode``, ``stdout`` and ``stderr`` as a subprocess would. The
    tests check the command's files and exit status, not a process start-up."""
    from nsmb.cli import main

    def run(*args: str) -> subprocess.CompletedProcess:
        capsys.readouterr()
        status = main(["run", *args])
        out, err = capsys.readouterr()
        return subprocess.CompletedProcess(["nsmb", "run", *args], status, out, err)

    return run


def test_run_nonfixed_grasp_writes_trajectory_events_stats_and_figures(tmp_path, _run):
    out = tmp_path / "s1"
    r = _run("nonfixed-grasp", "--out", str(out), "--t-final", "0.02")
    assert r.returncode == 0, r.stderr
    for name in ("trajectory.npz", "events.json", "stats.json", "grasp_report.json",
                 "joints.png", "object.png", "contact_velocities.png", "contact_impulses.png"):
        assert (out / name).stat().st_size > 0, name
    stats = json.loads((out / "stats.json").read_text())
    assert stats["steps"] == 500 and stats["us_per_step"] > 0
    with np.load(out / "trajectory.npz") as z:
        assert z["q"].shape == (501, 7) and z["lambda_n"].shape == (500, 2)
        meta = json.loads(str(z["metadata_json"]))
    assert meta["problem"] == "nonfixed-grasp"
    assert meta["grasp_parameters"]["mu"] == 0.3 and meta["grasp_parameters"]["h"] == 4e-5
    rep = json.loads((out / "grasp_report.json").read_text())
    assert rep["acceptance"]["residual_max"] <= 1e-8


def test_run_impact_scene_with_settings_and_zoom(tmp_path, _run):
    out = tmp_path / "s2"
    r = _run("nonfixed-grasp-impact", "--out", str(out), "--t-final", "0.06",
             "--set", "mu=0.4", "--set", "l1=0.31")
    assert r.returncode == 0, r.stderr
    assert (out / "contact_velocities_zoom.png").exists()
    with np.load(out / "trajectory.npz") as z:
        meta = json.loads(str(z["metadata_json"]))
    gp = meta["grasp_parameters"]
    assert gp["mu"] == 0.4 and gp["e_N"] == 0.99 and gp["lc1"] == 0.155   # lc1 follows l1
    rep = json.loads((out / "grasp_report.json").read_text())
    assert any(e.get("impact") for e in rep["transitions"])


def test_kelvin_voigt_variant_and_bad_input(tmp_path, _run):
    out = tmp_path / "kv"
    r = _run("nonfixed-grasp", "--out", str(out), "--t-final", "0.01",
             "--set", "contact=kelvin-voigt", "--set", "k=1e6", "--set", "b=630")
    assert r.returncode == 0, r.stderr
    with np.load(out / "trajectory.npz") as z:
        assert z["kv_force"].shape == (250, 2) and z["lambda_n"].shape == (250, 0)
    out = tmp_path / "kvc"  # compliant rows with Coulomb friction: figures with ±μΛ_N
    r = _run("nonfixed-grasp", "--out", str(out), "--t-final", "0.01",
             "--set", "contact=kelvin-voigt-coulomb", "--set", "k=1e6", "--set", "b=630")
    assert r.returncode == 0, r.stderr
    assert (out / "contact_impulses.png").stat().st_size > 0
    with np.load(out / "trajectory.npz") as z:
        assert z["lambda_n"].shape == (250, 2) and np.all(z["lambda_n"][-1] > 0.0)
        assert np.all(z["status"] == 0) and z["residual"].max() <= 1e-9
    r = _run("nonfixed-grasp", "--out", str(tmp_path / "bad"), "--set", "massy=1")
    assert r.returncode == 2 and "massy" in r.stderr
