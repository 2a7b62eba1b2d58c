"""The engine's own chain kernels (nsmb/forces.py) equal nsmb.robots.planar at random states.

The engine keeps allocation-free kernels of its own for ``M(q)`` and ``C(q,u)u + g(q)`` of
planar chains (the reason, measured, is in the :mod:`nsmb.forces` docstring); this test is
what holds the two implementations together: random chains of 1–4 links with random
geometry, masses, inertias, bases and joint friction, two chains plus a rigid body in one
model (so the block offsets are exercised), random (q, u) far from any special pose.
"""

import numpy as np
import pytest

from nsmb.energy import mass_matrix_at
from nsmb.forces import flat_smooth_forces
from nsmb.model import ChainBody, Disk, Model, RigidBody
from nsmb.robots.friction import JointFriction
from nsmb.robots.planar import PlanarChain


def _random_chain(rng, n, name):
    lengths = rng.uniform(0.1, 0.6, n)
    friction = JointFriction(
        viscous=rng.uniform(0.0, 0.3, n),
        coulomb=rng.uniform(0.0, 0.2, n),
        offset=rng.uniform(-0.05, 0.05, n),
        smoothing=float(rng.choice([0.0, 50.0])),
        offset_at_rest=bool(rng.integers(2)),
    )
    return PlanarChain(
        lengths=lengths,
        com=lengths * rng.uniform(0.0, 1.0, n),
        masses=rng.uniform(0.1, 3.0, n),
        inertias=rng.uniform(0.0, 0.05, n),
        base=rng.uniform(-1.0, 1.0, 2),
        friction=friction,
        name=name,
    )


@pytest.mark.parametrize("seed", range(6))
def test_engine_chain_M_and_h_equal_robots_kernels(seed):
    rng = np.random.default_rng(seed)
    n1, n2 = (int(k) for k in rng.integers(1, 5, size=2))
    c1, c2 = _random_chain(rng, n1, "c1"), _random_chain(rng, n2, "c2")
    disk = RigidBody("disk", 0.7, 0.004, Disk(0.1))
    model = Model(bodies=(ChainBody("a", c1), disk, ChainBody("b", c2)))
    fm = model.flatten()
    s1, s2 = slice(0, n1), slice(n1 + 3, n1 + 3 + n2)
    assert fm.n_u == n1 + n2 + 3
    for _ in range(25):
        q = rng.uniform(-np.pi, np.pi, fm.n_u)
        u = rng.normal(scale=3.0, size=fm.n_u)
        M = mass_matrix_at(model, q)
        h, _ = flat_smooth_forces(fm, q, u)
        for chain, s in ((c1, s1), (c2, s2)):
            Mr = chain.mass_matrix(q[s])
            scale = np.abs(Mr).max()
            np.testing.assert_allclose(M[s, s], Mr, rtol=0, atol=1e-12 * scale)
            hr = -chain.bias(q[s], u[s]) - chain.friction_torque(u[s])
            np.testing.assert_allclose(h[s], hr, rtol=0, atol=1e-11 * max(1.0, np.abs(hr).max()))
        # the rigid body is untouched by the chains: diag(m, m, I), gravity only
        np.testing.assert_allclose(M[n1 : n1 + 3, n1 : n1 + 3], np.diag([0.7, 0.7, 0.004]))
        np.testing.assert_allclose(h[n1 : n1 + 3], [0.0, -0.7 * 9.81, 0.0], atol=1e-14)
        # no coupling between bodies
        assert not M[s1, n1:].any() and not M[n1:, s1].any()
