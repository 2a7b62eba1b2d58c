"""Box resting on an n x n grid of point contacts (spatial, hyperstatic: G = W^T M^-1 W of rank <= 6)."""
import numpy as np


def box_grid(n, seed, h=1e-3, k=None):
    rng = np.random.default_rng(seed)
    mass = rng.uniform(0.5, 5.0)
    a, b, hz = rng.uniform(0.1, 0.5, 3)  # half extents
    I = mass / 3 * np.array([b * b + hz * hz, a * a + hz * hz, a * a + b * b])
    Minv = np.diag(np.r_[np.full(3, 1 / mass), 1 / I])
    # small tilt of the support plane
    th = rng.normal(scale=0.05, size=2)
    Rx = np.array([[1, 0, 0], [0, np.cos(th[0]), -np.sin(th[0])], [0, np.sin(th[0]), np.cos(th[0])]])
    Ry = np.array([[np.cos(th[1]), 0, np.sin(th[1])], [0, 1, 0], [-np.sin(th[1]), 0, np.cos(th[1])]])
    R = Rx @ Ry
    nrm, t1, t2 = R[:, 2], R[:, 0], R[:, 1]
    xs = np.linspace(-a, a, n); ys = np.linspace(-b, b, n)
    pts = np.array([[x, y, -hz] for x in xs for y in ys]) + rng.normal(scale=1e-3, size=(n * n, 3))
    nc = n * n
    W = np.zeros((6, 3 * nc))
    for i, r in enumerate(pts):
        for col, d in ((i, nrm), (nc + 2 * i, t1), (nc + 2 * i + 1, t2)):
            W[:3, col] = d
            W[3:, col] = np.cross(r, d)
    G = W.T @ Minv @ W
    if k is not None:  # implicit Kelvin-Voigt normals: 1/(h(kh/2 + d)) on the normal diagonal, per contact
        kk = k / nc
        d = 2 * np.sqrt(kk * mass / nc)
        G[np.arange(nc), np.arange(nc)] += 1 / (h * (kk * h / 2 + d))
    g = np.array([0, 0, -9.81])
    u0 = np.r_[rng.normal(scale=0.3, size=3) * [1, 1, 0.1] + [0, 0, -0.2], rng.normal(scale=0.5, size=3)]
    if rng.random() < 0.4:  # nearly at rest: sticking dominates
        u0 *= 1e-3
    ufree = u0 + h * Minv @ np.r_[mass * g, 0, 0, 0]
    c = W.T @ ufree
    mu = rng.uniform(0.1, 1.0, nc) if rng.random() < 0.5 else np.full(nc, rng.uniform(0.1, 1.0))
    return 0.5 * (G + G.T), c, mu
