"""Shared plumbing of the teleoperation problems: ``--set key=value`` parsing and outputs."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from nsmb.overrides import parse_assignments


def parse_sets(sets: list[str] | None, defaults: dict[str, Any]) -> dict[str, Any]:
    """Apply ``key=value`` overrides to ``defaults`` (typed by the default's type, see
    :mod:`nsmb.overrides`).

    Raises
    ------
    ValueError
        Unknown key or malformed item, naming it.
    """
    return {**defaults, **parse_assignments(sets, defaults)}


def _jsonable(o: Any) -> Any:
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.floating | np.integer | np.bool_):
        return o.item()
    return o


def write_outputs(out: str | Path, figures: dict, summary: dict, dpi: int = 110) -> list[Path]:
    """Save ``figures`` (name → Figure) as PNG and ``summary`` as ``summary.json`` in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figures.items():
        p = out / f"{name}.png"
        fig.savefig(p, dpi=dpi)
        paths.append(p)
    p = out / "summary.json"
    p.write_text(json.dumps(_jsonable(summary), indent=2, sort_keys=True))
    paths.append(p)
    return paths


def problem_main(name: str, description: str, defaults: dict[str, Any], run: Any,
                 argv: list[str] | None = None) -> int:
    """The ``problems/<name>.py --out DIR --set key=value ...`` entry point of a study.

    ``run(params)`` returns an object with ``figures`` and ``summary``; both are written to
    ``--out`` (default ``out/<name>``) and the written paths printed.
    """
    import argparse

    ap = argparse.ArgumentParser(prog=name, description=description)
    ap.add_argument("--out", default=f"out/{name}")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = ap.parse_args(argv)
    res = run(parse_sets(a.set, defaults))
    for path in write_outputs(a.out, res.figures, res.summary):
        print(path)
    return 0
