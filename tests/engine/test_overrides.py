"""The one ``--set key=value`` parser behind ``nsmb run`` and the study scripts."""

import pytest

from nsmb.overrides import parse_assignments, parse_value
from nsmb.studies import get_scene, parse_overrides
from nsmb.studies.teleop import contact as teleop_contact
from nsmb.studies.teleop import robots as teleop_robots
from nsmb.teleop.problem import parse_sets

DEFAULTS = {"flag": True, "n": 3, "x": 0.5, "pair": (1.0, 2.0), "name": "compliant", "opt": None}


def test_values_are_typed_by_their_defaults():
    got = parse_assignments(
        ["flag=off", "n=7", "x=2e-3", "pair=(3, 4)", "name=none", " opt =auto"], DEFAULTS
    )
    assert got == {"flag": False, "n": 7, "x": 2e-3, "pair": (3, 4), "name": "none", "opt": None}
    assert type(got["n"]) is int and type(got["x"]) is float
    assert parse_value("pair", "5", (1.0,)) == (5,)
    assert parse_value("opt", "0.25", None) == 0.25
    assert parse_value("opt", "exact", None) == "exact"
    assert parse_value("flag", "YES", False) is True
    assert parse_assignments(None, DEFAULTS) == {}


@pytest.mark.parametrize(
    "item, match",
    [
        ("flag=maybe", r"flag must be a boolean, got 'maybe' \(--set flag=maybe\)"),
        ("n=2.5", "n must be an integer, got '2.5'"),
        ("x=abc", "x must be a number, got 'abc'"),
        ("pair=(1,", "pair must be a tuple like"),
        ("x", "--set expects key=value, got 'x'"),
        ("bogus=1", "unknown parameter 'bogus'; valid keys: flag, n, name, opt, pair, x"),
    ],
)
def test_bad_items_name_key_and_value(item, match):
    with pytest.raises(ValueError, match=match):
        parse_assignments([item], DEFAULTS)


def test_engine_scenes_and_studies_parse_alike():
    """``nsmb run`` (parse_overrides) and problems/*.py (parse_sets) read the same text the
    same way; a string option named like None ('none', 'auto') stays a string: it used to
    become None in the study scripts (``surface=none``, ``nominal=auto`` were rejected)."""
    for mod in (teleop_contact, teleop_robots):
        scene = get_scene(mod.NAME)
        items = [f"{k}={v}" for k, v in (("surface", "none"), ("nominal", "auto"), ("Td", "0.3"))
                 if k in mod.DEFAULTS]
        assert parse_sets(items, mod.DEFAULTS) == {**mod.DEFAULTS,
                                                   **parse_overrides(scene, items)}
        for item in items:
            k, v = item.split("=")
            assert parse_sets([item], mod.DEFAULTS)[k] == (0.3 if k == "Td" else v)
    with pytest.raises(ValueError, match="unknown parameter 'bogus' for problem 'bouncing-ball'"):
        parse_overrides(get_scene("bouncing-ball"), ["bogus=1"])
