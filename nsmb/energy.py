"""Kinetic and gravitational potential energy of a model along stored states."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nsmb.forces import flat_mass_matrix
from nsmb.model import ChainBody, Model, RigidBody


def mass_matrix_at(model: Model, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``M(q)`` as a dense array."""
    return flat_mass_matrix(model.flatten(), q)


def kinetic_energy(model: Model, q: NDArray[np.float64], u: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
    """``1/2 u^T M(q) u`` per row of ``q``, ``u`` (constant ``M`` is evaluated once)."""
    q = np.atleast_2d(q)
    u = np.atleast_2d(u)
    if all(isinstance(b, RigidBody) for b in model.bodies):
        M = mass_matrix_at(model, q[0])
        return 0.5 * np.einsum("ki,ij,kj->k", u, M, u)
    return np.array([0.5 * uk @ mass_matrix_at(model, qk) @ uk for qk, uk in zip(q, u,
                                                                                   strict=True)])


def potential_energy(model: Model, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Gravitational potential ``-sum m_i g·c_i`` (zero at the origin)."""
    q = np.atleast_2d(q)
    g = np.asarray(model.gravity)
    V = np.zeros(q.shape[0])
    off = 0
    for b in model.bodies:
        if isinstance(b, RigidBody):
            V -= b.mass * (q[:, off] * g[0] + q[:, off + 1] * g[1])
        elif isinstance(b, ChainBody):
            L = np.asarray(b.chain.lengths, float)
            com = np.asarray(b.chain.com, float)
            ms = np.asarray(b.chain.masses, float)
            base = np.asarray(b.chain.base, float)
            phi = np.cumsum(q[:, off:off + b.n_dof], axis=1)
            x = np.full(q.shape[0], base[0])
            y = np.full(q.shape[0], base[1])
            for i in range(b.n_dof):
                cx = x + com[i] * np.cos(phi[:, i])
                cy = y + com[i] * np.sin(phi[:, i])
                V -= ms[i] * (cx * g[0] + cy * g[1])
                x = x + L[i] * np.cos(phi[:, i])
                y = y + L[i] * np.sin(phi[:, i])
        off += b.n_dof
    return V


def total_energy(model: Model, q: NDArray[np.float64], u: NDArray[np.float64]
                 ) -> NDArray[np.float64]:
    """Kinetic plus gravitational potential energy."""
    return kinetic_energy(model, q, u) + potential_energy(model, q)
