"""B12 figures with the current default beta: engine closure vs accel, 0.1 s.
Usage: python b12.py CHECKOUT"""
import sys
sys.path.insert(0, sys.argv[1])
sys.path.insert(0, sys.argv[1] + "/tests/fixed")
import numpy as np  # noqa: E402
from test_engine_closure import _pair  # noqa: E402

for h in (2e-4, 1e-4, 5e-5):
    a, b = _pair(h)
    print(h, a.meta["bilateral_beta"], f"{np.abs(a.chi_o - b.chi_o).max():.3e}", flush=True)
