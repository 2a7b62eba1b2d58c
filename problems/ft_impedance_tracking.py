"""Study 2: tracking in contact with a sinusoidal force reference (thesis §2.7, Table 2.1).

    python problems/ft_impedance_tracking.py --out runs/tr-ft-u --set controller=finite-time \
        --set uncertainty=0.5
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _ft_impedance_cli import main  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(main("ft-impedance-tracking"))
