"""Shared plumbing of the teleoperation problems: ``--set key=value`` parsing and outputs."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np


def _coerce(key: str, text: str, default: Any) -> Any:
    low = text.strip().lower()
    if low in ("none", "null", "auto"):
        return None
    if isinstance(default, bool):
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise ValueError(f"{key} must be a boolean, got {text!r}")
    if isinstance(default, int):
        try:
            return int(text)
        except ValueError:
            raise ValueError(f"{key} must be an integer, got {text!r}") from None
    if isinstance(default, float) or default is None:
        try:
            return float(text)
        except ValueError:
            if default is None:
                return text
            raise ValueError(f"{key} must be a number, got {text!r}") from None
    return text


def parse_sets(sets: list[str] | None, defaults: dict[str, Any]) -> dict[str, Any]:
    """Apply ``key=value`` overrides to ``defaults`` (typed by the default's type).

    Raises
    ------
    ValueError
        Unknown key or malformed item, naming it.
    """
    params = dict(defaults)
    for item in sets or []:
        if "=" not in item:
            raise ValueError(f"--set expects key=value, got {item!r}")
        key, text = item.split("=", 1)
        key = key.strip()
        if key not in defaults:
            raise ValueError(f"unknown parameter {key!r}; known: {', '.join(sorted(defaults))}")
        params[key] = _coerce(key, text, defaults[key])
    return params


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
