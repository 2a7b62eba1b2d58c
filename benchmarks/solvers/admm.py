"""ADMM with a body-space factorisation for one ``disk-pile`` step (a measured alternative).

The step's contact problem (``xi = G lam + c``, ``G = W^T M^-1 W``, Coulomb's law in the
cone ``K = {|lam_T| <= mu lam_N}``, thesis (D.16)–(D.17)) is solved as the fixed point of the
De Saxcé-shifted cone complementarity problem ``K ∋ lam ⊥ xi + s ∈ K*``, ``s = (mu |xi_T|, 0)``,
by the alternating direction method of multipliers in the update order of Pinocchio's
``ADMMContactSolver`` (Carpentier, Le Lidec et al., RSS 2024, "From compliant to rigid contact
simulation: a unified and efficient approach"): with ``a = mu_prox + tau rho``

* ``x = (G + a I)^-1 (tau rho y + mu_prox x + z - c - s)``  (proximal primal step),
* ``y = Proj_K(x - z / (tau rho))``,
* ``z = z - tau rho (x - y)``  (``z`` estimates ``xi + s``; ``s`` is taken from ``z``),

``rho`` spectral (``sqrt(L mu_prox) (L / mu_prox)^0.2``, ``L`` the largest eigenvalue of
``G``) and multiplied/divided by ``(L / mu_prox)^0.05`` whenever the primal and dual
residuals differ by more than 10x. The stop is the scene's own: the natural-map residual
(``rho = 1``) of ``y`` on the velocities ``u_free + M^-1 W y``
(:func:`~nsmb.engine.sparse.residual`), ``<= tol``.

``(G + a I)^-1`` is never formed: by Woodbury in body space
``(G + a I)^-1 = (1/a) (I - W^T (a M + W W^T)^-1 W)`` (``M`` diagonal for disks), so each
``rho`` needs one sparse factorisation of the ``3N x 3N`` SPD matrix ``a M + W W^T`` (SuperLU,
symmetric mode, minimum-degree order on ``A + A^T``); the iterations are compiled (two sparse
triangular solves and four sparse products with ``W`` per iteration).

Why this is not the scene's solver: on the hard steps it needs ~ sqrt(cond G) iterations
(tens at N = 30, hundreds at N = 100, thousands at N = 1000), each costing several NSGS
sweeps, plus a factorisation per ``rho`` change; ``benchmarks/disk_pile_admm.py`` measures
it against plain NSGS, ``docs/sweeps.md`` records the figures.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from numba import njit

from nsmb.engine import sparse as K
from nsmb.studies.disk_pile.scene import body_data

CONVERGED, MAX_ITER, NONFINITE, REFACTOR = 0, 1, 2, 3


def step_matrices(d: dict[str, Any]) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """``(W^T (2nc x 3N, CSR), diag M (3N), c (2nc))`` of a :meth:`DiskPile.step_data` dict.

    Unknowns in ``contact``'s order ``[normals..., tangents...]``; rows ``W_N = (n, 0)``,
    ``W_T = (t, -r)`` with ``t = (-n_y, n_x)`` (sign -1 on the second disk's translation);
    ``c = W^T u_free + e [gamma_N^A; 0]``.
    """
    nc = int(d["nc"])
    n = d["fx"].shape[0]
    r = float(d["r"])
    ca, cb = np.asarray(d["ca"][:nc], np.int64), np.asarray(d["cb"][:nc], np.int64)
    nx, ny = np.asarray(d["nx"][:nc], float), np.asarray(d["ny"][:nc], float)
    rows, cols, vals = [], [], []
    for body, sg in ((ca, 1.0), (cb, -1.0)):
        k = np.flatnonzero(body >= 0)
        b, c = body[k], k
        rows += [c, c, nc + c, nc + c, nc + c]
        cols += [3 * b, 3 * b + 1, 3 * b, 3 * b + 1, 3 * b + 2]
        vals += [sg * nx[k], sg * ny[k], -sg * ny[k], sg * nx[k], np.full(k.size, -r)]
    Wt = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(2 * nc, 3 * n))
    mdiag = np.tile([float(d["m"]), float(d["m"]), float(d["inertia"])], n)
    uf = np.empty(3 * n)
    uf[0::3], uf[1::3], uf[2::3] = d["fx"], d["fy"], d["fw"]
    cv = Wt @ uf
    cv[:nc] += float(d["e"]) * np.asarray(d["gpre"][:nc])
    return Wt, mdiag, cv


@njit(cache=True)
def _wt_mul(p, j, v, x, out):
    """``out = W^T x`` (CSR ``(p, j, v)``, rows = unknowns)."""
    for i in range(p.shape[0] - 1):
        s = 0.0
        for k in range(p[i], p[i + 1]):
            s += v[k] * x[j[k]]
        out[i] = s


@njit(cache=True)
def _w_mul(p, j, v, x, out):
    """``out = W x`` (transpose product of the same CSR)."""
    out[:] = 0.0
    for i in range(p.shape[0] - 1):
        xi = x[i]
        for k in range(p[i], p[i + 1]):
            out[j[k]] += v[k] * xi


@njit(cache=True)
def _lu_solve(Lp, Li, Lx, Up, Ui, Ux, dinv, perm_r, perm_c, b, w, out):
    """``out = (a M + W W^T)^-1 b`` from SuperLU's ``Pr A Pc = L U``.

    ``(Lp, Li, Lx)``: strictly lower part of the unit-diagonal ``L`` (CSC); ``(Up, Ui, Ux)``:
    strictly upper part of ``U`` (CSC); ``dinv``: ``1 / diag(U)``.
    """
    n = b.shape[0]
    for i in range(n):
        w[perm_r[i]] = b[i]
    for jc in range(n):
        wj = w[jc]
        if wj != 0.0:
            for k in range(Lp[jc], Lp[jc + 1]):
                w[Li[k]] -= Lx[k] * wj
    for jc in range(n - 1, -1, -1):
        wj = w[jc] * dinv[jc]
        w[jc] = wj
        if wj != 0.0:
            for k in range(Up[jc], Up[jc + 1]):
                w[Ui[k]] -= Ux[k] * wj
    for i in range(n):
        out[i] = w[perm_c[i]]


@njit(cache=True)
def _proj_cone(nc, mu, v, out):
    """``out = Proj_K(v)``, ``K = {|t| <= mu n}`` per contact (``v = [n..., t...]``)."""
    for c in range(nc):
        n = v[c]
        t = v[nc + c]
        at = abs(t)
        if at <= mu * n:
            out[c] = n
            out[nc + c] = t
        elif mu * at <= -n:
            out[c] = 0.0
            out[nc + c] = 0.0
        else:
            s = (n + mu * at) / (1.0 + mu * mu)
            out[c] = s
            out[nc + c] = mu * s if t > 0.0 else -mu * s


@njit(cache=True)
def _nat_res(nc, mu, lam, xi):
    """Natural-map residual (``rho = 1``), as :func:`nsmb.engine.sparse.residual`."""
    res = 0.0
    for c in range(nc):
        res = K.law_residual(res, lam[c], lam[nc + c], xi[c], xi[nc + c], mu)
    if not np.isfinite(res):
        return np.inf
    return res


@njit(cache=True)
def admm_iterate(p, j, v, minv, Lp, Li, Lx, Up, Ui, Ux, dinv, perm_r, perm_c, cv, nc, mu, x, y, z,
                 rho, tau, mu_prox, inc, ratio, tol, max_iter, wb, wb2, wb3, wm, wm2, wm3):
    """ADMM iterations at a fixed factorisation ``a = mu_prox + tau rho`` (module doc).

    ``x, y, z`` are updated in place. Stops when the natural-map residual of ``y`` is
    ``<= tol`` (``CONVERGED``), after ``max_iter`` iterations (``MAX_ITER``), on a
    non-finite residual (``NONFINITE``) or when the residual ratio changes ``rho``
    (``REFACTOR``: the caller refactorises with the returned ``rho`` and calls again).
    Returns ``(iterations, status, residual, rho)``. ``wb*`` are body-space (3N) and
    ``wm*`` unknown-space (2nc) work arrays.
    """
    m = 2 * nc
    a = mu_prox + tau * rho
    tr = tau * rho
    res = np.inf
    for it in range(1, max_iter + 1):
        # x-update: rhs = tau rho y + mu_prox x + z - c - s, s_N = mu |z_T|
        for i in range(m):
            wm[i] = tr * y[i] + mu_prox * x[i] + z[i] - cv[i]
        for c in range(nc):
            wm[c] -= mu * abs(z[nc + c])
        _w_mul(p, j, v, wm, wb)              # W rhs
        _lu_solve(Lp, Li, Lx, Up, Ui, Ux, dinv, perm_r, perm_c, wb, wb2, wb3)
        _wt_mul(p, j, v, wb3, wm2)           # W^T (aM + WW^T)^-1 W rhs
        pf = 0.0
        df = 0.0
        for i in range(m):
            xn = (wm[i] - wm2[i]) / a
            df_i = mu_prox * (xn - x[i])
            x[i] = xn
            wm3[i] = xn - z[i] / tr
            wm2[i] = df_i                    # keep mu_prox dx for the dual residual
        # y-update (projection), z-update
        for i in range(m):
            wm[i] = y[i]                     # y_prev
        _proj_cone(nc, mu, wm3, y)
        for i in range(m):
            d = x[i] - y[i]
            z[i] -= tr * d
            if abs(d) > pf:
                pf = abs(d)
            dd = abs(tr * (y[i] - wm[i]) + wm2[i])
            if dd > df:
                df = dd
        # exact stop: xi = G y + c on velocities rebuilt from y
        _w_mul(p, j, v, y, wb)
        for i in range(wb.shape[0]):
            wb[i] *= minv[i]
        _wt_mul(p, j, v, wb, wm)
        for i in range(m):
            wm[i] += cv[i]
        res = _nat_res(nc, mu, y, wm)
        if res <= tol:
            return it, CONVERGED, res, rho
        if not np.isfinite(res):
            return it, NONFINITE, res, rho
        if pf > ratio * df:
            return it, REFACTOR, res, rho * inc
        if df > ratio * pf:
            return it, REFACTOR, res, rho / inc
    return max_iter, MAX_ITER, res, rho


class BodySpaceFactor:
    """SuperLU of ``a M + W W^T`` (``W = (W^T)^T``), refactorised per ``a``; CSC arrays."""

    def __init__(self, Wt: sp.csr_matrix, mdiag: np.ndarray) -> None:
        self.WtW = (Wt.T @ Wt).tocsc()
        self.mdiag = mdiag
        self.count = 0
        self.seconds = 0.0

    def factor(self, a: float) -> tuple[np.ndarray, ...]:
        t0 = time.perf_counter()
        A = (self.WtW + sp.diags(a * self.mdiag)).tocsc()
        lu = spl.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                      options={"SymmetricMode": True})
        L, U = lu.L.tocsc(), lu.U.tocsc()
        self.nnz = L.nnz + U.nnz
        if not np.allclose(L.diagonal(), 1.0):
            raise RuntimeError("SuperLU returned a non-unit-diagonal L")
        dinv = 1.0 / U.diagonal()
        Ls, Us = sp.tril(L, -1).tocsc(), sp.triu(U, 1).tocsc()
        self.arrays = (Ls.indptr.astype(np.int64), Ls.indices.astype(np.int64), Ls.data,
                       Us.indptr.astype(np.int64), Us.indices.astype(np.int64), Us.data,
                       dinv, lu.perm_r.astype(np.int64), lu.perm_c.astype(np.int64))
        self.count += 1
        self.seconds += time.perf_counter() - t0
        return self.arrays


def largest_eigenvalue(Wt: sp.csr_matrix, minv: np.ndarray, iters: int = 30) -> float:
    """Power-iteration estimate of the largest eigenvalue of ``G = W^T M^-1 W``."""
    v = np.random.default_rng(0).standard_normal(Wt.shape[0])
    lam = 1.0
    for _ in range(iters):
        v = Wt @ (minv * (Wt.T @ v))
        lam = float(np.linalg.norm(v))
        if lam == 0.0:
            return 1.0
        v /= lam
    return lam


def solve_step(d: dict[str, Any], *, lam0: np.ndarray | None = None, tol: float = 1e-6,
               max_iter: int = 5000, mu_prox: float = 1e-6, tau: float = 0.5,
               rho: float | None = None, rho_power: float = 0.2,
               rho_power_factor: float = 0.05, ratio: float = 10.0) -> dict[str, Any]:
    """Solve one step's contact problem (a ``step_data`` dict) by the ADMM of the module doc.

    Starts from ``lam0`` (``[lam_N..., lam_T...]``; default the dict's warm start
    ``ln, lt``). Returns ``lam``, ``iterations``, ``factorizations``, ``status`` (0 converged,
    1 max iterations, 2 non-finite), ``residual`` (the scene's
    :func:`~nsmb.engine.sparse.residual` on velocities rebuilt from ``lam``),
    ``u`` (``(ux, uy, uw)`` after the step), ``rho``, ``factor_s`` and ``iterate_s`` (wall
    time of the factorisations and of the compiled iterations) and ``lu_nnz``.
    """
    if not tol > 0.0:
        raise ValueError(f"tol must be > 0, got {tol!r}")
    if int(max_iter) < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter!r}")
    if not mu_prox > 0.0:
        raise ValueError(f"mu_prox must be > 0, got {mu_prox!r}")
    if not 0.0 < tau <= 1.0:
        raise ValueError(f"tau must lie in (0, 1], got {tau!r}")
    nc = int(d["nc"])
    mu = float(d["mu"])
    Wt, mdiag, cv = step_matrices(d)
    minv = 1.0 / mdiag
    m = 2 * nc
    if lam0 is None:
        lam0 = np.concatenate([d["ln"][:nc], d["lt"][:nc]])
    x = np.array(lam0, dtype=float)
    if x.shape != (m,):
        raise ValueError(f"lam0 must have shape ({m},), got {x.shape!r}")
    y = np.empty(m)
    _proj_cone(nc, mu, x, y)
    L = largest_eigenvalue(Wt, minv)
    cond = L / mu_prox
    if rho is None:
        rho = float(np.sqrt(L * mu_prox) * cond ** rho_power)
    inc = cond ** rho_power_factor
    # z: the De Saxce-shifted velocity of y (its dual-cone projection is the solver's start)
    z = Wt @ (minv * (Wt.T @ y)) + cv - (mu_prox + tau * rho) * y
    z[:nc] += mu * np.abs(z[nc:])
    z = _proj_dual(z, nc, mu)
    fac = BodySpaceFactor(Wt, mdiag)
    n3 = mdiag.shape[0]
    wb, wb2, wb3 = np.zeros(n3), np.zeros(n3), np.zeros(n3)
    wm, wm2, wm3 = np.zeros(m), np.zeros(m), np.zeros(m)
    p, j, v = Wt.indptr.astype(np.int64), Wt.indices.astype(np.int64), Wt.data
    its = 0
    st = MAX_ITER
    t_it = 0.0
    lu_nnz = 0
    if nc > 0:
        while its < max_iter:
            arrs = fac.factor(mu_prox + tau * rho)
            lu_nnz = max(lu_nnz, fac.nnz)
            t0 = time.perf_counter()
            k, st, _, rho = admm_iterate(p, j, v, minv, *arrs, cv, nc, mu, x, y, z, rho, tau,
                                         mu_prox, inc, ratio, tol, max_iter - its, wb, wb2,
                                         wb3, wm, wm2, wm3)
            t_it += time.perf_counter() - t0
            its += k
            if st in (CONVERGED, NONFINITE):
                break
    # the scene's residual on velocities rebuilt from scratch
    ln, lt = y[:nc].copy(), y[nc:].copy()
    ux, uy, uw = d["fx"].copy(), d["fy"].copy(), d["fw"].copy()
    bd = body_data(d)
    K.rebuild_velocity(nc, d["ca"], d["cb"], d["nx"], d["ny"], ln, lt, d["fx"], d["fy"],
                       d["fw"], ux, uy, uw, bd)
    res = K.residual(nc, d["ca"], d["cb"], d["nx"], d["ny"], d["gpre"], ln, lt, ux, uy, uw, bd,
                     mu, float(d["e"])) if nc else 0.0
    status = CONVERGED if res <= tol else (NONFINITE if not np.isfinite(res) else MAX_ITER)
    return {"lam": y, "iterations": its, "factorizations": fac.count, "status": status,
            "residual": float(res), "u": (ux, uy, uw), "rho": float(rho),
            "factor_s": fac.seconds, "iterate_s": t_it, "lu_nnz": lu_nnz}


def _proj_dual(v: np.ndarray, nc: int, mu: float) -> np.ndarray:
    """Projection on the dual cone ``K* = {|t| <= n / mu}`` (``mu = 0``: ``t = 0``, ``n >= 0``)."""
    out = v.copy()
    n, t = v[:nc], v[nc:]
    if mu == 0.0:
        out[:nc] = np.maximum(n, 0.0)
        out[nc:] = 0.0
        return out
    a = 1.0 / mu
    inside = np.abs(t) <= a * n
    polar = a * np.abs(t) <= -n
    s = (n + a * np.abs(t)) / (1.0 + a * a)
    out[:nc] = np.where(inside, n, np.where(polar, 0.0, s))
    out[nc:] = np.where(inside, t, np.where(polar, 0.0, a * s * np.sign(t)))
    return out
