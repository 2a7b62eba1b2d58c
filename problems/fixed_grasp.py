"""Thesis §3.4.1 (figs. 3.6–3.7): two 6-DOF arms squeeze a sphere, move it onto a compliant
surface and press it with 5 N — the cascade impedance controller of §3.3 on a fixed grasp.

Usage::

    python problems/fixed_grasp.py [OUT_DIR] [key=value ...]

e.g. ``python problems/fixed_grasp.py runs/fixed-grasp h=2e-5`` or ``internal_force_sign=thesis``
(the literal sign of (3.61), which diverges). Writes the trajectory, ``visual.json`` (for
``nsmb replay OUT_DIR``), the two figures and ``summary.json`` with the settling figures.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script from a checkout: import this checkout's nsmb
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nsmb.scenes.fixed_grasp import DEFAULTS, run  # noqa: E402


def main(argv: list[str]) -> int:
    out = argv[0] if argv and "=" not in argv[0] else "runs/fixed-grasp"
    sets = dict(a.split("=", 1) for a in argv if "=" in a)
    summary = run(out, **sets)
    keys = [k for k in summary if k not in ("params", "lemma35")]
    print(json.dumps({k: summary[k] for k in keys}, indent=1))
    print(f"wrote {out}/ (defaults: {DEFAULTS})")
    return 0 if summary["status"] == "ok" else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
