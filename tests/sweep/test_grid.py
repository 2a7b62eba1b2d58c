"""Grid parsing, Cartesian order and SeedSequence seeding (no processes started)."""

import numpy as np
import pytest

from nsmb.sweep.grid import cartesian, parse_grid, parse_grid_spec
from nsmb.sweep.runner import make_tasks


def test_range_and_list_specs():
    k, v = parse_grid_spec("mu=0.1:0.5:5")
    assert k == "mu"
    np.testing.assert_allclose(v, np.linspace(0.1, 0.5, 5))
    assert parse_grid_spec("theta_deg=10,20.5")[1] == [10, 20.5]
    assert parse_grid_spec("n=1:3:3")[1] == [1, 2, 3]
    assert all(isinstance(x, int) for x in parse_grid_spec("n=1:3:3")[1])


@pytest.mark.parametrize("bad", ["mu", "mu=", "mu=0:1", "mu=0:1:0", "mu=a:1:3", "=1,2"])
def test_bad_specs_raise_valueerror(bad):
    with pytest.raises(ValueError, match="grid"):
        parse_grid_spec(bad)


def test_duplicate_key_raises():
    with pytest.raises(ValueError, match="twice"):
        parse_grid(["mu=1,2", "mu=3"])


def test_cartesian_order_last_axis_fastest():
    pts = cartesian({"a": [1, 2], "b": [10, 20, 30]})
    assert len(pts) == 6
    assert pts[0] == {"a": 1, "b": 10} and pts[1] == {"a": 1, "b": 20}
    assert pts[3] == {"a": 2, "b": 10}


def test_seeds_are_spawned_from_seedsequence_and_reproducible():
    grid = {"mu": [0.1, 0.2, 0.3], "theta_deg": [5.0, 10.0]}
    t1 = make_tasks("block-incline", grid, root_seed=42)
    t2 = make_tasks("block-incline", grid, root_seed=42)
    ref = np.random.SeedSequence(42).spawn(6)
    for a, b, s in zip(t1, t2, ref, strict=True):
        assert a.seed() == b.seed()
        assert a.seed_sequence().spawn_key == s.spawn_key
        np.testing.assert_array_equal(a.seed_sequence().generate_state(4),
                                      s.generate_state(4))
    assert len({t.seed() for t in t1}) == 6  # distinct streams per run
    assert [t.seed() for t in make_tasks("block-incline", grid, root_seed=43)] != \
        [t.seed() for t in t1]
