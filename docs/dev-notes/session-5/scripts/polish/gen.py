"""The s4 random spatial generator (spatial_robust.py), as a function; identical RNG stream."""
import numpy as np
import sys
sys.path.insert(0, '.')
from contact import ContactProblem


def problems(n, seed=0, which=(True, False)):
    rng = np.random.default_rng(seed)
    for full in (True, False):
        for idx in range(n):
            n_c, n_b = int(rng.integers(1, 11)), int(rng.integers(0, 3))
            m = n_b + 3 * n_c
            n_dof = m + int(rng.integers(0, 4)) if full else max(1, m - int(rng.integers(1, m)))
            W = rng.normal(size=(n_dof, m))
            G = W.T @ np.diag(rng.uniform(0.2, 5.0, n_dof)) @ W
            p = ContactProblem.spatial(0.5 * (G + G.T), W.T @ rng.normal(size=n_dof), rng.uniform(0, 1.5, n_c), n_b)
            if full in which:
                yield full, idx, p
