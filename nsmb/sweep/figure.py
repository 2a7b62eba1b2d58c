"""The sweep map: a metric over the first two grid axes (Agg, PNG).

``held`` (bool) is drawn as held / lost; a numeric metric as a colour map. Further grid axes are
averaged over (the fraction held, the mean of a number). Failed runs are grey with an ``x``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


def _axis_values(rows: Sequence[dict[str, Any]], key: str) -> list[Any]:
    vals: list[Any] = []
    for r in rows:
        if r[key] not in vals:
            vals.append(r[key])
    return vals


def metric_grid(rows: Sequence[dict[str, Any]], keys: Sequence[str], metric: str
                ) -> tuple[list[Any], list[Any], np.ndarray, np.ndarray]:
    """``(xs, ys, value, failed)``: mean of ``metric`` per (x, y) cell over the other axes."""
    kx = keys[0]
    ky = keys[1] if len(keys) > 1 else None
    xs = _axis_values(rows, kx)
    ys = _axis_values(rows, ky) if ky else [None]
    acc = np.zeros((len(ys), len(xs)))
    cnt = np.zeros((len(ys), len(xs)))
    fail = np.zeros((len(ys), len(xs)), dtype=bool)
    for r in rows:
        i = ys.index(r[ky]) if ky else 0
        j = xs.index(r[kx])
        v = r.get(metric)
        if r.get("status") != "ok" or v is None:
            fail[i, j] = True
            continue
        acc[i, j] += float(v)
        cnt[i, j] += 1
    with np.errstate(invalid="ignore", divide="ignore"):
        val = np.where(cnt > 0, acc / np.maximum(cnt, 1), np.nan)
    return xs, ys, val, fail & (cnt == 0)


def default_metric(rows: Sequence[dict[str, Any]]) -> str:
    """``held`` when the scene reports it, else ``max_residual``."""
    return "held" if any("held" in r for r in rows) else "max_residual"


def sweep_map(rows: Sequence[dict[str, Any]], keys: Sequence[str], path: str | Path, *,
              metric: str | None = None, title: str = "") -> Path:
    """Write the map of ``metric`` over grid axes ``keys[0]`` (x) and ``keys[1]`` (y) to PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    if not keys:
        raise ValueError("sweep_map needs at least one grid axis")
    metric = metric or default_metric(rows)
    xs, ys, val, failed = metric_grid(rows, keys, metric)
    is_bool = any(isinstance(r.get(metric), bool) for r in rows)
    fig, ax = plt.subplots(figsize=(6.0, 4.5), constrained_layout=True)
    ext_x = np.arange(len(xs) + 1) - 0.5
    ext_y = np.arange(len(ys) + 1) - 0.5
    if is_bool:
        cmap = ListedColormap(["#d7301f", "#fdae61", "#1a9850"])
        m = ax.pcolormesh(ext_x, ext_y, np.ma.masked_invalid(val), cmap=cmap, vmin=0, vmax=1)
        cb = fig.colorbar(m, ax=ax, ticks=[0, 0.5, 1])
        cb.ax.set_yticklabels(["lost", "mixed", "held"])
    else:
        m = ax.pcolormesh(ext_x, ext_y, np.ma.masked_invalid(val), cmap="viridis")
        fig.colorbar(m, ax=ax, label=metric)
    for i, j in zip(*np.nonzero(failed), strict=True):
        ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, color="0.7"))
        ax.text(j, i, "x", ha="center", va="center", color="k")
    ax.set_xticks(range(len(xs)), [f"{x:g}" if isinstance(x, float) else str(x) for x in xs],
                  rotation=45 if len(xs) > 8 else 0)
    ax.set_xlabel(keys[0])
    if len(keys) > 1:
        ax.set_yticks(range(len(ys)), [f"{y:g}" if isinstance(y, float) else str(y)
                                       for y in ys])
        ax.set_ylabel(keys[1])
    else:
        ax.set_yticks([])
    ax.set_title(title or metric)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
