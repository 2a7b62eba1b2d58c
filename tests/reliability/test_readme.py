"""The README's ``nsmb`` commands parse as written and name real problems, keys and options."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from nsmb.cli import _given_options, _parser
from nsmb.studies import get_scene, parse_overrides
from nsmb.sweep.grid import parse_grid

README = Path(__file__).resolve().parents[2] / "README.md"


def _commands() -> list[str]:
    text = README.read_text()
    cmds = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            for part in line.split("#", 1)[0].split("&&"):
                part = part.strip()
                if part.startswith("nsmb "):
                    cmds.append(part)
    return cmds


def test_the_readme_has_nsmb_examples():
    kinds = {shlex.split(c)[1] for c in _commands()}
    assert {"run", "replay", "sweep"} <= kinds


@pytest.mark.parametrize("cmd", _commands())
def test_readme_command_is_valid(cmd):
    args = _parser().parse_args(shlex.split(cmd)[1:])
    if args.command == "run":
        scene = get_scene(args.problem)
        parse_overrides(scene, args.set)
        scene.check_options(_given_options(args))
    elif args.command == "sweep":
        scene = get_scene(args.problem)
        parse_grid(args.grid, lambda k, v: parse_overrides(scene, [f"{k}={v}"])[k])


def test_the_compliant_contact_example_of_the_readme():
    """``--set contact=kelvin-voigt-coulomb k=1e6 b=630`` (one flag, three assignments)."""
    args = _parser().parse_args(["run", "nonfixed-grasp", "--out", "x", "--set",
                                 "contact=kelvin-voigt-coulomb", "k=1e6", "b=630"])
    got = parse_overrides(get_scene("nonfixed-grasp"), args.set)
    assert got == {"contact": "kelvin-voigt-coulomb", "k": 1e6, "b": 630.0}
