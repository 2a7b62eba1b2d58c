"""``python -m nsmb sweep`` end to end: table, map and metadata files; bad input exits 2."""

import json
import subprocess
import sys
from pathlib import Path

from nsmb.sweep import read_csv

ROOT = Path(__file__).resolve().parents[2]


def _nsmb(*args):
    return subprocess.run([sys.executable, "-m", "nsmb", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)


def test_cli_sweep_writes_table_and_map(tmp_path):
    out = tmp_path / "sw"
    p = _nsmb("sweep", "block-incline", "--grid", "mu=0.2:0.6:2", "--grid", "theta_deg=10,25",
              "--out", str(out), "--workers", "1", "--t-final", "0.1", "--no-progress")
    assert p.returncode == 0, p.stderr
    rows = read_csv(out / "sweep.csv")
    assert [(r["mu"], r["theta_deg"]) for r in rows] == [(0.2, 10.0), (0.2, 25.0),
                                                         (0.6, 10.0), (0.6, 25.0)]
    assert [r["held"] for r in rows] == [True, False, True, True]
    assert (out / "sweep_map.png").stat().st_size > 1000
    info = json.loads((out / "sweep.json").read_text())
    assert info["runs"] == 4 and info["failed"] == 0 and info["backend"] == "loky"


def test_cli_sweep_bad_input_exits_2(tmp_path):
    p = _nsmb("sweep", "block-incline", "--grid", "mu=0:1", "--out", str(tmp_path))
    assert p.returncode == 2 and "start:stop:num" in p.stderr
    p = _nsmb("sweep", "block-incline", "--grid", "nope=1,2", "--out", str(tmp_path))
    assert p.returncode == 2 and "unknown parameter 'nope'" in p.stderr
    p = _nsmb("sweep", "block-incline", "--grid", "mu=1,2", "--out", str(tmp_path),
              "--scheduler", "tcp://127.0.0.1:1")
    assert p.returncode == 2 and "--backend dask" in p.stderr
