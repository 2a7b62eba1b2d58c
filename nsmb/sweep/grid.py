"""Parameter grids for ``nsmb sweep``: parsing ``--grid`` specs and the Cartesian product.

A spec is ``key=start:stop:num`` (``num`` points of ``numpy.linspace(start, stop, num)``) or
``key=v1,v2,...`` (an explicit list). Values are typed by the scene's default for ``key``
(float, int, bool, str), through the scene registry's own ``--set`` parser, so a grid point
is exactly what ``nsmb run NAME --set key=value`` would run.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

ValueParser = Callable[[str, str], Any]


def _plain_value(key: str, text: str) -> Any:
    """Fallback typing when no scene defaults are known: int, then float, else the string."""
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def parse_grid_spec(spec: str, parse_value: ValueParser | None = None) -> tuple[str, list[Any]]:
    """Parse one ``--grid`` item.

    Parameters
    ----------
    spec : str
        ``"key=start:stop:num"`` or ``"key=v1,v2,..."`` (a single value is a one-point axis).
    parse_value : callable, optional
        ``parse_value(key, text) -> value``; defaults to int/float/str guessing.

    Returns
    -------
    (str, list)
        The key and its values in order.

    Raises
    ------
    ValueError
        Malformed spec, ``num < 1``, non-numeric range ends, or an integer parameter whose
        range does not fall on integers.
    """
    parse_value = parse_value or _plain_value
    if "=" not in spec:
        raise ValueError(f"--grid expects key=start:stop:num or key=v1,v2, got {spec!r}")
    key, body = (s.strip() for s in spec.split("=", 1))
    if not key:
        raise ValueError(f"--grid {spec!r}: empty parameter name")
    if not body:
        raise ValueError(f"--grid {spec!r}: no values")
    if ":" in body:
        parts = body.split(":")
        if len(parts) != 3:
            raise ValueError(f"--grid {spec!r}: a range is start:stop:num")
        try:
            start, stop = float(parts[0]), float(parts[1])
            num = int(parts[2])
        except ValueError:
            raise ValueError(f"--grid {spec!r}: start and stop must be numbers and num an "
                             "integer") from None
        if num < 1:
            raise ValueError(f"--grid {spec!r}: num must be >= 1, got {num}")
        pts = np.linspace(start, stop, num)
        # round-trip through the text parser so ints/floats follow the scene's defaults
        texts = [repr(float(v)) for v in pts]
        values = []
        for t, v in zip(texts, pts, strict=True):
            x = parse_value(key, t) if not float(v).is_integer() else _int_or(parse_value, key,
                                                                              v, t)
            values.append(x)
        return key, values
    return key, [parse_value(key, t.strip()) for t in body.split(",") if t.strip() != ""]


def _int_or(parse_value: ValueParser, key: str, v: float, text: str) -> Any:
    """An integral range point: try the integer text first (for int parameters), then float."""
    try:
        return parse_value(key, str(int(v)))
    except ValueError:
        return parse_value(key, text)


def parse_grid(specs: Sequence[str], parse_value: ValueParser | None = None
               ) -> dict[str, list[Any]]:
    """Parse every ``--grid`` item; a key given twice raises ``ValueError``."""
    grid: dict[str, list[Any]] = {}
    for spec in specs:
        key, values = parse_grid_spec(spec, parse_value)
        if key in grid:
            raise ValueError(f"--grid: parameter {key!r} given twice")
        grid[key] = values
    return grid


def cartesian(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """All parameter sets of the grid, last key varying fastest (``itertools.product`` order)."""
    if not grid:
        return [{}]
    keys = list(grid)
    for k in keys:
        if len(grid[k]) == 0:
            raise ValueError(f"grid axis {k!r} has no values")
    return [dict(zip(keys, combo, strict=True))
            for combo in itertools.product(*(grid[k] for k in keys))]
