"""Shared command line of the ft-impedance problem scripts (``--out DIR --set key=value``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(scene: str, argv: list[str] | None = None) -> int:
    from nsmb.scenes.ft_impedance import run_scene

    ap = argparse.ArgumentParser(description=f"Run {scene} (thesis ch. 2) and write figures "
                                             "and the Table 2.1 metrics.")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a setting of FTImpedanceConfig (controller, uncertainty, seed, ...)")
    args = ap.parse_args(argv)
    settings = {}
    for item in args.set:
        if "=" not in item:
            ap.error(f"--set needs KEY=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        settings[k.strip()] = v.strip()
    try:
        m = run_scene(scene, args.out, settings)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print((Path(args.out) / "metrics.md").read_text())
    print(f"max |tau| {m['max_tau']:.4g} Nm; outputs in {args.out}")
    return 0
