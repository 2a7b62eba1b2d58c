"""The robots-room arm pair and this room's DH arm agree (two independent implementations)."""

import numpy as np

from nsmb.studies.fixed_grasp.arm_adapters import robots_arm_pair

rng = np.random.default_rng(11)


def test_robots_pair_matches_dh_arm(arm_pair):
    for ra, da in zip(robots_arm_pair(), arm_pair, strict=True):
        for _ in range(10):
            q, u = rng.normal(size=6), rng.normal(size=6)
            a, b = ra.evaluate(q, u), da.evaluate(q, u)
            for key in ("chi", "R", "J", "Jdqd", "M", "b"):
                np.testing.assert_allclose(getattr(a, key), getattr(b, key), rtol=1e-9, atol=1e-12)
