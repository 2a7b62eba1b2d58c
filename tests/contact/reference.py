"""Plain-numpy reference implementations the compiled kernels are checked against.

Deliberately simple and slow: a Python-loop prox Gauss–Seidel sweep (same arithmetic as
``contact.kernels.prox_planar`` before any relaxation change) and a brute-force
enumeration of contact modes that finds *all* solutions of a small planar problem.
"""

from __future__ import annotations

import itertools

import numpy as np


def gs_sweeps(G, c, mu, n_bil, lam, sweeps):
    """``sweeps`` prox Gauss–Seidel sweeps with alpha = 1, plain Python."""
    m = G.shape[0]
    nc = (m - n_bil) // 2
    lam = np.array(lam, dtype=float)
    for _ in range(sweeps):
        for i in range(n_bil):
            lam[i] -= (c[i] + G[i] @ lam) / G[i, i]
        for k in range(nc):
            i, t = n_bil + k, n_bil + nc + k
            lam[i] = max(0.0, lam[i] - (c[i] + G[i] @ lam) / G[i, i])
            b = mu[k] * lam[i]
            lam[t] = min(b, max(-b, lam[t] - (c[t] + G[t] @ lam) / G[t, t]))
    return lam


def residual(G, c, mu, n_bil, lam):
    """Natural-map residual (unit r-factors), numpy, planar."""
    nc = (G.shape[0] - n_bil) // 2
    xi = G @ lam + c
    ln, lt = lam[n_bil : n_bil + nc], lam[n_bil + nc :]
    xb, xn, xt = xi[:n_bil], xi[n_bil : n_bil + nc], xi[n_bil + nc :]
    bnd = mu * np.maximum(ln, 0)
    parts = [
        np.abs(xb),
        np.abs(ln - np.maximum(0, ln - xn)),
        np.abs(lt - np.clip(lt - xt, -bnd, bnd)),
    ]
    return max((float(np.max(p)) for p in parts if p.size), default=0.0)


def enumerate_solutions(G, c, mu, n_bil, feas_tol=1e-10, dedupe_tol=1e-7):
    """All solutions of a small planar problem, by enumerating the contact modes.

    Each contact is open (Λ = 0), sticking (ξ_N = ξ_T = 0), or sliding in the positive
    or negative direction (ξ_N = 0, Λ_T = ∓μΛ_N); bilateral rows always have ξ_B = 0.
    Each mode is a square linear system; its solution is kept if it satisfies the
    mode's inequalities. Isolated solutions only (the generic case for random data).
    """
    m = G.shape[0]
    nc = (m - n_bil) // 2
    sols = []
    for modes in itertools.product(range(4), repeat=nc):
        rows = []
        rhs = []
        for i in range(n_bil):
            rows.append(G[i])
            rhs.append(-c[i])
        for k, mode in enumerate(modes):
            n, t = n_bil + k, n_bil + nc + k
            e_n, e_t = np.eye(m)[n], np.eye(m)[t]
            if mode == 0:  # open
                rows += [e_n, e_t]
                rhs += [0.0, 0.0]
            elif mode == 1:  # stick
                rows += [G[n], G[t]]
                rhs += [-c[n], -c[t]]
            else:  # slide: xi_T > 0 -> Lambda_T = -mu Lambda_N (mode 2), < 0 -> +mu (mode 3)
                s = 1.0 if mode == 2 else -1.0
                rows += [G[n], e_t + s * mu[k] * e_n]
                rhs += [-c[n], 0.0]
        A = np.array(rows)
        if np.linalg.matrix_rank(A) < m:
            continue
        lam = np.linalg.solve(A, np.array(rhs))
        xi = G @ lam + c
        ok = True
        for k, mode in enumerate(modes):
            n, t = n_bil + k, n_bil + nc + k
            if mode == 0:
                ok &= xi[n] >= -feas_tol
            elif mode == 1:
                ok &= lam[n] >= -feas_tol and abs(lam[t]) <= mu[k] * lam[n] + feas_tol
            else:
                s = 1.0 if mode == 2 else -1.0
                ok &= lam[n] >= -feas_tol and s * xi[t] >= -feas_tol
        if ok and residual(G, c, mu, n_bil, lam) < 1e-8:
            if not any(np.max(np.abs(lam - q)) < dedupe_tol for q in sols):
                sols.append(lam)
    return sols


def random_problem(rng, n_c, n_bil=0, mu_max=1.5, extra_dof=(0, 4), rank_deficit=0):
    """A physical planar problem: G = Wᵀ M⁻¹ W, c = Wᵀ v with random W, M, v.

    ``n_dof = m + extra - rank_deficit`` generalized velocities; ``rank_deficit > 0`` gives a
    singular G (redundant contacts) that is still consistent (c in range(Wᵀ)).
    """
    m = n_bil + 2 * n_c
    n_dof = (
        max(1, m + int(rng.integers(*extra_dof)) - rank_deficit)
        if extra_dof[1] > extra_dof[0]
        else max(1, m - rank_deficit)
    )
    W = rng.normal(size=(n_dof, m))
    Minv = np.diag(rng.uniform(0.2, 5.0, n_dof))
    G = W.T @ Minv @ W
    G = 0.5 * (G + G.T)
    c = W.T @ rng.normal(size=n_dof)
    mu = rng.uniform(0.0, mu_max, n_c)
    return G, c, mu


def disk_pile_problem(path):
    """``(G, c, mu)`` of a saved disk-pile step (``tests/sweep/fixtures/disk_pile_hard_n*.npz``).

    Rebuilt with dense numpy from the contact normals, independently of nsmb (same
    convention as ``tests.sweep.step_checks.problem_from_step_data``): per contact ``k``
    between bodies ``a`` (sign +1) and ``b`` (sign -1, ``b < 0`` is a wall), the rows of
    ``Wᵀ`` are ``W_N = ±(n_x, n_y, 0)`` and ``W_T = (±t_x, ±t_y, -r)`` with
    ``t = (-n_y, n_x)``; ``G = Wᵀ M⁻¹ W``, ``c = Wᵀ u_free + e [γ_N^A; 0]``.
    """
    d = np.load(path)
    nc, n, r = int(d["nc"]), int(d["fx"].shape[0]), float(d["r"])
    Wt = np.zeros((2 * nc, 3 * n))
    for k in range(nc):
        nx, ny = float(d["nx"][k]), float(d["ny"][k])
        for body, sgn in ((int(d["ca"][k]), 1.0), (int(d["cb"][k]), -1.0)):
            if body < 0:
                continue
            Wt[k, 3 * body : 3 * body + 2] += (sgn * nx, sgn * ny)
            Wt[nc + k, 3 * body : 3 * body + 3] += (-sgn * ny, sgn * nx, -r)
    minv = np.tile([1.0 / float(d["m"]), 1.0 / float(d["m"]), 1.0 / float(d["inertia"])], n)
    G = (Wt * minv) @ Wt.T
    G = 0.5 * (G + G.T)
    ufree = np.column_stack([d["fx"], d["fy"], d["fw"]]).ravel()
    c = Wt @ ufree
    c[:nc] += float(d["e"]) * np.asarray(d["gpre"])
    return G, c, np.full(nc, float(d["mu"]))


def gs_sweeps_spatial(G, c, mu, n_bil, lam, sweeps, alpha=1.0):
    """``sweeps`` spatial prox Gauss–Seidel sweeps with a fixed ``alpha``, plain Python.

    Normals projected on ``R_+``; the tangent pair of contact ``k`` (rows ``n_bil + n_c +
    2k``, ``+1``) updated together with ``r_T = alpha / max(G_T1T1, G_T2T2)`` and projected
    radially on the disk ``|Λ_T| <= μ Λ_N``, as ``contact.kernels.prox_spatial``.
    """
    m = G.shape[0]
    nc = (m - n_bil) // 3
    lam = np.array(lam, dtype=float)
    for _ in range(sweeps):
        for i in range(n_bil):
            lam[i] -= alpha * (c[i] + G[i] @ lam) / G[i, i]
        for k in range(nc):
            i, t = n_bil + k, n_bil + nc + 2 * k
            lam[i] = max(0.0, lam[i] - alpha * (c[i] + G[i] @ lam) / G[i, i])
            s1, s2 = c[t] + G[t] @ lam, c[t + 1] + G[t + 1] @ lam
            r = alpha / max(G[t, t], G[t + 1, t + 1])
            v = np.array([lam[t] - r * s1, lam[t + 1] - r * s2])
            nv, b = float(np.hypot(v[0], v[1])), mu[k] * lam[i]
            if nv > b:
                v *= b / nv
            lam[t : t + 2] = v
    return lam


def residual_spatial(G, c, mu, n_bil, lam):
    """Natural-map residual (unit r-factors), numpy, spatial (Euclidean norm per tangent pair)."""
    m = G.shape[0]
    nc = (m - n_bil) // 3
    xi = G @ lam + c
    parts = [np.abs(xi[:n_bil])]
    ln, xn = lam[n_bil : n_bil + nc], xi[n_bil : n_bil + nc]
    parts.append(np.abs(ln - np.maximum(0, ln - xn)))
    lt = lam[n_bil + nc :].reshape(nc, 2)
    v = lt - xi[n_bil + nc :].reshape(nc, 2)
    nv = np.linalg.norm(v, axis=1)
    b = mu * np.maximum(ln, 0)
    scale = np.where(nv > b, b / np.where(nv > 0, nv, 1.0), 1.0)
    parts.append(np.linalg.norm(lt - v * scale[:, None], axis=1))
    return max((float(np.max(p)) for p in parts if p.size), default=0.0)


def random_spatial_problems(n, seed=0):
    """The random spatial problems of ``benchmarks/bench_contact.py --spatial-robustness``:
    ``n`` with full-rank ``G`` (``n_dof = m + 0..3``), then ``n`` rank-deficient ones
    (``n_dof < m``); ``G = Wᵀ D W``, ``c = Wᵀ v``, 1–10 contacts, 0–2 bilateral rows,
    ``μ ~ U[0, 1.5]``. Yields ``(full, index, G, c, mu, n_bil)``; the stream is fixed by
    ``seed`` (``default_rng``), so a problem is named by its seed and index."""
    rng = np.random.default_rng(seed)
    for full in (True, False):
        for idx in range(n):
            n_c, n_b = int(rng.integers(1, 11)), int(rng.integers(0, 3))
            m = n_b + 3 * n_c
            n_dof = m + int(rng.integers(0, 4)) if full else max(1, m - int(rng.integers(1, m)))
            W = rng.normal(size=(n_dof, m))
            G = W.T @ np.diag(rng.uniform(0.2, 5.0, n_dof)) @ W
            c = W.T @ rng.normal(size=n_dof)
            yield full, idx, 0.5 * (G + G.T), c, rng.uniform(0, 1.5, n_c), n_b


def box_grid_problem(n, seed, k=None, h=1e-3):
    """A rigid box on an ``n × n`` grid of point contacts (spatial, hyperstatic).

    Seeded: box mass ``U[0.5, 5]`` kg, half extents ``U[0.1, 0.5]`` m, support plane tilted
    by ``N(0, 0.05)`` rad about x and y, grid points on the bottom face jittered by 1 mm,
    velocity ``u0`` (linear ``N(0, 0.3)`` in-plane, ``-0.2 + N(0, 0.03)`` normal, angular
    ``N(0, 0.5)``; with probability 0.4 scaled by 1e-3: nearly at rest), gravity over a step
    ``h``; ``μ`` per contact ``U[0.1, 1]`` or one value for all (probability 0.5). ``G = Wᵀ
    M⁻¹ W`` has rank ≤ 6 for ``3 n²`` unknowns. With ``k`` the normals get an implicit
    Kelvin–Voigt compliance (stiffness ``k / n²`` per contact, damping ``2√(k_i m / n²)``):
    ``1 / (h (k_i h / 2 + d_i))`` on the normal diagonal, as the spatial engine adds it,
    so only the tangential impulses stay indeterminate (the tripod's case, larger).
    Returns ``G, c, mu`` (layout ``[normals (n²), tangent pairs]``)."""
    rng = np.random.default_rng(seed)
    mass = rng.uniform(0.5, 5.0)
    a, b, hz = rng.uniform(0.1, 0.5, 3)
    inertia = mass / 3 * np.array([b * b + hz * hz, a * a + hz * hz, a * a + b * b])
    minv = np.diag(np.r_[np.full(3, 1 / mass), 1 / inertia])
    th = rng.normal(scale=0.05, size=2)
    cx, sx, cy, sy = np.cos(th[0]), np.sin(th[0]), np.cos(th[1]), np.sin(th[1])
    rot = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]) @ np.array(
        [[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]
    )
    nrm, t1, t2 = rot[:, 2], rot[:, 0], rot[:, 1]
    pts = np.array([[x, y, -hz] for x in np.linspace(-a, a, n) for y in np.linspace(-b, b, n)])
    pts += rng.normal(scale=1e-3, size=pts.shape)
    nc = n * n
    W = np.zeros((6, 3 * nc))
    for i, r in enumerate(pts):
        for col, d in ((i, nrm), (nc + 2 * i, t1), (nc + 2 * i + 1, t2)):
            W[:3, col] = d
            W[3:, col] = np.cross(r, d)
    G = W.T @ minv @ W
    if k is not None:
        ki = k / nc
        di = 2 * np.sqrt(ki * mass / nc)
        G[np.arange(nc), np.arange(nc)] += 1 / (h * (ki * h / 2 + di))
    v0 = rng.normal(scale=0.3, size=3) * [1, 1, 0.1] + [0, 0, -0.2]
    u0 = np.r_[v0, rng.normal(scale=0.5, size=3)]
    if rng.random() < 0.4:
        u0 *= 1e-3
    c = W.T @ (u0 + h * minv @ np.r_[0.0, 0.0, -9.81 * mass, 0.0, 0.0, 0.0])
    mu = rng.uniform(0.1, 1.0, nc) if rng.random() < 0.5 else np.full(nc, rng.uniform(0.1, 1.0))
    return 0.5 * (G + G.T), c, mu
