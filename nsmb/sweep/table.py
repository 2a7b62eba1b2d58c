"""The sweep table: one CSV row per run, written and read back losslessly.

Columns: ``index``, ``seed``, the grid parameters (``--grid`` order), ``status``, ``error``, the
summary fields (first-seen order) and ``wall_s``. Floats are written with ``repr`` (exact
round-trip); tracebacks of failed runs go to ``errors.txt`` beside the table, not into it. Both
files are written atomically (:mod:`nsmb.outdir`).

While a sweep runs, every finished row is appended to a row log (:class:`RowLog`, JSON lines,
``sweep_rows.jsonl``) whose first line identifies the sweep; a rerun of the same sweep reads
the finished rows back (:meth:`RowLog.resume`) and runs only the others.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from nsmb.outdir import strict_json, write_text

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
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(cols)
    for r in rows:
        w.writerow([_fmt(r.get(c)) for c in cols])
    write_text(path, buf.getvalue())
    tbs = [(r["index"], r["traceback"]) for r in rows if r.get("traceback")]
    err_path = path.with_name("errors.txt")
    if tbs:
        write_text(err_path, "".join(f"--- run {i}\n{tb}\n" for i, tb in tbs))
    elif err_path.exists():
        err_path.unlink()
    return path


class RowLog:
    """Append-only JSON-lines log of finished sweep rows (module docstring).

    Line 1 is ``{"sweep": identity}``; every further line one row. Each row is flushed and
    synced to disk when written, so a killed sweep loses at most the row being written (a
    torn last line is skipped when read).
    """

    def __init__(self, path: str | Path, identity: Mapping[str, Any]) -> None:
        self.path = Path(path)
        self.identity = strict_json(dict(identity))

    def resume(self) -> dict[int, dict[str, Any]]:
        """The ``"ok"`` rows of an earlier log of the same sweep (by grid index), and start
        the log afresh (header and those rows) when it was of another sweep or unreadable."""
        kept: dict[int, dict[str, Any]] = {}
        try:
            lines = self.path.read_text(encoding="utf-8").splitlines()
        except OSError:
            lines = []
        if lines and _loads(lines[0]) == {"sweep": self.identity}:
            for line in lines[1:]:
                row = _loads(line)
                if isinstance(row, dict) and row.get("status") == "ok" \
                        and isinstance(row.get("index"), int):
                    kept[row["index"]] = row
        body = [json.dumps({"sweep": self.identity}, allow_nan=False)]
        body += [json.dumps(strict_json(r), allow_nan=False) for _, r in sorted(kept.items())]
        write_text(self.path, "\n".join(body) + "\n")
        return kept

    def append(self, row: Mapping[str, Any]) -> None:
        """Append one finished row (strict JSON; the traceback is left to ``errors.txt``)."""
        line = json.dumps(strict_json({k: v for k, v in row.items() if k not in OMIT}),
                          allow_nan=False)
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(line + "\n")
            fh.flush()
            os.fsync(fh.fileno())


def _loads(line: str) -> Any:
    try:
        return json.loads(line)
    except ValueError:
        return None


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
