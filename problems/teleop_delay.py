"""Thesis Sec. 4.4 (Figs. 4.8–4.11): IMPACT with parabolic and sinusoidal output disturbances.

    python problems/teleop_delay.py --out out/teleop-delay [--set Td=1.0 --set eps=0.25 ...]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from nsmb.scenes.teleop_delay import main  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(main())
