"""CLI contract: files and arrays written by ``nsmb run``; errors for bad --set keys."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def nsmb(*args):
    return subprocess.run([sys.executable, "-m", "nsmb", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)


def test_problems_lists_the_validation_problems():
    r = nsmb("problems")
    assert r.returncode == 0, r.stderr
    for name in ("bouncing-ball", "block-incline", "disk-incline", "newtons-cradle"):
        assert name in r.stdout


def test_run_writes_the_contract_files(tmp_path):
    r = nsmb("run", "bouncing-ball", "--out", str(tmp_path), "--h", "1e-3", "--t-final", "1",
             "--set", "e=0.5", "--solver", "prox")
    assert r.returncode == 0, r.stderr
    z = np.load(tmp_path / "trajectory.npz")
    n = 1000
    assert z["t"].shape == (n + 1,)
    assert z["q"].shape == (n + 1, 3) and z["u"].shape == (n + 1, 3)
    for k in ("lambda_n", "lambda_t", "gap", "gamma_n", "gamma_t"):
        assert z[k].shape == (n, 1), k
    assert z["residual"].shape == (n,) and z["iterations"].shape == (n,)
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert stats["steps"] == n and stats["us_per_step"] > 0 and stats["loop_wall_s"] > 0
    events = json.loads((tmp_path / "events.json").read_text())
    assert any(e["type"] == "impact" for e in events)
    meta = json.loads(str(z["metadata_json"]))
    assert meta["parameters"]["e"] == 0.5


def test_unknown_set_key_is_a_clear_error(tmp_path):
    r = nsmb("run", "bouncing-ball", "--out", str(tmp_path), "--set", "bogus=1")
    assert r.returncode == 2
    assert "bogus" in r.stderr and "valid keys" in r.stderr
    assert not (tmp_path / "trajectory.npz").exists()
