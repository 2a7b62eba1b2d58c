"""Figure workers (nsmb.figpool): the same PNG bytes as in process, failures redrawn in the
parent with their own error, no worker left behind, and the nonfixed-grasp run's figures
identical with and without workers."""

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from nsmb import figpool
from nsmb.figpool import FigureJob, FigurePool, configured_workers, draw, split
from nsmb.plots import new_figure

ROOT = Path(__file__).resolve().parents[1]
linux_2cores = pytest.mark.skipif(configured_workers({}) < 2,
                                  reason="figure workers need Linux and two usable cores")


def sine_figure(freq: float, label: str):
    """A small figure with a mathtext label (module level: a worker unpickles it by name)."""
    fig, ax = new_figure((4.0, 3.0))
    t = np.linspace(0.0, 1.0, 2001)
    ax.plot(t, np.sin(2 * np.pi * freq * t))
    ax.set_ylabel(label)
    ax.set_xlabel("t (s)")
    return fig


def failing_figure(message: str):
    raise RuntimeError(message)


def slow_figure(seconds: float):
    time.sleep(seconds)
    return sine_figure(1.0, "x")


def _jobs(out: Path, n: int = 3) -> list[FigureJob]:
    return [FigureJob(out / f"f{k}.png", sine_figure, (1.0 + k, rf"$\gamma_{{N_{k}}}$ (m/s)"),
                      weight=1.0 + k) for k in range(n)]


def test_split_balances_weights_and_keeps_every_job_once():
    jobs = [FigureJob(Path(f"{k}"), sine_figure, weight=w) for k, w in enumerate((4, 3, 4, 4))]
    shares = split(jobs, 2)
    assert sorted(i for s in shares for i in s) == [0, 1, 2, 3]
    loads = [sum(jobs[i].weight for i in s) for s in shares]
    assert loads == [8, 7]  # the best split of 4+3+4+4 into two
    assert split(jobs, 2) == shares  # deterministic
    assert split(jobs[:1], 3) == [[0]]  # empty shares dropped


def test_idle_cores_reads_the_running_threads():
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    assert figpool.idle_cores("0.50 0.40 0.30 1/345 6789") == cores - 1
    assert figpool.idle_cores("7.41 7.55 6.04 9/512 6789") == cores - 9
    assert figpool.idle_cores("garbled") == cores  # unreadable: assume idle


def test_a_busy_machine_draws_in_process(tmp_path):
    with figpool.started(True, workers=2, idle=False) as pool:
        assert pool is None
        paths = figpool.save_figures(_jobs(tmp_path, 1))
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_configured_workers_reads_the_environment():
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    assert configured_workers({"NSMB_FIGURE_WORKERS": "0"}) == 0
    if sys.platform.startswith("linux"):
        assert configured_workers({"NSMB_FIGURE_WORKERS": "3"}) == min(3, cores)
        assert configured_workers({}) == min(figpool.DEFAULT_WORKERS, cores)
    with pytest.raises(ValueError, match=r"NSMB_FIGURE_WORKERS must be an integer >= 0, "
                                         r"got '-1'"):
        configured_workers({"NSMB_FIGURE_WORKERS": "-1"})
    with pytest.raises(ValueError, match="workers must be >= 2"):
        FigurePool(1)


@linux_2cores
def test_pool_writes_the_same_bytes_as_in_process(tmp_path):
    (tmp_path / "pool").mkdir()
    (tmp_path / "here").mkdir()
    pool = FigurePool(2)
    try:
        paths = pool.submit(_jobs(tmp_path / "pool"))()
    finally:
        pool.close()
    assert pool.drawn == 3 and pool.pid is None
    here = [draw(j) for j in _jobs(tmp_path / "here")]
    assert [p.name for p in paths] == ["f0.png", "f1.png", "f2.png"]
    for a, b in zip(paths, here, strict=True):
        assert a.read_bytes() == b.read_bytes()


@linux_2cores
def test_a_job_failing_in_a_worker_is_redrawn_in_the_parent_with_its_error(tmp_path):
    jobs = [*_jobs(tmp_path, 2), FigureJob(tmp_path / "bad.png", failing_figure, ("boom 42",))]
    pool = FigurePool(2)
    try:
        wait = pool.submit(jobs)
        with pytest.raises(RuntimeError, match="boom 42"):
            wait()
    finally:
        pool.close()
    assert pool.drawn == 2 and (tmp_path / "f0.png").exists() and (tmp_path / "f1.png").exists()


@linux_2cores
def test_closing_ends_every_worker_at_once(tmp_path):
    jobs = [FigureJob(tmp_path / f"s{k}.png", slow_figure, (30.0,)) for k in range(2)]
    pool = FigurePool(2)
    zygote = pool.pid
    pool.submit(jobs)
    time.sleep(0.5)  # the zygote has forked its second worker
    t0 = time.perf_counter()
    pool.close()
    assert time.perf_counter() - t0 < 5.0
    with pytest.raises(ProcessLookupError):  # no process of the group is left, once the
        for _ in range(50):                  # orphaned second worker is reaped by init
            os.killpg(zygote, 0)
            time.sleep(0.1)
    assert not list(tmp_path.glob("*.png"))


@linux_2cores
def test_an_unused_pool_ends_cleanly():
    with figpool.started(True, workers=2, idle=True) as pool:
        assert pool is not None and pool.pid is not None
        zygote = pool.pid
    assert pool.pid is None
    with pytest.raises(ChildProcessError):
        os.waitpid(zygote, os.WNOHANG)  # reaped


def test_without_a_pool_figures_are_drawn_in_process(tmp_path):
    with figpool.started(False) as pool:
        assert pool is None
        paths = figpool.save_figures(_jobs(tmp_path, 2))
    assert [p.name for p in paths] == ["f0.png", "f1.png"]


@linux_2cores
def test_nonfixed_grasp_figures_identical_with_and_without_workers(tmp_path):
    runs = {}
    for workers in ("2", "0"):
        out = tmp_path / f"w{workers}"
        env = {**os.environ, "PYTHONPATH": str(ROOT), "NSMB_FIGURE_WORKERS": workers}
        r = subprocess.run([sys.executable, "-m", "nsmb", "run", "nonfixed-grasp", "--out",
                            str(out), "--t-final", "0.3", "--quiet"], cwd=ROOT, env=env,
                           capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, r.stderr
        runs[workers] = {p.name: p.read_bytes() for p in sorted(out.glob("*.png"))}
    assert sorted(runs["2"]) == ["contact_impulses.png", "contact_velocities.png",
                                 "joints.png", "object.png"]
    assert runs["2"] == runs["0"]
