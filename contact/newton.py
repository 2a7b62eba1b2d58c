"""Semismooth-Newton pieces for the natural map of the contact law (numba; spatial, and
the planar twins :func:`natural_map_jacobian_planar`, :func:`project_planar`).

The natural map (unit r-factors, ``ρ = 1``) of thesis (D.13), (D.15)–(D.18)
with bilateral rows is ``F(Λ) = 0`` with, for ``ξ = G Λ + c``,

* bilateral rows: ``F_B = ξ_B``;
* normals: ``F_N = Λ_N − max(0, Λ_N − ξ_N)``;
* tangent pairs: ``F_T = Λ_T − proj_D(Λ_T − ξ_T)``, ``D = {|Λ_T| ≤ μ Λ_N⁺}``;
* box rows (the ``_box`` variants, joint friction ``|Λ_F| ≤ b``, placed last):
  ``F_F = Λ_F − clip(Λ_F − ξ_F, ±b)``, Jacobian row ``G_F`` inside, ``e_F`` outside.

``max|F|`` (Euclidean per tangent pair) is exactly
:func:`contact.kernels.natural_map_residual_spatial`. :func:`natural_map_jacobian_spatial`
writes ``F`` and one element of its (B-)generalized Jacobian, piece by piece:

* an active normal (``Λ_N − ξ_N > 0``) has the row ``G_N``, an inactive one ``e_N``;
* a tangent pair inside the disk (sticking) has the rows ``G_T``;
* outside (sliding), with ``w = Λ_T − ξ_T``, ``ŵ = w/|w|``, ``R = μ Λ_N⁺``:
  ``dF_T = dΛ_T − μ ŵ dΛ_N − (R/|w|)(I − ŵŵᵀ)(dΛ_T − G_T dΛ)``.

This is the global nonsmooth Newton of the Alart–Curnier family (Alart & Curnier 1991;
Siconos's ``fc3d_nonsmooth_Newton_*`` solvers), used by :func:`contact.kernels.prox_spatial`
(and the planar pieces by :func:`contact.kernels.prox_planar`) only to finish problems on
which the Gauss–Seidel sweeps stall or converge slowly. Never imports ``nsmb``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "natural_map_jacobian_planar",
    "natural_map_jacobian_planar_box",
    "natural_map_jacobian_spatial",
    "natural_map_jacobian_spatial_box",
    "project_planar",
    "project_planar_box",
    "project_spatial",
    "project_spatial_box",
]


@njit(cache=True)
def _bilateral_and_normal_rows(G, c, n_bil, nc, lam, xi, F, J):
    """The rows both layouts share: write ``xi = G lam + c``, zero ``J``, and fill ``F`` and
    ``J`` for the bilateral rows (``G``) and the normals (``G_N`` if active, else ``e_N``);
    the tangent rows are left to :func:`natural_map_jacobian_spatial` /
    :func:`natural_map_jacobian_planar`."""
    m = G.shape[0]
    for i in range(m):
        s = c[i]
        for j in range(m):
            s += G[i, j] * lam[j]
        xi[i] = s
        for j in range(m):
            J[i, j] = 0.0
    for i in range(n_bil):
        F[i] = xi[i]
        for j in range(m):
            J[i, j] = G[i, j]
    for k in range(nc):
        i = n_bil + k
        if lam[i] - xi[i] > 0.0:
            F[i] = xi[i]
            for j in range(m):
                J[i, j] = G[i, j]
        else:
            F[i] = lam[i]
            J[i, i] = 1.0


@njit(cache=True)
def _box_rows(G, box, lam, xi, F, J):
    """The box rows (the last ``box.shape[0]``, ``|Λ_F| <= b``): ``F_F = Λ_F − clip(Λ_F − ξ_F,
    ±b)``, Jacobian row ``G_F`` inside the interval (stick), ``e_F`` outside (slip)."""
    m = G.shape[0]
    m0 = m - box.shape[0]
    for j in range(box.shape[0]):
        i = m0 + j
        b = box[j]
        w = lam[i] - xi[i]
        if abs(w) <= b:
            F[i] = xi[i]
            for col in range(m):
                J[i, col] = G[i, col]
        else:
            F[i] = lam[i] - (b if w > 0.0 else -b)
            J[i, i] = 1.0


@njit(cache=True)
def _project_box(lam, box):
    """Clip the box rows (the last ``box.shape[0]`` entries of ``lam``) to ``[-b, b]``."""
    m0 = lam.shape[0] - box.shape[0]
    for j in range(box.shape[0]):
        i = m0 + j
        if lam[i] > box[j]:
            lam[i] = box[j]
        elif lam[i] < -box[j]:
            lam[i] = -box[j]


@njit(cache=True)
def natural_map_jacobian_spatial_box(G, c, mu, n_bil, box, lam, xi, F, J):
    """Write ``xi = G lam + c``, the natural map ``F(lam)`` and a generalized Jacobian ``J``.

    Parameters
    ----------
    G : (m, m) float64 array
        Delassus matrix, layout ``[bilateral, normals (n_c), tangent pairs (2 n_c)]``.
    c : (m,) float64 array
        Free velocity term.
    mu : (n_c,) float64 array
        Friction coefficients.
    n_bil : int
        Number of bilateral rows (first).
    box : (n_box,) float64 array
        Bounds of the box rows (last); empty for none.
    lam : (m,) float64 array
        Impulse at which ``F`` and ``J`` are evaluated.
    xi, F : (m,) float64 arrays
        Output: ``G lam + c`` and ``F(lam)``.
    J : (m, m) float64 array
        Output: the Jacobian element described in the module docstring.
    """
    m = G.shape[0]
    nc = (m - n_bil - box.shape[0]) // 3
    _bilateral_and_normal_rows(G, c, n_bil, nc, lam, xi, F, J)
    for k in range(nc):
        i = n_bil + k
        t = n_bil + nc + 2 * k
        r = mu[k] * lam[i] if lam[i] > 0.0 else 0.0
        w1 = lam[t] - xi[t]
        w2 = lam[t + 1] - xi[t + 1]
        nw = np.sqrt(w1 * w1 + w2 * w2)
        if nw <= r:
            F[t] = xi[t]
            F[t + 1] = xi[t + 1]
            for j in range(m):
                J[t, j] = G[t, j]
                J[t + 1, j] = G[t + 1, j]
        else:
            h1 = w1 / nw
            h2 = w2 / nw
            F[t] = lam[t] - r * h1
            F[t + 1] = lam[t + 1] - r * h2
            g = r / nw
            p11 = 1.0 - h1 * h1
            p12 = -h1 * h2
            p22 = 1.0 - h2 * h2
            for j in range(m):
                a1 = -G[t, j]  # d w = d lam_T - G_T d lam
                a2 = -G[t + 1, j]
                if j == t:
                    a1 += 1.0
                elif j == t + 1:
                    a2 += 1.0
                J[t, j] = -g * (p11 * a1 + p12 * a2)
                J[t + 1, j] = -g * (p12 * a1 + p22 * a2)
            J[t, t] += 1.0
            J[t + 1, t + 1] += 1.0
            if lam[i] > 0.0:
                J[t, i] -= mu[k] * h1
                J[t + 1, i] -= mu[k] * h2
    _box_rows(G, box, lam, xi, F, J)


@njit(cache=True)
def project_spatial_box(lam, n_bil, mu, box):
    """Project ``lam`` in place on the admissible set: ``Λ_N ≥ 0``, ``|Λ_T| ≤ μ Λ_N``
    (radially), ``|Λ_F| ≤ b`` on the box rows; bilateral rows are free."""
    nc = mu.shape[0]
    for k in range(nc):
        i = n_bil + k
        if lam[i] < 0.0:
            lam[i] = 0.0
        t = n_bil + nc + 2 * k
        r = mu[k] * lam[i]
        nv = np.sqrt(lam[t] * lam[t] + lam[t + 1] * lam[t + 1])
        if nv > r:
            s = r / nv if nv > 0.0 else 0.0
            lam[t] *= s
            lam[t + 1] *= s
    _project_box(lam, box)


@njit(cache=True)
def natural_map_jacobian_planar_box(G, c, mu, n_bil, box, lam, xi, F, J):
    """Planar (dim = 2) twin of :func:`natural_map_jacobian_spatial`.

    Layout ``[bilateral, normals (n_c), tangents (n_c)]``; the tangent term is
    ``F_T = Λ_T − clip(Λ_T − ξ_T, ±μ Λ_N⁺)`` (max-norm: exactly
    :func:`contact.kernels.natural_map_residual_planar`). Jacobian rows: ``G`` for
    bilateral rows, active normals and sticking tangents (``|Λ_T − ξ_T| ≤ μ Λ_N⁺``);
    ``e_N`` for inactive normals; ``e_T − μ s e_N`` (``e_T`` if ``Λ_N ≤ 0``) for a sliding
    tangent, ``s = sign(Λ_T − ξ_T)``. The map is piecewise linear, so a Newton step from
    a point whose pieces are those of a solution lands on it.
    """
    m = G.shape[0]
    nc = (m - n_bil - box.shape[0]) // 2
    _bilateral_and_normal_rows(G, c, n_bil, nc, lam, xi, F, J)
    for k in range(nc):
        i = n_bil + k
        t = n_bil + nc + k
        r = mu[k] * lam[i] if lam[i] > 0.0 else 0.0
        w = lam[t] - xi[t]
        if abs(w) <= r:
            F[t] = xi[t]
            for j in range(m):
                J[t, j] = G[t, j]
        else:
            sg = 1.0 if w > 0.0 else -1.0
            F[t] = lam[t] - r * sg
            J[t, t] = 1.0
            if lam[i] > 0.0:
                J[t, i] -= mu[k] * sg
    _box_rows(G, box, lam, xi, F, J)


@njit(cache=True)
def project_planar_box(lam, n_bil, mu, box):
    """Project ``lam`` in place on ``Λ_N ≥ 0``, ``|Λ_T| ≤ μ Λ_N``, ``|Λ_F| ≤ b`` (planar
    layout)."""
    nc = mu.shape[0]
    for k in range(nc):
        i = n_bil + k
        if lam[i] < 0.0:
            lam[i] = 0.0
        t = n_bil + nc + k
        r = mu[k] * lam[i]
        if lam[t] > r:
            lam[t] = r
        elif lam[t] < -r:
            lam[t] = -r
    _project_box(lam, box)


_NO_BOX = np.zeros(0)


@njit(cache=True)
def natural_map_jacobian_spatial(G, c, mu, n_bil, lam, xi, F, J):
    """:func:`natural_map_jacobian_spatial_box` without box rows."""
    natural_map_jacobian_spatial_box(G, c, mu, n_bil, _NO_BOX, lam, xi, F, J)


@njit(cache=True)
def natural_map_jacobian_planar(G, c, mu, n_bil, lam, xi, F, J):
    """:func:`natural_map_jacobian_planar_box` without box rows."""
    natural_map_jacobian_planar_box(G, c, mu, n_bil, _NO_BOX, lam, xi, F, J)


@njit(cache=True)
def project_spatial(lam, n_bil, mu):
    """:func:`project_spatial_box` without box rows."""
    project_spatial_box(lam, n_bil, mu, _NO_BOX)


@njit(cache=True)
def project_planar(lam, n_bil, mu):
    """:func:`project_planar_box` without box rows."""
    project_planar_box(lam, n_bil, mu, _NO_BOX)
