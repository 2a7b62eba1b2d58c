"""A closed stdout (``nsmb problems | head -1``) ends the command quietly, not in a traceback."""

import subprocess
import sys

from tests.reliability.helpers import ROOT


def test_a_reader_that_leaves_early_gets_no_traceback():
    cmd = f"{sys.executable} -m nsmb problems | head -1"
    p = subprocess.run(["sh", "-c", cmd], capture_output=True, text=True, cwd=ROOT,
                       timeout=300)
    assert p.returncode == 0  # head's status
    assert len(p.stdout.splitlines()) == 1
    assert "Traceback" not in p.stderr and "BrokenPipe" not in p.stderr, p.stderr
