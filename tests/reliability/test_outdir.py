"""Output directories: checked before the run, written atomically, one run per directory."""

from __future__ import annotations

import errno
import json
import time

import numpy as np
import pytest

from nsmb.outdir import MANIFEST, OutputError, RunDir, atomic_path
from nsmb.trajectory import Trajectory
from tests.reliability.helpers import assert_one_line_error, in_process


def test_out_that_is_a_file_is_refused_before_simulating(tmp_path, capsys):
    f = tmp_path / "some_existing_file"
    f.write_text("keep me")
    t0 = time.perf_counter()
    # nonfixed-grasp takes minutes to simulate: the check must come first
    r = in_process(capsys, "run", "nonfixed-grasp", "--out", str(f))
    assert time.perf_counter() - t0 < 60
    assert_one_line_error(r, "--out", "is a file")
    assert f.read_text() == "keep me"


def test_foreign_non_empty_directory_is_refused(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    r = in_process(capsys, "run", "bouncing-ball", "--out", str(tmp_path), "--h", "1e-3",
                   "--t-final", "0.1")
    assert_one_line_error(r, "not empty", MANIFEST, "notes.txt")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_save_that_fails_midway_keeps_the_old_file(tmp_path, monkeypatch):
    """Disk full while writing: the earlier trajectory.npz stays whole, no temp file is left."""
    n = 4
    z = np.zeros((n, 1))
    zi = np.zeros(n, dtype=np.int64)
    traj = Trajectory(t=np.arange(n + 1.0), q=np.ones((n + 1, 2)), u=np.ones((n + 1, 2)),
                      lambda_n=z, lambda_t=z, gap=z, gamma_n=z, gamma_t=z, gamma_n_pre=z,
                      lambda_b=z, kv_force=z, residual=np.zeros(n), iterations=zi, method=zi,
                      status=zi, n_active=zi)
    path = tmp_path / "trajectory.npz"
    traj.save(path)
    good = path.read_bytes()

    real = np.savez

    def full_disk(fh, **arrays):
        real(fh, **{k: arrays[k] for k in list(arrays)[:3]})  # part of the file, then ENOSPC
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(np, "savez", full_disk)
    traj.q[:] = 7.0
    with pytest.raises(OSError):
        traj.save(path)
    assert path.read_bytes() == good
    assert Trajectory.load(path).q[0, 0] == 1.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trajectory.npz"]


def test_atomic_path_into_a_missing_directory_is_a_clear_error(tmp_path):
    with pytest.raises(OutputError, match="does not exist"), atomic_path(tmp_path / "no" / "f"):
        pass


def test_write_failure_reports_one_line_and_keeps_the_earlier_run(short_ball, monkeypatch,
                                                                    capsys):
    """``nsmb run`` into a directory holding a good run; writing fails (injected ENOSPC)."""
    from nsmb import cli

    before = {p.name: p.read_bytes() for p in short_ball.iterdir()}

    def full_disk(self, path):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Trajectory, "save", full_disk)
    rc = cli.main(["run", "bouncing-ball", "--out", str(short_ball), "--h", "1e-3",
                   "--t-final", "0.3"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "No space left on device" in err and "Traceback" not in err
    assert {p.name: p.read_bytes() for p in short_ball.iterdir()} == before


def test_rerun_replaces_every_file_of_the_earlier_run(tmp_path, capsys):
    """An earlier run's visual.json (r = 0.3) and a file only it wrote do not survive."""
    out = tmp_path / "run"
    r = in_process(capsys, "run", "bouncing-ball", "--out", str(out), "--h", "1e-3", "--t-final",
                   "0.2", "--set", "r=0.3")
    assert r.returncode == 0, r.stderr
    (out / "fig_old.png").write_bytes(b"old figure")
    RunDir(out, None).add("fig_old.png")  # as if that run had written it
    r = in_process(capsys, "run", "bouncing-ball", "--out", str(out), "--h", "1e-3", "--t-final",
                   "0.2", "--set", "r=0.1")
    assert r.returncode == 0, r.stderr
    assert not (out / "fig_old.png").exists()
    visual = (out / "visual.json").read_text()
    assert '"radius": 0.1' in visual and '"radius": 0.3' not in visual
    m = json.loads((out / MANIFEST).read_text())
    assert sorted(m["files"]) == sorted(p.name for p in out.iterdir() if p.name != MANIFEST)
    assert m["complete"] is True and m["exit_status"] == 0
