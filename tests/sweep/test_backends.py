"""The same tiny grid on loky and on a local dask cluster (2 workers each) gives identical tables.

The grid includes a point the scene rejects (theta_deg = 95 raises ``ValueError`` in the
worker): it must come back as a row with ``status == "error"`` and the message, and the other
runs must still be there. ``held`` is checked against the analytic answer tan(theta) <= mu.
"""

import math

import pytest

from nsmb.sweep import TIMING_COLUMNS, physics_view, read_csv, run_sweep, write_csv

GRID = {"mu": [0.2, 0.6], "theta_deg": [10.0, 25.0, 95.0]}
KW = {"t_final": 0.2, "workers": 2, "root_seed": 7}


@pytest.fixture(scope="module")
def loky_rows():
    return run_sweep("block-incline", GRID, backend="loky", **KW).rows


def test_loky_table_physics_and_failures(loky_rows, tmp_path):
    rows = loky_rows
    assert [r["index"] for r in rows] == list(range(6))
    for r in rows:
        if r["theta_deg"] == 95.0:
            assert r["status"] == "error"
            assert "ValueError" in r["error"] and "theta_deg" in r["error"]
            continue
        assert r["status"] == "ok", r["error"]
        assert r["unconverged_steps"] == 0
        assert r["max_residual"] < 1e-8
        assert r["held"] == (math.tan(math.radians(r["theta_deg"])) <= r["mu"])
    # lossless CSV round trip (tracebacks go to errors.txt, not the table)
    write_csv(tmp_path / "t.csv", rows, list(GRID))
    back = read_csv(tmp_path / "t.csv")
    for r, b in zip(rows, back, strict=True):
        for k, v in r.items():
            if k != "traceback":
                assert b[k] == (None if v == "" else v), k
    assert "theta_deg" in (tmp_path / "errors.txt").read_text()


def test_same_table_in_process_and_on_dask(loky_rows):
    pytest.importorskip("distributed")
    serial = run_sweep("block-incline", GRID, backend="loky", **{**KW, "workers": 1}).rows
    dask = run_sweep("block-incline", GRID, backend="dask", **KW).rows
    ref = physics_view(loky_rows, TIMING_COLUMNS)
    assert physics_view(serial, TIMING_COLUMNS) == ref
    assert physics_view(dask, TIMING_COLUMNS) == ref


def test_bad_sweep_arguments():
    with pytest.raises(ValueError, match="backend"):
        run_sweep("block-incline", GRID, backend="ray")
    with pytest.raises(ValueError, match="workers"):
        run_sweep("block-incline", GRID, workers=0)
    with pytest.raises(ValueError, match="unknown parameter 'nope'"):
        run_sweep("block-incline", {"nope": [1.0]})
    with pytest.raises(ValueError, match="unknown problem"):
        run_sweep("no-such-scene", {"mu": [1.0]})
