"""Stepping in batches (for interrupts and the progress bar) does not change a single bit."""

from __future__ import annotations

import numpy as np
import pytest

from nsmb import interrupt


class _Fixed(interrupt.Batches):
    """Batches of a fixed size (the real ones follow the wall clock)."""

    size_ = 1

    def __init__(self, total, **kw):
        super().__init__(total, **kw)
        self.size = min(self.size_, max(total, 1))

    def measured(self, steps):
        pass


def _with_batches(monkeypatch, size, fn):
    _Fixed.size_ = size
    monkeypatch.setattr(interrupt, "Batches", _Fixed)
    return fn()


@pytest.mark.parametrize("projection", [False, True])
def test_planar_run_is_bit_identical_for_any_batch_size(monkeypatch, projection):
    from nsmb.studies import run_scene

    def run():
        tr = run_scene("block-incline", {"theta_deg": 30.0}, h=1e-3, t_final=0.3,
                       projection=projection)
        return tr.q.copy(), tr.u.copy(), tr.lambda_n.copy(), tr.residual.copy()

    ref = _with_batches(monkeypatch, 10**9, run)
    for size in (1, 7):
        got = _with_batches(monkeypatch, size, run)
        for a, b in zip(ref, got, strict=True):
            assert np.array_equal(a, b)


def test_spatial_run_is_bit_identical_for_any_batch_size(monkeypatch):
    from nsmb.spatial.simulate import simulate
    from tests.fixed.test_spatial_step import _welded_pendulum

    m, s0, _ = _welded_pendulum()

    def run():
        r = simulate(m, s0, h=1e-3, t_final=0.2)
        return r.q.copy(), r.u.copy(), r.lambda_b.copy(), r.residual.copy()

    ref = _with_batches(monkeypatch, 10**9, run)
    got = _with_batches(monkeypatch, 3, run)
    for a, b in zip(ref, got, strict=True):
        assert np.array_equal(a, b)
