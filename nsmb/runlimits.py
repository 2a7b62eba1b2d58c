"""Run sizes refused before a run starts: a step longer than the run, or a stored trajectory
larger than the memory bound.

The bound is ``NSMB_MAX_TRAJECTORY_BYTES`` from the environment when set, else half of the
machine's physical memory. ``nsmb run --record-every N`` (``simulate(..., record_every=N)``)
stores every N-th state and so shrinks the stored part of a long run; the scenes with a
``record_every`` parameter (``disk-pile``, ``fixed-grasp``) do the same with ``--set``.
"""

from __future__ import annotations

import math
import os

__all__ = ["check_memory", "check_step", "format_bytes", "memory_bound"]


def format_bytes(n: float) -> str:
    """``n`` bytes as ``"1.5 GiB"``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PiB"  # pragma: no cover


def memory_bound() -> int:
    """The largest stored trajectory a run may allocate (bytes), see the module docstring."""
    env = os.environ.get("NSMB_MAX_TRAJECTORY_BYTES")
    if env:
        try:
            v = int(float(env))
        except ValueError:
            raise ValueError(f"NSMB_MAX_TRAJECTORY_BYTES must be a number of bytes, got "
                             f"{env!r}") from None
        if v <= 0:
            raise ValueError(f"NSMB_MAX_TRAJECTORY_BYTES must be > 0, got {env!r}")
        return v
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    except (ValueError, OSError, AttributeError):  # pragma: no cover (non-POSIX)
        return 8 * 1024**3


def check_step(h: float, t_final: float) -> None:
    """Refuse a step longer than a positive duration (the run would be one oversized step).

    Raises
    ------
    ValueError
        ``h > t_final > 0``.
    """
    if math.isfinite(h) and math.isfinite(t_final) and 0.0 < t_final < h:
        raise ValueError(f"h = {h:g} s is longer than t_final = {t_final:g} s: the run would "
                         f"be one step of {h:g} s; give h <= t_final")


def check_memory(n_records: float, bytes_per_record: float, what: str = "trajectory", *,
                 per_step: tuple[float, float] = (0, 0), decimates: bool = True) -> None:
    """Refuse to allocate ``n_records × bytes_per_record`` (+ ``steps × bytes`` of
    ``per_step``, what a run stores of every step whatever it records) above
    :func:`memory_bound`.

    Raises
    ------
    ValueError
        The estimate (stated in the message) exceeds the bound; the message suggests
        ``--record-every`` when the caller ``decimates`` and the recorded part dominates.
    """
    steps, step_bytes = float(per_step[0]), float(per_step[1])
    stored = float(n_records) * float(bytes_per_record)
    need = stored + steps * step_bytes
    bound = memory_bound()
    if not need <= bound:
        detail = f"{n_records:.4g} records x {int(bytes_per_record)} B"
        if steps:
            detail += f" + {steps:.4g} steps x {int(step_bytes)} B"
        hint = "shorten t_final or increase h"
        if decimates and stored > steps * step_bytes:
            hint = ("shorten t_final, increase h, or store every N-th state (--record-every N; "
                    "--set record_every=N where the problem has that parameter)")
        raise ValueError(
            f"the stored {what} would need {format_bytes(need)} ({detail}), more than the "
            f"bound of {format_bytes(bound)} (NSMB_MAX_TRAJECTORY_BYTES); {hint}")
