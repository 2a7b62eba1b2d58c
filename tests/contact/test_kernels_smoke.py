"""First checks of the compiled kernels against known solutions (more in test_kernels.py)."""

import numpy as np

from contact.kernels import lemke_planar, natural_map_residual_planar, prox_planar

# Delassus matrix of the non-fixed grasp S1 at q(0), order N1, N2, T1, T2
G_GRASP = np.array(
    [
        [4.8338, -1.0, 0.955, -1.7321],
        [-1.0, 4.8338, 1.7321, -0.955],
        [0.955, 1.7321, 7.0632, 3.0],
        [-1.7321, -0.955, 3.0, 7.0632],
    ]
)


def _murty():
    """Murty's 2x2 LCP M=[[2,1],[1,2]], q=[-5,-6] -> z=(4/3, 7/3), as two frictionless contacts."""
    G = np.eye(4)
    G[:2, :2] = [[2.0, 1.0], [1.0, 2.0]]
    c = np.array([-5.0, -6.0, 0.0, 0.0])
    return G, c, np.zeros(2)


def test_murty_lemke_and_prox():
    G, c, mu = _murty()
    for kernel, arg in ((lemke_planar, 100), (prox_planar, None)):
        lam = np.zeros(4)
        xi = np.zeros(4)
        if arg is None:
            it, st = kernel(G, c, mu, 0, lam, xi, 1e-12, 1000)
        else:
            it, st = kernel(G, c, mu, 0, lam, xi, arg)
        assert st == 0
        np.testing.assert_allclose(lam, [4 / 3, 7 / 3, 0, 0], atol=1e-11)
        np.testing.assert_allclose(xi, G @ lam + c, atol=1e-14)


def test_grasp_lemke_prox_agree():
    c = np.array([-0.5, -0.4, 0.3, -0.2])
    mu = np.array([0.3, 0.3])
    xi = np.zeros(4)
    l1 = np.zeros(4)
    assert lemke_planar(G_GRASP, c, mu, 0, l1, xi, 100)[1] == 0
    assert natural_map_residual_planar(G_GRASP, c, mu, 0, l1, xi) < 1e-12
    l2 = np.zeros(4)
    it, st = prox_planar(G_GRASP, c, mu, 0, l2, xi, 1e-9, 10_000)
    assert st == 0 and it > 1
    assert natural_map_residual_planar(G_GRASP, c, mu, 0, l2, xi) <= 1e-9
    np.testing.assert_allclose(l1, l2, atol=1e-8)


def test_residual_zero_only_at_solution():
    G, c, mu = _murty()
    xi = np.zeros(4)
    lam = np.array([4 / 3, 7 / 3, 0.0, 0.0])
    assert natural_map_residual_planar(G, c, mu, 0, lam, xi) < 1e-14
    lam[0] += 1e-3
    assert natural_map_residual_planar(G, c, mu, 0, lam, xi) >= 1e-3 - 1e-15
    lam[0] = np.nan
    assert natural_map_residual_planar(G, c, mu, 0, lam, xi) == np.inf
