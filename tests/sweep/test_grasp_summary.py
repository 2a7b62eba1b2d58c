"""Grasp-robustness summary of ``nonfixed-grasp`` runs through the sweep (in-process).

A small step with high friction keeps the grasp; a large step with little friction loses it
(the disk rotates out and a contact opens). Both runs must be solved at every step.
"""

from nsmb.sweep import run_sweep


def test_grasp_held_and_lost_rows():
    grid = {"mu": [0.05, 0.5], "step": [0.05, 0.25]}
    rows = run_sweep("nonfixed-grasp", grid, workers=1).rows
    by = {(r["mu"], r["step"]): r for r in rows}
    for r in rows:
        assert r["status"] == "ok", r["error"]
        assert r["unconverged_steps"] == 0 and r["max_residual"] <= 1e-9
        assert r["slip_m"] >= 0.0 and r["max_internal_force_N"] > 0.0
    held, lost = by[(0.5, 0.05)], by[(0.05, 0.25)]
    assert held["held"] and held["maintained"]
    assert held["slip_m"] < 1e-3 and abs(held["disk_drop_m"]) < 0.01
    assert not lost["held"] and not lost["maintained"]
    assert lost["slip_m"] > 0.05 and abs(lost["disk_rotation_rad"]) > 0.5
