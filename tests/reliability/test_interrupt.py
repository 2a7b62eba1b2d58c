"""Ctrl-C / SIGTERM: the run stops within a fraction of a second and its steps are saved."""

from __future__ import annotations

import json
import os
import signal
import threading
import time

import numpy as np

from nsmb import interrupt
from nsmb.outdir import MANIFEST
from nsmb.trajectory import Trajectory
from tests.reliability.helpers import popen, strict_load

# 2e7 steps of 1e-4 s: about a minute of stepping, far longer than the tests wait
LONG = ("run", "bouncing-ball", "--t-final", "2000", "--progress")


def _wait_for_progress(p, timeout: float = 300.0) -> None:
    """Block until the child's progress bar shows stepping (read from its stderr)."""
    t0 = time.monotonic()
    buf = ""
    while time.monotonic() - t0 < timeout:
        ch = p.stderr.read(1)
        if not ch:
            break
        buf += ch
        if "% " in buf and "steps" in buf:
            return
    raise AssertionError(f"no progress seen: {buf[-500:]!r}")


def _interrupt(tmp_path, sig: int):
    out = tmp_path / "run"
    p = popen(*LONG, "--out", str(out), "--json")
    _wait_for_progress(p)
    time.sleep(0.5)
    p.send_signal(sig)
    stdout, stderr = p.communicate(timeout=120)
    return out, p.returncode, stdout, stderr


def test_sigint_saves_the_steps_done_and_exits_130(tmp_path):
    out, rc, stdout, stderr = _interrupt(tmp_path, signal.SIGINT)
    assert rc == 130, stderr
    assert "Traceback" not in stderr
    st = strict_load(out / "stats.json")
    assert st["stopped_early"].startswith("interrupted by SIGINT")
    assert 0 < st["steps"] < 20_000_000
    traj = Trajectory.load(out / "trajectory.npz")
    assert traj.n_steps == st["steps"] and np.all(np.isfinite(traj.q))
    m = json.loads((out / MANIFEST).read_text())
    assert m["complete"] is False and m["exit_status"] == 130
    last = json.loads(stdout.strip().splitlines()[-1])
    assert last["exit_status"] == 130 and last["steps"] == st["steps"]
    # the progress bar ends at the count reached, not at 100 %
    assert "100.0%" not in stderr.rsplit("\r", 1)[-1]


def test_sigterm_exits_143_with_the_run_saved(tmp_path):
    out, rc, _, stderr = _interrupt(tmp_path, signal.SIGTERM)
    assert rc == 143, stderr
    assert "Traceback" not in stderr
    assert strict_load(out / "stats.json")["stopped_early"].startswith("interrupted by SIGTERM")


def test_signal_outside_the_loop_is_one_line(tmp_path):
    """SIGINT while the scene is imported and its kernels loaded: one line, exit 130."""
    p = popen("run", "bouncing-ball", "--out", str(tmp_path / "run"), "--t-final", "1")
    time.sleep(1.5)  # past the package import, before or during the scene set-up
    p.send_signal(signal.SIGINT)
    _, stderr = p.communicate(timeout=120)
    if p.returncode == 0:  # the machine was fast enough to finish first: nothing to test
        return
    assert p.returncode == 130, stderr
    assert "Traceback" not in stderr and len(stderr.strip().splitlines()) <= 2, stderr


def test_stop_latency_of_the_compiled_loop():
    """A real SIGINT 0.5 s into a long planar run ends ``simulate`` within 0.5 s.

    The loop runs in batches of about 0.1 s; the bound leaves room for the last batch and for
    building the trajectory of the steps done on a loaded machine.
    """
    from nsmb.studies import run_scene

    run_scene("bouncing-ball", h=1e-3, t_final=0.01)  # kernels loaded outside the timing
    fired = []

    def fire():
        fired.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    with interrupt.installed():
        timer = threading.Timer(0.5, fire)
        timer.start()
        traj = run_scene("bouncing-ball", t_final=2000.0)
        done = time.perf_counter()
        timer.join()
    latency = done - fired[0]
    assert traj.metadata["stopped_early"].startswith("interrupted by SIGINT")
    assert 0 < traj.n_steps < 20_000_000
    assert latency < 0.5, latency
