"""Fixtures of the reliability tests."""

import pytest

from tests.reliability.helpers import nsmb


@pytest.fixture
def short_ball(tmp_path):
    """A finished 0.2 s bouncing-ball run directory (h = 1e-3)."""
    out = tmp_path / "run"
    r = nsmb("run", "bouncing-ball", "--out", str(out), "--h", "1e-3", "--t-final", "0.2")
    assert r.returncode == 0, r.stderr
    return out
