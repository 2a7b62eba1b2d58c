"""Validation scenes carry their closed-form answer; figures name coordinates with units."""

import numpy as np
import pytest

from nsmb.model import ChainBody, Disk, Model, RigidBody
from nsmb.plots import plot_coordinates
from nsmb.robots.planar import planar_rr
from nsmb.studies import run_scene


def test_coordinate_names_and_units_follow_the_bodies():
    arm = ChainBody("arm", planar_rr(1.0, 1.0, 1.0, 1.0, gravity=9.81), tip_radius=0.01)
    m = Model(bodies=(RigidBody("disk", 1.0, 0.1, Disk(0.1)), arm), gravity=(0.0, -9.81))
    assert m.coordinate_names == ["disk.x", "disk.y", "disk.phi", "arm.q1", "arm.q2"]
    assert m.coordinate_units == ["m", "m", "rad", "rad", "rad"]


# constant accelerations: the midpoint scheme is exact, so the run meets the closed form to
# round-off (measured <= 8e-13 m on ~1 m of travel); the ball's impacts fall on the step grid,
# an O(v h) timing error (measured 2.1e-4 m at h = 1e-4, v <= 4.4 m/s)
@pytest.mark.parametrize("name, sets, tol", [
    ("block-incline", {}, 1e-10),             # tan 20° <= 0.5: sticks
    ("block-incline", {"mu": 0.2}, 1e-10),    # slides
    ("disk-incline", {}, 1e-10),              # rolls
    ("disk-incline", {"mu": 0.1}, 1e-10),     # slides and spins
    ("bouncing-ball", {"h0": 0.5}, 4.4 * 1e-4),
])
def test_validation_runs_meet_their_analytic_answer(name, sets, tol):
    tr = run_scene(name, sets, t_final=1.0)
    names = tr.model.coordinate_names
    assert tr.analytic
    for coord, curve in tr.analytic.items():
        assert np.abs(tr.q[:, names.index(coord)] - curve).max() <= tol


def test_coordinate_figure_shows_names_units_and_the_analytic_curve():
    tr = run_scene("block-incline", {"mu": 0.2}, t_final=0.2)
    fig = plot_coordinates(tr)
    top, bottom = fig.axes
    labels = [line.get_label() for line in top.get_lines()]
    assert "block.x (m)" in labels and "block.phi (rad)" in labels
    assert "block.x analytic" in labels and "block.y analytic" in labels
    assert top.get_ylabel() == "coordinate q (m, rad)"
    assert bottom.get_ylabel() == "velocity u (m/s, rad/s)"
