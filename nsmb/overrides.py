"""``--set key=value`` overrides, typed by the defaults they override.

One parser for ``nsmb run NAME --set ...`` (:func:`nsmb.studies.base.parse_overrides`) and the
study entry points ``problems/<name>.py --set ...`` (:func:`nsmb.teleop.problem.parse_sets`).
The default's type fixes how the text is read:

- ``bool``: ``1/true/yes/on`` or ``0/false/no/off`` (any case);
- ``int``, ``float``: the number;
- ``tuple``/``list``: a Python literal, ``(1, 2)`` (a scalar becomes a 1-tuple);
- ``None`` ("decided later", e.g. a thesis value that depends on the case): ``none``, ``null``
  or ``auto`` keep ``None``; a number becomes a float; anything else stays text;
- anything else (``str``): the text as given, so a string option may be called ``none``.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable, Mapping
from typing import Any

__all__ = ["parse_assignments", "parse_number_lists", "parse_value"]

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")
_NONE = ("none", "null", "auto")


def _bad(key: str, text: str, what: str) -> ValueError:
    return ValueError(f"{key} must be {what}, got {text!r} (--set {key}={text})")


def parse_value(key: str, text: str, default: Any) -> Any:
    """``text`` read as a value of the type of ``default`` (module docstring).

    Raises
    ------
    ValueError
        ``text`` does not read as that type; the message names ``key`` and ``text``.
    """
    if default is None:
        if text.strip().lower() in _NONE:
            return None
        try:
            return float(text)
        except ValueError:
            return text
    if isinstance(default, bool):
        low = text.strip().lower()
        if low in _TRUE:
            return True
        if low in _FALSE:
            return False
        raise _bad(key, text, "a boolean")
    if isinstance(default, int):
        try:
            return int(text)
        except ValueError:
            raise _bad(key, text, "an integer") from None
    if isinstance(default, float):
        try:
            return float(text)
        except ValueError:
            raise _bad(key, text, "a number") from None
    if isinstance(default, tuple | list):
        try:
            v = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            raise _bad(key, text, "a tuple like (1, 2)") from None
        return tuple(v) if isinstance(v, tuple | list) else (v,)
    return text


def parse_assignments(
    items: Iterable[str] | None, defaults: Mapping[str, Any], where: str = ""
) -> dict[str, Any]:
    """Parse ``["key=value", ...]`` against ``defaults``; returns only the given keys.

    Parameters
    ----------
    items : iterable of str or None
        The ``--set`` arguments.
    defaults : mapping
        Every valid key with its default (which types its value).
    where : str
        Appended to the unknown-key message, e.g. ``" for problem 'bouncing-ball'"``.

    Raises
    ------
    ValueError
        An item without ``=``, an unknown key (the valid ones are listed) or a value that
        does not read as its default's type.
    """
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--set expects key=value, got {item!r}")
        key, text = item.split("=", 1)
        key = key.strip()
        if key not in defaults:
            raise ValueError(
                f"unknown parameter {key!r}{where}; valid keys: {', '.join(sorted(defaults))}"
            )
        out[key] = parse_value(key, text, defaults[key])
    return out


def parse_number_lists(argv: list[str], defaults: Mapping[str, str],
                       out: str) -> tuple[str, dict[str, tuple[float, ...]]]:
    """Arguments ``[OUT] key=v1,v2 ...`` of a study script (``problems/*_contact_models.py``).

    ``defaults`` maps each known key to its default text; every value is read as a
    comma-separated list of numbers. Returns ``(OUT or out, {key: (v1, v2, ...)})``.

    Raises
    ------
    SystemExit
        an unknown key (the message lists the known ones).
    """
    path = argv[0] if argv and "=" not in argv[0] else out
    sets = dict(a.split("=", 1) for a in argv if "=" in a)
    unknown = set(sets) - set(defaults)
    if unknown:
        raise SystemExit(f"unknown keys {sorted(unknown)}; known: {', '.join(defaults)}")
    return path, {k: tuple(float(v) for v in sets.get(k, d).split(","))
                  for k, d in defaults.items()}
