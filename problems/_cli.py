"""The one command line of the ``problems/`` scripts: ``--out DIR [--set KEY=VALUE ...]``.

``--set`` takes one or several assignments per flag and may repeat, as in ``nsmb run``
(``--set mu=0.3 step=0.1 --set h=4e-5``). A study whose keys take lists reads them
comma-separated (``--set k=1e4,1e5``). Importing this module puts the checkout on
``sys.path``, so a script runs from a clone without installing nsmb.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def parser(doc: str, out: str) -> argparse.ArgumentParser:
    """An argument parser with ``--out`` (default ``out``) and ``--set``.

    Parameters
    ----------
    doc : str
        The script's module docstring (its first line is the description, the rest the
        epilog shown by ``--help``).
    out : str
        The default output directory.
    """
    first, _, rest = doc.strip().partition("\n")
    ap = argparse.ArgumentParser(description=first, epilog=rest,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=out, help=f"output directory (default {out})")
    ap.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE",
                    help="parameter assignments, several per flag; repeatable")
    return ap


def assignments(items: list[str], known: Mapping[str, object] | None = None) -> dict[str, str]:
    """``{key: text}`` of ``--set`` items; ``SystemExit`` on an item without ``=`` or, when
    ``known`` is given, on a key outside it (the message lists the known keys)."""
    out: dict[str, str] = {}
    for item in items:
        key, eq, text = item.partition("=")
        if not eq:
            raise SystemExit(f"--set expects KEY=VALUE, got {item!r}")
        if known is not None and key.strip() not in known:
            raise SystemExit(f"unknown key {key.strip()!r}; known: {', '.join(known)}")
        out[key.strip()] = text.strip()
    return out


def number_lists(items: list[str], defaults: Mapping[str, str]) -> dict[str, tuple[float, ...]]:
    """Every key of ``defaults`` as a tuple of numbers: the ``--set`` text if given (``k=1,2``),
    else the default text."""
    sets = assignments(items, defaults)
    return {k: tuple(float(v) for v in sets.get(k, d).split(",")) for k, d in defaults.items()}
