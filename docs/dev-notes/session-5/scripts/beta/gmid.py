"""Per-step weld errors at the midpoints q_M (signed, 6 per weld) and at q_E, from a
SpatialResult: recomputed with the engine's own kinematics kernels."""
import numpy as np
from nsmb.spatial import step as _step
from nsmb.spatial.kinematics import advance, chain_fk, frames_at, weld_rows


def weld_errors(model, r, h):
    fl = model.flatten()
    w = _step.make_work(fl)
    n = r.q.shape[0] - 1
    nb = w.gB.shape[0]
    gM = np.zeros((n, nb))
    gE = np.zeros((n, nb))
    for k in range(n):
        advance(fl, r.q[k], r.u[k], 0.5 * h, w.qM)
        chain_fk(fl, w.qM, w.Tbuf, w.qbuf)
        frames_at(fl, w.qM, w.Tbuf, w.FP, w.FR, w.FJ, False)
        weld_rows(fl, w.FP, w.FR, w.FJ, w.gB, w.WB, False)
        gM[k] = w.gB
        chain_fk(fl, r.q[k + 1], w.Tbuf, w.qbuf)
        frames_at(fl, r.q[k + 1], w.Tbuf, w.FP, w.FR, w.FJ, False)
        weld_rows(fl, w.FP, w.FR, w.FJ, w.gB, w.WB, False)
        gE[k] = w.gB
    return gM, gE


def flip_stats(g, a=0, b=None):
    """Fraction of steps whose largest weld-error component changes sign, and the
    alternating / mean parts: g_k = mean + (-1)^k alt."""
    g = g[a:b]
    i = np.argmax(np.abs(g).max(axis=0))  # dominant component
    x = g[:, i]
    s = np.sign(x)
    flips = np.count_nonzero(s[1:] * s[:-1] < 0) / max(len(x) - 1, 1)
    alt = 0.5 * (x[1:] - x[:-1]) * (-1.0) ** np.arange(len(x) - 1)
    mean = 0.5 * (x[1:] + x[:-1])
    return dict(comp=int(i), flip_frac=float(flips), max_abs=float(np.abs(g).max()),
                alt_rms=float(np.sqrt(np.mean(alt ** 2))), mean_rms=float(np.sqrt(np.mean(mean ** 2))))
