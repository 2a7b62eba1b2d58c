"""The sweep table: one CSV row per run, written and read back losslessly.

Columns: ``index``, ``seed``, the grid parameters (``--grid`` order), ``status``, ``error``, the
summary fields (first-seen order) and ``wall_s``. Floats are written with ``repr`` (exact
round-trip); tracebacks of failed runs go to ``errors.txt`` beside the table, not into it.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

LEADING = ("index", "seed")
AFTER_GRID = ("status", "error")
TRAILING = ("wall_s",)
OMIT = ("traceback",)


def columns(rows: Sequence[dict[str, Any]], grid_keys: Sequence[str]) -> list[str]:
    """Column order of the table for ``rows``."""
    cols = [*LEADING, *grid_keys, *AFTER_GRID]
    for r in rows:
        for k in r:
            if k not in cols and k not in TRAILING and k not in OMIT:
                cols.append(k)
    return [*cols, *TRAILING]


def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "True" if v else "False"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_csv(path: str | Path, rows: Sequence[dict[str, Any]], grid_keys: Sequence[str]
              ) -> Path:
    """Write ``rows`` to ``path`` (and ``errors.txt`` with tracebacks, if any run failed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = columns(rows, grid_keys)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([_fmt(r.get(c)) for c in cols])
    tbs = [(r["index"], r["traceback"]) for r in rows if r.get("traceback")]
    err_path = path.with_name("errors.txt")
    if tbs:
        err_path.write_text("".join(f"--- run {i}\n{tb}\n" for i, tb in tbs))
    elif err_path.exists():
        err_path.unlink()
    return path


def _parse(text: str) -> Any:
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def read_csv(path: str | Path) -> list[dict[str, Any]]:
    """Read a table written by :func:`write_csv` (ints, floats, bools and strings restored)."""
    with open(path, newline="") as fh:
        return [{k: _parse(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def physics_view(rows: Sequence[dict[str, Any]], timing: Sequence[str]) -> list[dict[str, Any]]:
    """Rows without the wall-clock columns, NaN made comparable (for equality checks)."""
    out = []
    for r in rows:
        d = {}
        for k, v in r.items():
            if k in timing or k in OMIT:
                continue
            d[k] = "nan" if isinstance(v, float) and math.isnan(v) else v
        out.append(d)
    return out
