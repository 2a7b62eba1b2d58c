"""No chattering, ZOH part: the FT law's sampled residual is tiny next to a discontinuous law's.

The tangential closed loop (2.55)-type, ``ë = u``, with the controller sampled every ``T_s``
(zero-order hold, exact integration of the double integrator between samples). FT:
``u = −b sig(ė)^α2 − k sig(e)^α1`` (k = 100, b = 20, α1 = 2/5: the Sec. 2.7 gains); the
discontinuous law with the same gains is the limit α → 0, ``u = −b sgn(ė) − k sgn(e)``.
"""

import numpy as np
import pytest

from nsmb.quaternion import sig


def _zoh(law, Ts, t_final=2.0, e0=0.03):
    e, de = e0, 0.0
    n = int(round(t_final / Ts))
    es, us = np.empty(n), np.empty(n)
    for k in range(n):
        u = law(e, de)
        es[k], us[k] = e, u
        e, de = e + Ts * de + 0.5 * Ts**2 * u, de + Ts * u
    tail = slice(int(0.75 * n), n)  # after settling: the residual limit cycle
    return np.abs(es[tail]).max(), np.abs(np.diff(us[tail])).max()


def ft_law(e, de, k=100.0, b=20.0, a1=0.4):
    return -b * sig(de, 2 * a1 / (1 + a1)) - k * sig(e, a1)


def sgn_law(e, de, k=100.0, b=20.0):
    return -b * np.sign(de) - k * np.sign(e)


@pytest.mark.parametrize("Ts", [5e-4, 2.5e-4])
def test_ft_residual_two_orders_below_sgn_law(Ts):
    ft_res, ft_ripple = _zoh(ft_law, Ts)
    sg_res, sg_ripple = _zoh(sgn_law, Ts)
    assert ft_res < 1e-2 * sg_res
    assert ft_ripple < 1e-2 * sg_ripple
    assert sg_ripple > 100.0  # the sgn law switches between ±(k + b) every few samples


def test_ft_residual_shrinks_with_sampling_time():
    r1, p1 = _zoh(ft_law, 5e-4)
    r2, p2 = _zoh(ft_law, 2.5e-4)
    assert 1e-10 < r1 < 1e-7  # spec [D]: about 7e-9 m at 0.5 ms
    assert r2 < 0.5 * r1 and p2 < p1
