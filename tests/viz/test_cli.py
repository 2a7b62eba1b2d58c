"""``nsmb replay`` from the command line: outputs, bad input, missing meshcat, live server."""

import os
import re
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _entry():
    """``python -m nsmb`` once the engine's CLI is on main, else the standalone viz entry."""
    if (ROOT / "nsmb" / "cli.py").is_file():
        return [sys.executable, "-m", "nsmb"]
    return [sys.executable, "-m", "nsmb.viz.cli"]


def _run(args, env=None, timeout=120):
    return subprocess.run(_entry() + args, cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, env=env)


def _main(args, capsys) -> subprocess.CompletedProcess:
    """``nsmb ARGS`` in process (:func:`nsmb.cli.main`), for tests of the command's outputs
    and exit status rather than of the process: the same result fields as :func:`_run`."""
    from nsmb.cli import main

    capsys.readouterr()
    status = main(args)
    out, err = capsys.readouterr()
    return subprocess.CompletedProcess(["nsmb", *args], status, out, err)


def test_replay_writes_html_and_gif(ball_dir, tmp_path, capsys):
    pytest.importorskip("meshcat")
    html, gif = tmp_path / "r.html", tmp_path / "r.gif"
    p = _main(["replay", str(ball_dir), "--html", str(html), "--gif", str(gif), "--fps", "6",
               "--speed", "0.5"], capsys)
    assert p.returncode == 0, p.stderr
    assert "13 frames" in p.stdout
    assert html.stat().st_size > 500_000 and gif.stat().st_size > 1000


def test_default_output_is_replay_html_next_to_the_trajectory(ball_dir, capsys):
    pytest.importorskip("meshcat")
    p = _main(["replay", str(ball_dir / "trajectory.npz"), "--fps", "5"], capsys)
    assert p.returncode == 0, p.stderr
    assert (ball_dir / "replay.html").is_file()


@pytest.mark.parametrize("args, needle", [
    (["--fps", "0"], "--fps must be > 0"),
    (["--speed", "abc"], "--speed must be a number"),
])
def test_bad_options_are_rejected(ball_dir, args, needle):
    p = _run(["replay", str(ball_dir)] + args)
    assert p.returncode == 2 and needle in p.stderr


def test_bad_paths_and_intervals_give_clear_errors(ball_dir, tmp_path, capsys):
    p = _main(["replay", str(tmp_path / "missing")], capsys)
    assert p.returncode == 2 and "run directory" in p.stderr
    p = _main(["replay", str(ball_dir), "--t-start", "5"], capsys)
    assert p.returncode == 2 and "t_start" in p.stderr


def test_missing_meshcat_names_the_extra(ball_dir, tmp_path):
    """With meshcat unimportable, replay says to `pip install .[viz]` (the GIF still works)."""
    block = tmp_path / "block"
    (block / "meshcat").mkdir(parents=True)
    (block / "meshcat" / "__init__.py").write_text("raise ImportError('blocked for the test')\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(block), str(ROOT)]))
    p = _run(["replay", str(ball_dir), "--html", str(tmp_path / "x.html")], env=env)
    assert p.returncode == 3
    assert "pip install .[viz]" in p.stderr
    assert not (tmp_path / "x.html").exists()
    p = _run(["replay", str(ball_dir), "--gif", str(tmp_path / "x.gif"), "--fps", "5"], env=env)
    assert p.returncode == 0, p.stderr


def test_live_serves_on_localhost_and_shuts_the_server_down(ball_dir):
    pytest.importorskip("meshcat")
    proc = subprocess.Popen(_entry() + ["replay", str(ball_dir), "--live", "--live-seconds", "4",
                                        "--fps", "5"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        line = ""
        t0 = time.monotonic()
        while "serving" not in line and time.monotonic() - t0 < 60:
            line = proc.stdout.readline()
            if not line and proc.poll() is not None:
                break
        m = re.search(r"serving (http://127\.0\.0\.1:\d+/static/) \(server pid (\d+)\)", line)
        assert m, (line, proc.stderr.read() if proc.poll() is not None else "")
        url, pid = m.group(1), int(m.group(2))
        with urllib.request.urlopen(url, timeout=10) as r:
            page = r.read().decode()
        assert r.status == 200 and "main.min.js" in page
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert f"server pid {pid} stopped" in out
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


@pytest.mark.skipif(not (ROOT / "nsmb" / "cli.py").is_file(), reason="engine CLI not present")
def test_run_with_html_writes_the_replay_next_to_the_trajectory(tmp_path, capsys):
    pytest.importorskip("meshcat")
    out = tmp_path / "ball"
    p = _main(["run", "bouncing-ball", "--out", str(out), "--t-final", "0.2", "--html"], capsys)
    assert p.returncode == 0, p.stderr
    assert (out / "trajectory.npz").is_file() and (out / "replay.html").is_file()
    assert "replay.html" in p.stdout
