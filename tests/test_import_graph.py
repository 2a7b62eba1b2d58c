"""Dependencies inside ``nsmb`` run one way (issue #18 item 5).

The import graph is read from the source (``ast``, every ``import`` statement, including the
ones inside functions), with one node per subpackage (``nsmb.control``, ``nsmb.studies``,
...) and one per top-level module (``nsmb.model``, ``nsmb.simulate``, ...). The engine, the
robot dynamics, the grasp algebra and the controllers sit below the studies: they are on no
import cycle, and they import no study.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import nsmb

ROOT = Path(nsmb.__file__).resolve().parent

#: Layers that must be on no import cycle.
LAYERS = ("nsmb.control", "nsmb.teleop", "nsmb.robots", "nsmb.spatial",
          "nsmb.grasp")
#: The studies: the thesis problems and the libraries of one study each.
STUDIES = ("nsmb.studies", "nsmb.teleop")
#: Packages below the studies: the controllers, the robot dynamics, the grasp algebra, the
#: spatial engine, and the replay (which draws what a run saved, ``visual.json`` and the saved
#: signals, and so needs no study to rebuild a model). They and the engine's top-level modules
#: import no study.
BELOW_STUDIES = ("nsmb.control", "nsmb.robots", "nsmb.grasp", "nsmb.spatial", "nsmb.viz")
#: Top-level modules that are not the engine: the command line.
FRONT_END = ("nsmb.cli", "nsmb.__main__")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _node(module: str) -> str | None:
    """The graph node of a module: its subpackage, or the top-level module itself."""
    parts = module.split(".")
    if parts[0] != "nsmb" or len(parts) == 1:
        return None
    if (ROOT / parts[1]).is_dir() or (ROOT / f"{parts[1]}.py").exists():
        return f"nsmb.{parts[1]}"
    return None  # a name imported from the package itself (``from nsmb import __version__``)


def _imports(source: str, package: str) -> set[str]:
    """Absolute names of every module or object ``source`` imports, anywhere in it (also inside
    functions); ``package`` resolves relative imports."""
    out = set()
    for n in ast.walk(ast.parse(source)):
        if isinstance(n, ast.Import):
            out.update(a.name for a in n.names)
        elif isinstance(n, ast.ImportFrom):
            base = n.module or ""
            if n.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (n.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            out.add(base)
            out.update(f"{base}.{a.name}" for a in n.names)
    return out


def import_graph() -> dict[str, set[str]]:
    """``{node: nodes it imports}`` over ``nsmb/**/*.py``."""
    graph: dict[str, set[str]] = {}
    for path in sorted(ROOT.rglob("*.py")):
        src = _node(_module_name(path))
        if src is None:
            continue
        deps = graph.setdefault(src, set())
        mod = _module_name(path)
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for name in _imports(path.read_text(encoding="utf-8"), package):
            dst = _node(name)
            if dst is not None and dst != src:
                deps.add(dst)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[set[str]]:
    """The strongly connected components with more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(comp)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _engine_modules(graph: dict[str, set[str]]) -> set[str]:
    return {v for v in graph if not (ROOT / v.split(".")[1]).is_dir() and v not in FRONT_END}


def test_the_reader_sees_local_and_relative_imports():
    """Imports inside functions (the lazy ones) and relative imports are edges too."""
    src = (
        "import numpy as np\n"
        "from . import base\n"
        "from ..robots.planar import planar_rr\n"
        "def f():\n"
        "    from nsmb.studies.teleop import contact\n"
        "    import nsmb.viz.scene\n"
    )
    got = {_node(n) for n in _imports(src, "nsmb.control")} - {None}
    assert got == {"nsmb.control", "nsmb.robots", "nsmb.studies", "nsmb.viz"}
    assert {"nsmb.control", "nsmb.robots", "nsmb.spatial", "nsmb.simulate"} <= set(import_graph())


def test_no_cycle_through_the_engine_the_dynamics_or_the_controllers():
    graph = import_graph()
    checked = set(LAYERS) | _engine_modules(graph)
    bad = [sorted(c) for c in cycles(graph) if c & checked]
    assert not bad, f"import cycles: {bad}"


def study_imports(graph: dict[str, set[str]]) -> dict[str, list[str]]:
    """The nodes below the studies (the engine's top-level modules and :data:`BELOW_STUDIES`)
    that import a study, with the studies they import."""
    lower = set(BELOW_STUDIES) | _engine_modules(graph)
    bad = {v: sorted(graph.get(v, set()) & set(STUDIES)) for v in sorted(lower)}
    return {v: s for v, s in bad.items() if s}


def test_engine_dynamics_controllers_and_replay_know_no_study():
    graph = import_graph()
    assert "nsmb.studies" in graph and "nsmb.viz" in graph
    assert study_imports(graph) == {}


@pytest.mark.parametrize("node", ["nsmb.stepping", "nsmb.control", "nsmb.robots", "nsmb.grasp",
                                  "nsmb.spatial", "nsmb.viz"])
def test_a_study_imported_below_the_studies_is_reported(node):
    """The rule fails on a violation: one added edge from ``node`` to a study package."""
    src = "def f():\n    from nsmb.studies.fixed_grasp.scene import build\n"
    graph = {k: set(v) for k, v in import_graph().items()}
    graph.setdefault(node, set()).update(
        d for n in _imports(src, node) if (d := _node(n)) is not None and d != node)
    assert study_imports(graph) == {node: ["nsmb.studies"]}
