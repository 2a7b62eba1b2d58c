"""Compare two run directories bit for bit: every array of every ``.npz`` file they share.

Two checkouts that should compute the same thing (a refactoring of the engine, say) write
their runs into two directories, e.g. ``python -m nsmb run bouncing-ball --out A/bb`` from
each; this prints one line per (run, file) with the arrays compared and the first that
differs, and exits 1 if any array differs in dtype, shape or bits (NaNs compare equal when
they sit in the same places with the same bits), or a file is in one directory only. An
array holding a JSON document (a name ending in ``_json``, e.g. the trajectory's metadata) is
compared key by key, and the wall-clock measurements in it (:data:`TIMING_KEYS`) are listed
but do not count as a difference.

Usage::

    python benchmarks/compare_runs.py A_DIR B_DIR

Both directories are searched recursively; files are paired by their path relative to the
directory (``A_DIR/bb/trajectory.npz`` with ``B_DIR/bb/trajectory.npz``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

#: keys of a JSON array that measure wall time, not the computation
TIMING_KEYS = frozenset({"loop_wall_s", "us_per_step", "compile_s", "wall_s", "write_s"})


def _flat(d, prefix: str = "") -> dict:
    """``{dotted key: leaf value}`` of a JSON document (list items keyed by their index)."""
    if isinstance(d, list):
        d = {str(i): v for i, v in enumerate(d)}
    if not isinstance(d, dict):
        return {prefix.rstrip("."): d}
    out = {}
    for k, v in d.items():
        out.update(_flat(v, f"{prefix}{k}."))
    return out


def json_differences(a: np.ndarray, b: np.ndarray) -> list[str]:
    """The (flattened) keys whose values differ between two JSON documents."""
    fa, fb = _flat(json.loads(str(a))), _flat(json.loads(str(b)))
    return sorted(k for k in fa.keys() | fb.keys() if fa.get(k, None) != fb.get(k, None)
                  or (k in fa) != (k in fb))


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """True when ``a`` and ``b`` have the same dtype, shape and bytes."""
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if a.dtype.hasobject:
        return bool(np.array_equal(a, b))
    return np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes()


def compare_file(pa: Path, pb: Path) -> tuple[int, list[str], list[str]]:
    """``(arrays compared, names that differ, timing keys that differ)`` of two ``.npz``
    files."""
    bad, timing = [], []
    with np.load(pa, allow_pickle=False) as za, np.load(pb, allow_pickle=False) as zb:
        names = sorted(set(za.files) | set(zb.files))
        for n in names:
            if n not in za.files or n not in zb.files:
                bad.append(n)
            elif n.endswith("_json"):
                keys = json_differences(za[n], zb[n])
                timing += [k for k in keys if k.rpartition(".")[2] in TIMING_KEYS]
                bad += [f"{n}[{k}]" for k in keys if k.rpartition(".")[2] not in TIMING_KEYS]
            elif not same_bits(za[n], zb[n]):
                bad.append(n)
    return len(names), bad, timing


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    args = ap.parse_args(argv)
    for d in (args.a, args.b):
        if not d.is_dir():
            ap.error(f"not a directory: {d}")
    fa = {p.relative_to(args.a) for p in args.a.rglob("*.npz")}
    fb = {p.relative_to(args.b) for p in args.b.rglob("*.npz")}
    ok = True
    for rel in sorted(fa | fb):
        if rel not in fa or rel not in fb:
            print(f"{rel}: only in {args.a if rel in fa else args.b}")
            ok = False
            continue
        n, bad, timing = compare_file(args.a / rel, args.b / rel)
        note = f" (wall-clock fields differ: {', '.join(timing)})" if timing else ""
        print(f"{rel}: {n} arrays, "
              + ("identical" if not bad else f"differ: {', '.join(bad)}") + note)
        ok = ok and not bad
    if not fa | fb:
        print("no .npz files found")
        ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
