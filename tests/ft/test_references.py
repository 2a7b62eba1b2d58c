"""K4: the App. G jerk-limited profile, corrected ((t − t_i)³ for t³ − t_i³, v_5 = v̄ − j̄t_j̄²/2),
and the other references."""

import numpy as np
import pytest

from nsmb.references import JerkLimitedProfile, Study2Reference, cycloidal, half_circle, quintic

APPG = dict(p0=0.2, v_max=0.05, a_max=0.05, j_max=10.0)


@pytest.mark.parametrize("t0,D", [(0.0, 0.1), (1.5, 0.1), (1.5, -0.1), (0.3, 0.0503)])
def test_profile_continuity_bounds_and_end(t0, D):
    prof = JerkLimitedProfile(t0=t0, D=D, **APPG)
    ts = prof.switch_times
    assert prof.duration == pytest.approx(abs(D) / 0.05 + 0.05 / 0.05 + 0.05 / 10.0, rel=1e-12)
    # continuity of p, v, a at every switch (left and right limits)
    eps = 1e-9
    for ti in ts:
        left = np.array(prof.evaluate(ti - eps)[:3])
        right = np.array(prof.evaluate(ti + eps)[:3])
        # |jerk| <= 10: p, v, a may move by at most O(eps) across 2*eps
        assert np.all(np.abs(left - right) <= 1.01 * 2 * eps * np.array([0.05, 0.05, 10.0]) + 1e-14)
    p, v, a, j = prof.evaluate(np.linspace(t0 - 1, ts[-1] + 1, 200001))
    assert np.abs(v).max() <= 0.05 * (1 + 1e-12)
    assert np.abs(a).max() <= 0.05 * (1 + 1e-12)
    assert np.abs(j).max() <= 10.0
    # rest at both ends and the end point p0 + D
    p0, v0, a0, _ = prof.evaluate(t0)
    p7, v7, a7, _ = prof.evaluate(ts[-1])
    assert (p0, v0, a0) == (0.2, 0.0, 0.0)
    assert p7 == pytest.approx(0.2 + D, abs=1e-14)
    assert abs(v7) < 1e-14 and abs(a7) < 1e-12
    # the knot closed forms (G.2)-(G.4), corrected, agree with the integrated profile
    kp, kv = prof.knots()
    pe, ve, _, _ = prof.evaluate(ts)
    np.testing.assert_allclose(pe, kp, atol=1e-14)
    np.testing.assert_allclose(ve, kv, atol=1e-14)
    # derivative consistency: v = dp/dt, a = dv/dt
    tt = np.linspace(t0, ts[-1], 4001)[1:-1]
    d = 1e-6
    np.testing.assert_allclose((prof.evaluate(tt + d)[0] - prof.evaluate(tt - d)[0]) / (2 * d),
                               prof.evaluate(tt)[1], atol=1e-9)


def test_appg_values():
    prof = JerkLimitedProfile(t0=0.0, D=0.1, **APPG)
    t = prof.switch_times
    np.testing.assert_allclose(np.diff(t), [0.005, 0.995, 0.005, 0.995, 0.005, 0.995, 0.005],
                               atol=1e-13)
    _, kv = prof.knots()
    assert kv[1] == pytest.approx(1.25e-4, rel=1e-12)
    kp, _ = prof.knots()
    assert kp[3] - kp[0] == pytest.approx(0.025125, rel=1e-12)


def _printed_appg(t, t0, p0, v, a, j, D):
    """App. G as printed: cubic terms t^3 - t_i^3 and v5 = -1/2 j tj^2 (errata 1 and 3)."""
    tj, ta = a / j, v / a - a / j
    tv = D / v - v / a - a / j
    ts = np.cumsum([t0, tj, ta, tj, tv, tj, ta, tj])
    v1 = 0.5 * j * tj**2
    v2 = a * ta + v1
    p1 = p0 + j * tj**3 / 6
    p2 = p1 + v1 * ta + 0.5 * a * ta**2
    p3 = p2 + v2 * tj + 0.5 * a * tj**2 - j * tj**3 / 6
    p4 = p3 + v * tv
    p5 = p4 + v * tj - j * tj**3 / 6
    v5 = -0.5 * j * tj**2
    p6 = p5 + v5 * ta - 0.5 * a * ta**2
    v6 = v5 - a * ta
    if t <= ts[1]:
        return j / 6 * (t**3 - ts[0] ** 3) + p0
    if t <= ts[2]:
        return 0.5 * a * (t - ts[1]) ** 2 + v1 * (t - ts[1]) + p1
    if t <= ts[3]:
        return -j / 6 * (t**3 - ts[2] ** 3) + 0.5 * a * (t - ts[2]) ** 2 + v2 * (t - ts[2]) + p2
    if t <= ts[4]:
        return v * (t - ts[3]) + p3
    if t <= ts[5]:
        return -j / 6 * (t**3 - ts[4] ** 3) + v * (t - ts[4]) + p4
    if t <= ts[6]:
        return -0.5 * a * (t - ts[5]) ** 2 + v5 * (t - ts[5]) + p5
    return (j / 6 * (t**3 - ts[6] ** 3) - 0.5 * a * (t - ts[6]) ** 2 + v6 * (t - ts[6]) + p6)


def test_printed_formulas_fail():
    """Regression: the literal App. G formulas jump at the switches (t³ − t_i³ printed for
    (t − t_i)³)."""
    t0, D = 1.5, 0.1
    prof = JerkLimitedProfile(t0=t0, D=D, **APPG)
    ts = prof.switch_times
    jumps = [abs(_printed_appg(ti + 1e-12, t0, 0.2, 0.05, 0.05, 10.0, D)
                 - _printed_appg(ti, t0, 0.2, 0.05, 0.05, 10.0, D)) for ti in ts[1:7]]
    assert max(jumps) > 1e-3
    end = _printed_appg(ts[-1], t0, 0.2, 0.05, 0.05, 10.0, D)
    assert abs(end - (0.2 + D)) > 1e-3
    assert prof.evaluate(ts[-1])[0] == pytest.approx(0.2 + D, abs=1e-14)


def test_profile_rejects_infeasible():
    with pytest.raises(ValueError, match="v_max"):
        JerkLimitedProfile(t0=0, p0=0, D=1.0, v_max=0.1, a_max=2.0, j_max=1.0)
    with pytest.raises(ValueError, match="D"):
        JerkLimitedProfile(t0=0, p0=0, D=0.01, **{k: APPG[k] for k in ("v_max", "a_max", "j_max")})
    with pytest.raises(ValueError, match="j_max"):
        JerkLimitedProfile(t0=0, p0=0, D=0.1, v_max=0.05, a_max=0.05, j_max=-1)


def test_half_circle_two_passes():
    R, c = 0.0625, np.array([0.1, -0.2])
    vbar = np.pi / (6.127 - 1.005)
    fwd = JerkLimitedProfile(t0=0.0, p0=0.0, D=np.pi, v_max=vbar, a_max=vbar, j_max=200 * vbar)
    T = fwd.duration
    assert T == pytest.approx(6.127, abs=1e-9)
    back = JerkLimitedProfile(t0=T, p0=np.pi, D=-np.pi, v_max=vbar, a_max=vbar, j_max=200 * vbar)

    def at(t):
        prof = fwd if t <= T else back
        s, sd, sdd, _ = prof.evaluate(t)
        return half_circle(s, sd, sdd, c, R)

    r0, _, _ = at(0.0)
    np.testing.assert_allclose(r0, c, atol=1e-15)
    tt = np.linspace(0, 2 * T, 3001)
    rs = np.array([at(t)[0] for t in tt])
    np.testing.assert_allclose(np.linalg.norm(rs - (c + [0, R]), axis=1), R, rtol=1e-13)
    np.testing.assert_allclose(at(2 * T)[0], c, atol=1e-13)
    np.testing.assert_allclose(at(T)[0], c + [0, 2 * R], atol=1e-13)
    d = 1e-6
    for t in (0.7, 3.1, 8.0):
        np.testing.assert_allclose((at(t + d)[0] - at(t - d)[0]) / (2 * d), at(t)[1], atol=1e-8)
        np.testing.assert_allclose((at(t + d)[1] - at(t - d)[1]) / (2 * d), at(t)[2], atol=1e-6)


def test_quintic_cycloidal_and_study2():
    r, rd, rdd = quintic(np.array([0.0, 1.0]), 1.0, [0.17, 0.014], [0.2, 0.044])
    np.testing.assert_allclose(r, [[0.17, 0.014], [0.2, 0.044]], atol=1e-15)
    np.testing.assert_allclose(rd, 0, atol=1e-15)
    np.testing.assert_allclose(rdd, 0, atol=1e-15)
    x, xd, _ = cycloidal(np.array([0.0, 2.5]), 2.5, [0.0], [1.0])
    np.testing.assert_allclose(x[:, 0], [0, 1], atol=1e-15)
    np.testing.assert_allclose(xd, 0, atol=1e-15)
    ref = Study2Reference([0.17, 0.014], [-0.5, 0.5, 0.5, 0.5], 20.0)
    q, w, wd = ref.orientation(0.0)
    np.testing.assert_allclose(q, [-0.5, 0.5, 0.5, 0.5])
    np.testing.assert_allclose(w, 0, atol=0)
    for t in (0.5, 3.0, 12.0, 20.0):
        q, w, wd = ref.orientation(t)
        assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-10)
        d = 1e-5
        np.testing.assert_allclose((ref.omega(t + d)[0] - ref.omega(t - d)[0]) / (2 * d), wd,
                                   atol=1e-9)
        # q_d follows omega_d: 2 q_dot ⊗ q* = [0, omega_d]
        from nsmb.quaternion import quat_conj, quat_mul
        qdot = (ref.orientation(t - d)[0] - ref.orientation(t - 3 * d)[0]) / (2 * d)
        np.testing.assert_allclose(2 * quat_mul(qdot, quat_conj(ref.orientation(t - 2 * d)[0]))[1:],
                                   ref.omega(t - 2 * d)[0], atol=1e-7)
    # tangential: C^1 at t1 with the 0.075 m/s^2 acceleration jump (quintic then cosine)
    a = ref.tangential(1.0 - 1e-9)
    b = ref.tangential(1.0 + 1e-9)
    np.testing.assert_allclose(a[0], b[0], atol=1e-10)
    np.testing.assert_allclose(a[1], b[1], atol=1e-8)
    np.testing.assert_allclose(b[2] - a[2], 0.075, atol=1e-6)
    assert ref.force(np.pi / 2) == pytest.approx(-15.0)


def test_segment_helpers_reject_nonfinite_and_mismatched_input():
    with pytest.raises(ValueError, match="t must be finite"):
        quintic(np.array([0.0, np.nan]), 1.0, [0.0], [1.0])
    with pytest.raises(ValueError, match="r1 must have shape"):
        quintic(0.5, 1.0, [0.0, 0.0], [1.0])
    with pytest.raises(ValueError, match="x_ini must be finite"):
        cycloidal(0.5, 1.0, [np.inf], [1.0])
    with pytest.raises(ValueError, match="center_start must have shape"):
        half_circle(0.0, 0.0, 0.0, [0.0, 0.0, 0.0], 0.1)
    with pytest.raises(ValueError, match="sigma_dot must be finite"):
        half_circle(0.0, np.nan, 0.0, [0.0, 0.0], 0.1)
