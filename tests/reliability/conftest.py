"""Fixtures of the reliability tests."""

import pytest

from tests.reliability.helpers import in_process


@pytest.fixture
def short_ball(tmp_path, capsys):
    """A finished 0.2 s bouncing-ball run directory (h = 1e-3), written by ``nsmb run`` in
    process."""
    out = tmp_path / "run"
    r = in_process(capsys, "run", "bouncing-ball", "--out", str(out), "--h", "1e-3",
                   "--t-final", "0.2")
    assert r.returncode == 0, r.stderr
    return out
