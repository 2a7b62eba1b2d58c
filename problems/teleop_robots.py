"""Thesis Sec. 4.5 (Figs. 4.13–4.25): IMPACT on the identified robot axes, vs scattering.

    python problems/teleop_robots.py --out out/teleop-robots [--set part=experiment ...]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nsmb.scenes.teleop_robots import main  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(main())
