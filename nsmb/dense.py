"""Small dense kernels of the Moreau steps (numba, in place, no allocation).

Cholesky factor and solve of the small SPD systems (the mass matrix ``M(q_M)``, a weld Delassus
block) and the Delassus assembly ``G = Wᵀ M⁻¹ W`` of the step problem (thesis (3.39)–(3.41),
in Moreau's midpoint form), shared by the planar step (:mod:`nsmb.stepping`), the spatial
step (:mod:`nsmb.spatial.step`) and the spatial projection (:mod:`nsmb.spatial.projection`).

A mass matrix that is block diagonal (the spatial model's: one block per chain and per free
body) is factorised and solved block by block over the column ranges ``blk[b] = [start,
stop)``; a row that is zero on a block skips it (``mask`` bit ``b`` clear). Skipped terms are
exact zeros, so the blocked kernels give the bits of the dense ones.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def cholesky_range(A, L, j0, j1):
    """Lower Cholesky factor of the diagonal block ``A[j0:j1, j0:j1]`` into ``L`` (same
    rows/columns; entries of ``L`` left of ``j0`` in these rows are zeroed); False if not
    positive definite."""
    for j in range(j0, j1):
        s = A[j, j]
        for k in range(j0, j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, j1):
            t = A[i, j]
            for k in range(j0, j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
        for i in range(j0, j):
            L[i, j] = 0.0
        for k in range(j0):
            L[j, k] = 0.0
    return True


@njit(cache=True)
def cholesky(A, L, n):
    """Lower Cholesky factor of ``A[:n, :n]`` into ``L``; False if not positive definite."""
    return cholesky_range(A, L, 0, n)


@njit(cache=True)
def cholesky_solve_range(L, x, j0, j1):
    """``x[j0:j1] ← A⁻¹ x[j0:j1]`` for the diagonal block ``A = L Lᵀ`` on ``[j0, j1)``."""
    for i in range(j0, j1):
        v = x[i]
        for k in range(j0, i):
            v -= L[i, k] * x[k]
        x[i] = v / L[i, i]
    for i in range(j1 - 1, j0 - 1, -1):
        v = x[i]
        for k in range(i + 1, j1):
            v -= L[k, i] * x[k]
        x[i] = v / L[i, i]


@njit(cache=True)
def cholesky_solve(L, x, n):
    """``x ← A⁻¹ x`` with ``A = L Lᵀ`` (in place)."""
    cholesky_solve_range(L, x, 0, n)


@njit(cache=True)
def block_mask(row, blk):
    """Bit ``b`` set where ``row`` has a nonzero entry in column block ``blk[b]``."""
    mask = 0
    for b in range(blk.shape[0]):
        for j in range(blk[b, 0], blk[b, 1]):
            if row[j] != 0.0:
                mask |= 1 << b
                break
    return mask


@njit(cache=True)
def _dot(a, b, j0, j1, v):
    for j in range(j0, j1):
        v += a[j] * b[j]
    return v


@njit(cache=True)
def delassus(Wa, Y, Gbuf, m, nu, symmetric):
    """``G = Wᵀ M⁻¹ W`` (``m × m`` in ``Gbuf``) from the rows ``Wa`` (``Wᵀ``) and ``Y``
    (``M⁻¹ W``, as rows); ``symmetric`` False computes both triangles (a non-symmetric
    iteration matrix ``M̂``)."""
    G = Gbuf[: m * m].reshape(m, m)
    for r in range(m):
        for s in range(r, m):
            v = _dot(Wa[r], Y[s], 0, nu, 0.0)
            G[r, s] = v
            if s != r:
                G[s, r] = v if symmetric else _dot(Wa[s], Y[r], 0, nu, 0.0)
    return G


@njit(cache=True)
def delassus_blocks(Wa, Y, Gbuf, m, blk, mask):
    """:func:`delassus` (symmetric) for a block-diagonal ``M``: row ``r`` of ``Wa`` (and of
    ``Y``) is nonzero on the blocks of ``mask[r]`` only; same bits as the dense sum."""
    G = Gbuf[: m * m].reshape(m, m)
    for r in range(m):
        for s in range(r, m):
            both = mask[r] & mask[s]
            v = 0.0
            for b in range(blk.shape[0]):
                if both & (1 << b):
                    v = _dot(Wa[r], Y[s], blk[b, 0], blk[b, 1], v)
            G[r, s] = v
            G[s, r] = v
    return G


@njit(cache=True)
def solve_rows(L, Wa, Y, m, blk, mask):
    """``Y[r] = M⁻¹ Wa[r]`` for ``r < m`` (block-diagonal ``M = L Lᵀ``), with ``mask[r] =``
    :func:`block_mask` of the row; blocks outside the mask are zero in ``Y[r]``."""
    for r in range(m):
        mr = block_mask(Wa[r], blk)
        mask[r] = mr
        for j in range(Wa.shape[1]):
            Y[r, j] = Wa[r, j]
        for b in range(blk.shape[0]):
            if mr & (1 << b):
                cholesky_solve_range(L, Y[r], blk[b, 0], blk[b, 1])


@njit(cache=True)
def solve_equalities(G, c, Lg, lam, m):
    """``G λ = −c`` by Cholesky (``Lg`` the factor's storage, ``m × m`` used); False (``λ``
    untouched) if ``G`` is not positive definite."""
    L = Lg[: m * m].reshape(m, m)
    if not cholesky(G, L, m):
        return False
    for r in range(m):
        lam[r] = -c[r]
    cholesky_solve(L, lam, m)
    return True
