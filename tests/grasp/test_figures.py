"""Figure writers: PNG files appear, the bounce window brackets the open/close switches."""

import numpy as np

from nsmb.studies.nonfixed_grasp.control import grasp_reference
from nsmb.studies.nonfixed_grasp.figures import bounce_window, save_grasp_figures
from nsmb.studies.nonfixed_grasp.params import s2_params


def _synthetic(n=400, h=1e-3):
    t = np.arange(n + 1) * h
    q = np.zeros((n + 1, 7))
    LN = np.zeros((n, 2))
    LN[100:110] = 1e-3      # first closing at step 100, opens at 110
    LN[150:] = 2e-3         # closes for good at 150
    LT = 0.1 * LN
    return {"t": t, "q": q, "lambda_n": LN, "lambda_t": LT,
            "gamma_n": np.zeros((n, 2)), "gamma_t": np.zeros((n, 2))}


def test_bounce_window():
    tr = _synthetic()
    tm = 0.5 * (tr["t"][:-1] + tr["t"][1:])
    lo, hi = bounce_window(tr, margin=0.0)
    assert lo == tm[99] and hi == tm[110]
    tr["lambda_n"][:] = 0.0
    assert bounce_window(tr) is None


def test_save_grasp_figures_writes_pngs(tmp_path):
    p = s2_params()
    paths = save_grasp_figures(_synthetic(), grasp_reference(p).sample, p.mu, tmp_path, zoom=True)
    names = sorted(x.name for x in paths)
    assert names == ["contact_impulses.png", "contact_velocities.png",
                     "contact_velocities_zoom.png", "joints.png", "object.png"]
    for x in paths:
        assert x.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and x.stat().st_size > 5000
