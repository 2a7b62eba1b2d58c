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
