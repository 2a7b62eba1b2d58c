"""Mass matrix and smooth generalized forces ``h(q, u, t)`` (thesis (3.33), (D.20)).

Compiled kernels over :class:`nsmb.model.FlatModel`:

* rigid bodies: ``M = diag(m, m, I)``, ``h = (m g_x, m g_y, 0)``;
* planar chains (:class:`nsmb.robots.planar.PlanarChain`):
  ``M = sum_i m_i J_ci^T J_ci + I_i J_wi^T J_wi`` and
  ``h = -sum_i m_i J_ci^T a_ci + sum_i m_i J_ci^T g - tau_f(u)`` where ``a_ci = dJ_ci/dt u`` is the
  velocity-product acceleration of link ``i``'s centre of mass (so ``M du/dt - h`` is the
  Lagrangian ``M du/dt + C(q,u)u + g(q) + tau_f(u)`` of spec §8.3 with the joint friction
  map of :mod:`nsmb.robots.friction` (Sec. 2.7),
  evaluated explicitly; use its smooth ``tanh`` option for Coulomb terms);
* Kelvin–Voigt contacts: ``f = max(0, k δ + d δ̇)`` for penetration ``δ = -g_N > 0``, acting as
  ``+w_N f`` (a smooth force, like a spring).

The mass matrix is block diagonal (one block per body); :func:`mass_factor` /
:func:`mass_solve` exploit that (diagonal rigid blocks, a Cholesky factor per chain block).
"""

from __future__ import annotations

import math

from numba import njit

from nsmb.geometry import pair_kinematics


@njit(cache=True)
def _zero2(A):
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            A[i, j] = 0.0


@njit(cache=True)
def _chain_com_kinematics(fm, c, q, u, s):
    """Fill ``s.jp`` (joint positions), ``s.cp`` (link CoMs), ``s.ph`` (link angles),
    ``s.om`` (link angular velocities) of chain ``c``."""
    off = fm.ch_off[c]
    n = fm.ch_n[c]
    x = fm.ch_base[c, 0]
    y = fm.ch_base[c, 1]
    phi = 0.0
    om = 0.0
    for i in range(n):
        phi += q[off + i]
        om += u[off + i]
        s.jp[i, 0] = x
        s.jp[i, 1] = y
        s.ph[i] = phi
        s.om[i] = om
        ca = math.cos(phi)
        sa = math.sin(phi)
        s.cp[i, 0] = x + fm.ch_com[c, i] * ca
        s.cp[i, 1] = y + fm.ch_com[c, i] * sa
        x += fm.ch_len[c, i] * ca
        y += fm.ch_len[c, i] * sa
    s.jp[n, 0] = x
    s.jp[n, 1] = y


@njit(cache=True)
def mass_matrix(fm, q, M, s):
    """Dense block-diagonal ``M(q)`` (n_u, n_u), symmetric positive definite."""
    _zero2(M)
    for b in range(fm.rb_off.shape[0]):
        o = fm.rb_off[b]
        M[o, o] = fm.rb_mass[b]
        M[o + 1, o + 1] = fm.rb_mass[b]
        M[o + 2, o + 2] = fm.rb_inertia[b]
    for c in range(fm.ch_off.shape[0]):
        off = fm.ch_off[c]
        n = fm.ch_n[c]
        _chain_com_kinematics(fm, c, q, q, s)
        for i in range(n):
            m = fm.ch_mass[c, i]
            inertia = fm.ch_inertia[c, i]
            for j in range(i + 1):
                # CoM Jacobian column j: R90 (c_i - p_j)
                s.jc[0, j] = -(s.cp[i, 1] - s.jp[j, 1])
                s.jc[1, j] = s.cp[i, 0] - s.jp[j, 0]
            for j in range(i + 1):
                for k in range(i + 1):
                    M[off + j, off + k] += m * (s.jc[0, j] * s.jc[0, k]
                                                + s.jc[1, j] * s.jc[1, k]) + inertia


@njit(cache=True)
def mass_factor(fm, M, L):
    """Cholesky factors of the chain blocks of ``M`` into ``L``; returns False if a block
    (or a rigid diagonal) is not positive definite."""
    for b in range(fm.rb_off.shape[0]):
        o = fm.rb_off[b]
        if not (M[o, o] > 0.0 and M[o + 2, o + 2] > 0.0):
            return False
    for c in range(fm.ch_off.shape[0]):
        off = fm.ch_off[c]
        n = fm.ch_n[c]
        for j in range(n):
            d = M[off + j, off + j]
            for k in range(j):
                d -= L[off + j, off + k] ** 2
            if not d > 0.0:
                return False
            d = math.sqrt(d)
            L[off + j, off + j] = d
            for i in range(j + 1, n):
                v = M[off + i, off + j]
                for k in range(j):
                    v -= L[off + i, off + k] * L[off + j, off + k]
                L[off + i, off + j] = v / d
    return True


@njit(cache=True)
def mass_solve(fm, M, L, x):
    """Overwrite ``x`` with ``M^{-1} x`` using the factors of :func:`mass_factor`."""
    for b in range(fm.rb_off.shape[0]):
        o = fm.rb_off[b]
        x[o] /= M[o, o]
        x[o + 1] /= M[o + 1, o + 1]
        x[o + 2] /= M[o + 2, o + 2]
    for c in range(fm.ch_off.shape[0]):
        off = fm.ch_off[c]
        n = fm.ch_n[c]
        for i in range(n):
            v = x[off + i]
            for k in range(i):
                v -= L[off + i, off + k] * x[off + k]
            x[off + i] = v / L[off + i, off + i]
        for i in range(n - 1, -1, -1):
            v = x[off + i]
            for k in range(i + 1, n):
                v -= L[off + k, off + i] * x[off + k]
            x[off + i] = v / L[off + i, off + i]


@njit(cache=True)
def smooth_forces(fm, q, u, pose, J, out_h, kv_f, s):
    """``h(q, u)`` without actuation into ``out_h``; Kelvin–Voigt normal forces into ``kv_f``.

    ``pose``, ``J`` must be the frames at ``q`` (:func:`nsmb.geometry.compute_frames`).
    """
    gx = fm.gravity[0]
    gy = fm.gravity[1]
    for k in range(out_h.shape[0]):
        out_h[k] = 0.0
    for b in range(fm.rb_off.shape[0]):
        o = fm.rb_off[b]
        out_h[o] = fm.rb_mass[b] * gx
        out_h[o + 1] = fm.rb_mass[b] * gy
    for c in range(fm.ch_off.shape[0]):
        off = fm.ch_off[c]
        n = fm.ch_n[c]
        _chain_com_kinematics(fm, c, q, u, s)
        for i in range(n):
            m = fm.ch_mass[c, i]
            # velocity-product acceleration of CoM i
            ax = 0.0
            ay = 0.0
            for j in range(i):
                w2 = s.om[j] * s.om[j] * fm.ch_len[c, j]
                ax -= w2 * math.cos(s.ph[j])
                ay -= w2 * math.sin(s.ph[j])
            w2 = s.om[i] * s.om[i] * fm.ch_com[c, i]
            ax -= w2 * math.cos(s.ph[i])
            ay -= w2 * math.sin(s.ph[i])
            fx = m * (gx - ax)
            fy = m * (gy - ay)
            for j in range(i + 1):
                jx = -(s.cp[i, 1] - s.jp[j, 1])
                jy = s.cp[i, 0] - s.jp[j, 0]
                out_h[off + j] += jx * fx + jy * fy
        for i in range(n):
            v = u[off + i]
            if fm.ch_smooth[c] > 0.0:
                sg = math.tanh(fm.ch_smooth[c] * v)
            else:
                sg = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
            fo = fm.ch_fofs[c, i] if fm.ch_rest[c] != 0 else fm.ch_fofs[c, i] * abs(sg)
            out_h[off + i] -= fm.ch_coul[c, i] * sg + fo + fm.ch_visc[c, i] * v
    for i in range(fm.kv_kind.shape[0]):
        g = pair_kinematics(fm, fm.kv_kind[i], fm.kv_a[i], fm.kv_b[i], pose, J,
                            s.kn, s.kt, s)
        f = 0.0
        if g < 0.0:
            gdot = 0.0
            for k in range(u.shape[0]):
                gdot += s.kn[k] * u[k]
            f = fm.kv_k[i] * (-g) + fm.kv_d[i] * (-gdot)
            if f < 0.0:
                f = 0.0
            for k in range(u.shape[0]):
                out_h[k] += s.kn[k] * f
        kv_f[i] = f
