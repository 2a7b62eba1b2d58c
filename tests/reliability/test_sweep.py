"""``nsmb sweep``: rows kept as they finish, resumed, a dying worker fails only its task."""

from __future__ import annotations

import json

from nsmb.sweep.runner import TIMING_COLUMNS, _run_loky, make_tasks
from nsmb.sweep.table import physics_view, read_csv
from tests.reliability.helpers import crash_on_second, in_process

GRID = ("--grid", "e=0.2,0.5,0.8")
SHORT = ("--h", "1e-3", "--t-final", "0.2", "--no-progress", "--workers", "1")


def test_dying_worker_fails_only_its_task():
    tasks = make_tasks("bouncing-ball", {"e": [0.2, 0.5, 0.8]}, h=1e-3, t_final=0.1)
    seen = []
    rows = _run_loky(tasks, 2, seen.append, fn=crash_on_second)
    by = {r["index"]: r for r in rows}
    assert sorted(by) == [0, 1, 2] and len(seen) == 3
    assert by[1]["status"] == "error" and "worker process died" in by[1]["error"]
    assert by[0]["status"] == by[2]["status"] == "ok"


def test_all_rows_failing_is_a_failure(tmp_path, capsys):
    r = in_process(capsys, "sweep", "bouncing-ball", *GRID, "--out", str(tmp_path), "--h", "1e-3",
             "--t-final", "0.2", "--solver", "lemke-typo", "--no-progress", "--workers", "1")
    assert r.returncode == 3, r.stderr
    info = json.loads(r.stdout.strip().splitlines()[-1])
    assert info["failed"] == info["runs"] == 3


def test_rows_are_logged_and_a_rerun_skips_the_finished_ones(tmp_path, capsys):
    r = in_process(capsys, "sweep", "bouncing-ball", *GRID, "--out", str(tmp_path), *SHORT)
    assert r.returncode == 0, r.stderr
    log = (tmp_path / "sweep_rows.jsonl").read_text().splitlines()
    assert len(log) == 1 + 3
    first = read_csv(tmp_path / "sweep.csv")
    # drop one finished row, as if the sweep had been killed before it: the rerun runs it only
    (tmp_path / "sweep_rows.jsonl").write_text("\n".join(log[:-1]) + "\n")
    r = in_process(capsys, "sweep", "bouncing-ball", *GRID, "--out", str(tmp_path), *SHORT)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1])["resumed"] == 2
    again = read_csv(tmp_path / "sweep.csv")
    assert physics_view(again, TIMING_COLUMNS) == physics_view(first, TIMING_COLUMNS)
    # another grid into the same directory starts afresh and leaves no stale rows
    r = in_process(capsys, "sweep", "bouncing-ball", "--grid", "e=0.3", "--out", str(tmp_path),
                   *SHORT)
    assert r.returncode == 0, r.stderr
    assert len((tmp_path / "sweep_rows.jsonl").read_text().splitlines()) == 2


def test_interrupted_sweep_keeps_finished_rows_and_resumes(tmp_path, capsys):
    """SIGINT during the second of three in-process runs: exit 130, row 0 kept; the rerun
    runs rows 1 and 2 only. Each row is 1.2e6 steps (about a second on an idle machine),
    so the signal, sent within 0.05 s of row 0's log line, lands inside row 1. The
    interrupted sweep is a process of its own (the signal and its exit status are the
    point); the rerun, checked by its JSON line, runs in this process."""
    import signal
    import time

    from tests.reliability.helpers import popen

    args = ("sweep", "bouncing-ball", *GRID, "--out", str(tmp_path), "--t-final", "120",
            "--no-progress", "--workers", "1")
    p = popen(*args)
    log = tmp_path / "sweep_rows.jsonl"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 300:
        if log.is_file() and len(log.read_text().splitlines()) >= 2:
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    _, stderr = p.communicate(timeout=120)
    assert p.returncode == 130, stderr
    assert "Traceback" not in stderr
    rows = [json.loads(ln) for ln in log.read_text().splitlines()[1:]]
    assert [r["index"] for r in rows if r["status"] == "ok"] == [0]
    assert not (tmp_path / "sweep.csv").exists()
    r = in_process(capsys, *args)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout.strip().splitlines()[-1])
    assert info["resumed"] == 1 and info["runs"] == 3 and info["failed"] == 0
