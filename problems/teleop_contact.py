"""Item 5 study: force wind-up of IMPACT in contact, and the freeze / saturation options.

Runs the ``teleop-contact`` scene (engine-simulated RR arm, delayed channel) for plain PERR,
IMPACT, IMPACT with estimator freeze and IMPACT with saturation, on a rigid and on a
Kelvin–Voigt wall, and writes ``windup_<surface>.png`` and ``summary.json``:

    python problems/teleop_contact.py --out out/teleop-contact [--t-final 30] [--set Td=0.25 ...]
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nsmb.scenes import teleop_contact as tc  # noqa: E402
from nsmb.teleop.plots import contact_figure  # noqa: E402
from nsmb.teleop.problem import parse_sets, write_outputs  # noqa: E402

VARIANTS = {
    "plain PERR": dict(mode="plain"),
    "IMPACT": {},
    "IMPACT + freeze (0.2 N)": dict(freeze_force=0.2),
    "IMPACT + |d̂| ≤ 0.01 m": dict(dhat_max=0.01),
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/teleop-contact")
    ap.add_argument("--t-final", type=float, default=30.0)
    ap.add_argument("--h", type=float, default=5e-4)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = ap.parse_args(argv)
    base = parse_sets(a.set, tc.DEFAULTS)
    figures, summary = {}, {}
    for surface in ("rigid", "compliant"):
        logs = {}
        for label, kw in VARIANTS.items():
            p = dict(base, surface=surface, **kw)
            tr = tc.run(p, h=a.h, t_final=a.t_final)
            logs[label] = {k[4:]: v for k, v in tr.signals.items()}
            summary[f"{surface} / {label}"] = tr.summary
        figures[f"windup_{surface}"] = contact_figure(
            logs, base["gap0"], f"{surface} wall, Td={base['Td']} s: force wind-up and its bounds")
    for path in write_outputs(a.out, figures, summary):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
