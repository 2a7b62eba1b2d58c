"""Study 1 / App. B.1: approach, contact transition and a −10 N force set-point (thesis §2.7).

    python problems/ft_impedance_setpoint.py --out runs/sp-ft --set controller=finite-time
    python problems/ft_impedance_setpoint.py --out runs/sp-lin-u --set controller=linear \
        --set uncertainty=0.5 --set seed=0
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _ft_impedance_cli import main  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(main("ft-impedance-setpoint"))
