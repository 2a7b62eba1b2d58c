"""What each command imports: structural guards of the whole-process times (no wall times,
which flake on a shared machine; ``benchmarks/bench_process.py`` measures those)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.reliability.helpers import ROOT, nsmb

#: imported by none of `nsmb --help` / `nsmb problems` (warm listing)
HEAVY = ("numpy", "numba", "scipy", "matplotlib", "osqp", "clarabel", "contact.kernels",
         "nsmb.model", "nsmb.stepping")
#: needed by no planar engine run (other problems' dependencies)
FOREIGN = ("scipy.signal", "scipy.integrate", "matplotlib.pyplot", "osqp", "clarabel",
           "nsmb.teleop", "nsmb.spatial", "nsmb.studies.teleop", "nsmb.studies.ft_impedance",
           "nsmb.studies.fixed_grasp", "nsmb.studies.disk_pile")

_PROBE = """
import json, sys
from nsmb.cli import main
try:
    rc = main(sys.argv[1:])
except SystemExit as exc:  # --help
    rc = exc.code
mods = sorted(sys.modules)
print(json.dumps({"rc": rc, "modules": mods}))
"""


def _modules(*args: str) -> set[str]:
    """The modules loaded by the end of ``nsmb ARGS`` (run in a fresh interpreter)."""
    r = subprocess.run([sys.executable, "-c", _PROBE, *args], cwd=ROOT, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["rc"] in (0, None), r.stderr
    return set(out["modules"])


def _loaded(modules: set[str], names: tuple[str, ...]) -> list[str]:
    return [n for n in names if any(m == n or m.startswith(n + ".") for m in modules)]


@pytest.mark.parametrize("args", [["--help"], ["problems"]])
def test_help_and_problems_import_no_numerics(args):
    assert nsmb("problems").returncode == 0  # fills the listing cache of these sources
    mods = _modules(*args)
    assert _loaded(mods, HEAVY) == []
    scenes = sorted(m for m in mods if m.startswith("nsmb.studies."))
    assert scenes == [], scenes


def test_a_run_imports_only_its_problem(tmp_path):
    mods = _modules("run", "bouncing-ball", "--out", str(tmp_path / "b"), "--t-final", "0.01",
                    "--quiet")
    assert "nsmb.studies.validation.bouncing_ball" in mods and "nsmb.stepping" in mods
    assert _loaded(mods, FOREIGN) == []
    assert _loaded(mods, ("matplotlib",)) == []  # no figures asked for


def test_figures_are_drawn_without_pyplot(tmp_path):
    out = tmp_path / "g"
    mods = _modules("run", "nonfixed-grasp", "--out", str(out), "--t-final", "0.01", "--quiet")
    assert (out / "joints.png").is_file() and (out / "contact_impulses.png").is_file()
    assert "matplotlib.figure" in mods
    assert _loaded(mods, FOREIGN) == []


def test_cached_listing_equals_the_scenes():
    from nsmb.studies import SCENES, all_scenes, describe, problem_listing

    scenes = all_scenes()  # every registered module defines the scene of its name
    assert sorted(scenes) == sorted(SCENES)
    fresh = [describe(sc) for _, sc in sorted(scenes.items())]
    assert problem_listing(use_cache=False) == fresh
    assert problem_listing() == fresh  # the cached copy (written above or by a run)
