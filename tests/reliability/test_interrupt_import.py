"""Ctrl-C while ``nsmb`` is still starting (importing numpy, numba, the scenes): one line,
exit 130, never a ``KeyboardInterrupt`` traceback."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from tests.reliability.helpers import ROOT, popen

# `nsmb problems` without its cache imports every scene module (seconds even on a fast
# machine), so each delay lands in an import: of nsmb itself for the short ones (which took
# ~0.5 s before the handlers were installed first), of the scenes for the later ones
DELAYS = (0.3, 0.45, 0.6, 0.8, 1.1, 1.5)


def test_sigint_during_the_imports_is_one_line_and_130():
    env = {**os.environ, "NSMB_PROBLEMS_CACHE": "0"}
    interrupted = 0
    for delay in DELAYS:
        p = popen("problems", env=env)
        time.sleep(delay)
        p.send_signal(signal.SIGINT)
        stdout, stderr = p.communicate(timeout=120)
        if p.returncode == 0:  # finished before the signal: this delay tested nothing
            continue
        interrupted += 1
        assert "Traceback" not in stderr, (delay, stderr)
        assert p.returncode == 130, (delay, p.returncode, stderr)
        assert stderr.splitlines() == ["nsmb: interrupted by SIGINT"], (delay, stderr)
        assert stdout == "", (delay, stdout)
    assert interrupted >= 3, "the listing finished before most signals: nothing was tested"


def test_sigint_while_an_extension_initialises_is_one_line_and_130(tmp_path):
    """A signal raised inside a compiled extension's initialisation would become that
    extension's ``ImportError`` (numpy: "PyCapsule_Import could not import module"); it is
    deferred to the first Python call after it, so the command still ends with one line."""
    marker = tmp_path / "marker"
    env = {**os.environ, "NSMB_PROBLEMS_CACHE": "0"}
    r = subprocess.run([sys.executable, "-m", "tests.reliability.extension_signal",
                        str(marker), "problems"], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=120)
    assert marker.is_file(), "no extension initialised after the handlers were installed"
    assert "Traceback" not in r.stderr and "Fatal" not in r.stderr, (marker.read_text(), r.stderr)
    assert r.returncode == 130, (marker.read_text(), r.returncode, r.stderr)
    assert r.stderr.splitlines() == ["nsmb: interrupted by SIGINT"], r.stderr
    assert r.stdout == ""
