"""Reading a saved run (the engine's Trajectory file contract) for the replay.

Layout (the engine's file contract, docs/outputs.md): ``DIR/trajectory.npz`` with ``t``
(n+1), ``q``, ``u`` (n+1 × ·), ``lambda_n``, ``lambda_t``, ``gap``, ``gamma_n``,
``gamma_t`` (n × n_contacts; spatial runs may carry two tangent columns per
contact in ``lambda_t``/``gamma_t``), ``residual``, ``iterations`` (n);
``DIR/events.json``; ``DIR/stats.json``; metadata (problem name and
parameters) as the JSON string ``metadata_json`` inside the npz (what
``nsmb.trajectory.Trajectory.save`` writes) or in ``DIR/meta.json``. Optional:
``contact_labels_json`` and ``gamma_n_pre`` (pre-step normal velocity, used to
tell impacts from persistent contact).
The replay only reads files, so it works on runs saved by any version of the
engine that keeps this contract.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]

_STEP_ARRAYS = ("lambda_n", "lambda_t", "gap", "gamma_n", "gamma_t")
_META_FILES = ("meta.json", "metadata.json")


@dataclass
class ReplayData:
    """Arrays and side files of one run (see module docstring for shapes)."""

    t: F64
    q: F64
    u: F64
    lambda_n: F64
    lambda_t: F64
    gap: F64
    gamma_n: F64
    gamma_t: F64
    residual: F64
    iterations: NDArray
    events: list = field(default_factory=list)
    stats: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    source: Path | None = None
    contact_labels: list = field(default_factory=list)
    gamma_n_pre: F64 | None = None

    @property
    def n_steps(self) -> int:
        return int(self.t.size - 1)

    @property
    def n_contacts(self) -> int:
        return int(self.lambda_n.shape[1])

    @property
    def problem(self) -> str | None:
        """Problem/scene name from the metadata (``problem``, ``scene`` or ``name``)."""
        for key in ("problem", "scene", "name"):
            if isinstance(self.meta.get(key), str):
                return self.meta[key]
        return None

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first array whose shape breaks the contract."""
        if self.t.ndim != 1 or self.t.size < 1:
            raise ValueError(f"trajectory array 't' must be 1-D and non-empty, got {self.t.shape}")
        n1 = self.t.size
        if np.any(np.diff(self.t) <= 0):
            raise ValueError("trajectory array 't' must be strictly increasing")
        for name in ("q", "u"):
            a = getattr(self, name)
            if a.ndim != 2 or a.shape[0] != n1:
                raise ValueError(f"trajectory array {name!r} must be ({n1}, n), got {a.shape}")
        nc = self.lambda_n.shape[1] if self.lambda_n.ndim == 2 else -1
        for name in _STEP_ARRAYS:
            a = getattr(self, name)
            if a.ndim != 2 or a.shape[0] != n1 - 1:
                raise ValueError(f"trajectory array {name!r} must be ({n1 - 1}, n_contacts), "
                                 f"got {a.shape}")
            width_ok = a.shape[1] == nc or (name in ("lambda_t", "gamma_t")
                                             and a.shape[1] == 2 * nc)
            if not width_ok:
                raise ValueError(f"trajectory array {name!r} has {a.shape[1]} columns for "
                                 f"{nc} contacts")
        if not np.all(np.isfinite(self.q)):
            raise ValueError("trajectory array 'q' contains non-finite values")


def _resolve(path: str | Path) -> tuple[Path, Path]:
    p = Path(path)
    if p.is_dir():
        npz = p / "trajectory.npz"
        if not npz.is_file():
            raise ValueError(f"path {str(p)!r} is a directory without trajectory.npz")
        return p, npz
    if p.is_file() and p.suffix == ".npz":
        return p.parent, p
    raise ValueError(f"path must be a run directory or a trajectory .npz file, got {str(p)!r}")


def _read_json(path: Path, default):
    if not path.is_file():
        return default
    with path.open() as f:
        return json.load(f)


def load_replay(path: str | Path) -> ReplayData:
    """Load a run directory (or its ``trajectory.npz``) into :class:`ReplayData`.

    Raises
    ------
    ValueError
        If the path is not a run, a file is corrupt or truncated, or an array's shape breaks
        the file contract.
    """
    run_dir, npz_path = _resolve(path)
    try:
        return _load(run_dir, npz_path)
    except (OSError, EOFError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
        raise ValueError(f"{str(npz_path)!r} is corrupt or truncated, not a readable "
                         f"trajectory file ({type(exc).__name__}: {exc})") from None
    except ValueError as exc:
        if "lacks arrays" in str(exc) or "trajectory array" in str(exc):
            raise
        raise ValueError(f"{str(npz_path)!r} is corrupt or truncated, not a readable "
                         f"trajectory file ({exc})") from None


def _load(run_dir: Path, npz_path: Path) -> ReplayData:
    with np.load(npz_path, allow_pickle=False) as z:
        missing = [k for k in ("t", "q", "u", *_STEP_ARRAYS) if k not in z.files]
        if missing:
            raise ValueError(f"trajectory file {str(npz_path)!r} lacks arrays {missing}")
        arrays = {k: np.asarray(z[k], dtype=np.float64) for k in ("t", "q", "u", *_STEP_ARRAYS)}
        n = arrays["t"].size - 1
        arrays["residual"] = (np.asarray(z["residual"], dtype=np.float64)
                              if "residual" in z.files else np.full(n, np.nan))
        arrays["iterations"] = (np.asarray(z["iterations"]) if "iterations" in z.files
                                else np.zeros(n, dtype=np.int64))
        meta = {}
        for key in ("metadata_json", "meta", "metadata"):
            if key in z.files:
                meta = json.loads(str(z[key]))
                break
        labels = (json.loads(str(z["contact_labels_json"]))
                  if "contact_labels_json" in z.files else [])
        gamma_n_pre = (np.asarray(z["gamma_n_pre"], dtype=np.float64)
                       if "gamma_n_pre" in z.files else None)
        npz_events = json.loads(str(z["events_json"])) if "events_json" in z.files else None
    for name in _META_FILES:
        meta = {**meta, **_read_json(run_dir / name, {})}
    default_events = npz_events if npz_events is not None else []
    events = _read_json(run_dir / "events.json", default_events)
    if isinstance(events, dict):  # {"events": [...]} is accepted too
        events = events.get("events", [])
    data = ReplayData(**arrays, events=list(events), stats=_read_json(run_dir / "stats.json", {}),
                      meta=meta, source=run_dir, contact_labels=list(labels),
                      gamma_n_pre=gamma_n_pre)
    data.validate()
    return data


def save_replay_fixture(path: str | Path, *, t, q, u, lambda_n, lambda_t, gap, gamma_n,
                        gamma_t, residual=None, iterations=None, events=(), stats=None,
                        meta=None) -> Path:
    """Write a run in the engine's file layout (used by tests and by ``--demo`` runs).

    Returns the run directory.
    """
    d = Path(path)
    d.mkdir(parents=True, exist_ok=True)
    n = np.asarray(t).size - 1
    np.savez(d / "trajectory.npz", t=t, q=q, u=u, lambda_n=lambda_n, lambda_t=lambda_t,
             gap=gap, gamma_n=gamma_n, gamma_t=gamma_t,
             residual=np.zeros(n) if residual is None else residual,
             iterations=np.ones(n, dtype=np.int64) if iterations is None else iterations)
    (d / "events.json").write_text(json.dumps(list(events)))
    (d / "stats.json").write_text(json.dumps(stats or {"steps": int(n)}))
    (d / "meta.json").write_text(json.dumps(meta or {}))
    return d
