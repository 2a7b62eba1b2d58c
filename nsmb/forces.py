"""Mass matrix and smooth generalized forces ``h(q, u, t)`` (thesis (3.33), (D.20)).

Compiled kernels over :class:`nsmb.model.FlatModel`:

* rigid bodies: ``M = diag(m, m, I)``, ``h = (m g_x, m g_y, 0)``;
* planar chains (:class:`nsmb.robots.planar.PlanarChain`):
  ``M = sum_i m_i J_ci^T J_ci + I_i J_wi^T J_wi`` and
  ``h = -sum_i m_i J_ci^T a_ci + sum_i m_i J_ci^T g - tau_f(u)`` where ``a_ci = dJ_ci/dt u`` is the
  velocity-product acceleration of link ``i``'s centre of mass (so ``M du/dt - h`` is the
  Lagrangian ``M du/dt + C(q,u)u + g(q) + tau_f(u)`` of an RR arm (thesis (3.33)) with the
  joint friction map of :mod:`nsmb.robots.friction` (Sec. 2.7),
  evaluated explicitly; use its smooth ``tanh`` option for Coulomb terms);
* force elements (:class:`nsmb.model.Spring`, :class:`nsmb.model.JointSpring`): linear
  spring–dampers between two body points (tension along their line) and on chain joints;
* Kelvin–Voigt contacts: ``f = max(0, k δ + d δ̇)`` for penetration ``δ = -g_N > 0``, acting as
  ``+w_N f`` (a smooth force, like a spring).

Kernels take explicit arrays (see :mod:`nsmb.geometry` for why); ``cs`` is an (n_max + 1, 8)
chain scratch array (columns: joint position x/y, CoM x/y, link angle, link rate, CoM
Jacobian x/y). :func:`flat_mass_matrix` and :func:`flat_smooth_forces` are the plain-call
forms over a :class:`~nsmb.model.FlatModel`.

Why the chains have kernels of their own here instead of calling
:func:`nsmb.robots.planar.planar_mass_matrix` / :func:`~nsmb.robots.planar.planar_bias`
(numba can call them from compiled code): measured, not taste. Those kernels allocate three
(n, 2) scratch arrays per call, and calling them from the step loop needs one array view
per argument per chain (the padded ``ch_*`` rows, the ``q``/``u`` segments, the ``M``
block), each a reference-count increment/decrement. With allocation-free scratch variants
of the robots kernels tried in place of these (a one-pass geometry, views into ``cs``),
``M`` + ``h`` of two RR arms and a disk took 1.27 µs against 0.62 µs here, and a 3-link chain
0.53 against 0.50 µs (best of 5 interleaved runs of a compiled loop of 2e5 calls, followup
note). The two implementations are held equal at random states, chains of 1–4 links with
friction and offsets, by ``tests/engine/test_chain_dynamics_vs_robots.py`` (and the RR arm
of ``test_chains_and_reference.py``).

The mass matrix is block diagonal (one block per body); :func:`mass_factor` /
:func:`mass_solve` exploit that (diagonal rigid blocks, a Cholesky factor per chain block).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from nsmb.geometry import pair_kinematics, point_kinematics


@njit(cache=True)
def _chain_com_kinematics(ch_off, ch_n, ch_len, ch_com, ch_base, c, q, u, cs):
    """Fill ``cs`` with joint positions, link CoMs, link angles and rates of chain ``c``."""
    off = ch_off[c]
    n = ch_n[c]
    x = ch_base[c, 0]
    y = ch_base[c, 1]
    phi = 0.0
    om = 0.0
    for i in range(n):
        phi += q[off + i]
        om += u[off + i]
        cs[i, 0] = x
        cs[i, 1] = y
        cs[i, 4] = phi
        cs[i, 5] = om
        ca = math.cos(phi)
        sa = math.sin(phi)
        cs[i, 2] = x + ch_com[c, i] * ca
        cs[i, 3] = y + ch_com[c, i] * sa
        x += ch_len[c, i] * ca
        y += ch_len[c, i] * sa
    cs[n, 0] = x
    cs[n, 1] = y


@njit(cache=True)
def mass_matrix(rb_off, rb_mass, rb_inertia, ch_off, ch_n, ch_len, ch_com, ch_mass,
                ch_inertia, ch_base, q, M, cs):
    """Dense block-diagonal ``M(q)`` (n_u, n_u), symmetric positive definite (3.33)."""
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            M[i, j] = 0.0
    for b in range(rb_off.shape[0]):
        o = rb_off[b]
        M[o, o] = rb_mass[b]
        M[o + 1, o + 1] = rb_mass[b]
        M[o + 2, o + 2] = rb_inertia[b]
    for c in range(ch_off.shape[0]):
        off = ch_off[c]
        n = ch_n[c]
        _chain_com_kinematics(ch_off, ch_n, ch_len, ch_com, ch_base, c, q, q, cs)
        for i in range(n):
            m = ch_mass[c, i]
            inertia = ch_inertia[c, i]
            for j in range(i + 1):
                # CoM Jacobian column j: R90 (c_i - p_j)
                cs[j, 6] = -(cs[i, 3] - cs[j, 1])
                cs[j, 7] = cs[i, 2] - cs[j, 0]
            for j in range(i + 1):
                for k in range(i + 1):
                    M[off + j, off + k] += m * (cs[j, 6] * cs[k, 6]
                                                + cs[j, 7] * cs[k, 7]) + inertia


@njit(cache=True)
def mass_factor(rb_off, ch_off, ch_n, M, L):
    """Cholesky factors of the chain blocks of ``M`` into ``L``; returns False if a block
    (or a rigid diagonal) is not positive definite."""
    for b in range(rb_off.shape[0]):
        o = rb_off[b]
        if not (M[o, o] > 0.0 and M[o + 2, o + 2] > 0.0):
            return False
    for c in range(ch_off.shape[0]):
        off = ch_off[c]
        n = ch_n[c]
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
def mass_solve(rb_off, ch_off, ch_n, M, L, x):
    """Overwrite ``x`` with ``M^{-1} x`` using the factors of :func:`mass_factor`."""
    for b in range(rb_off.shape[0]):
        o = rb_off[b]
        x[o] /= M[o, o]
        x[o + 1] /= M[o + 1, o + 1]
        x[o + 2] /= M[o + 2, o + 2]
    for c in range(ch_off.shape[0]):
        off = ch_off[c]
        n = ch_n[c]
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
def rigid_gravity(rb_off, rb_mass, gravity, out_h):
    """``out_h = 0`` except ``(m g_x, m g_y, 0)`` on every rigid body."""
    for k in range(out_h.shape[0]):
        out_h[k] = 0.0
    for b in range(rb_off.shape[0]):
        o = rb_off[b]
        out_h[o] = rb_mass[b] * gravity[0]
        out_h[o + 1] = rb_mass[b] * gravity[1]


@njit(cache=True)
def chain_forces(ch_off, ch_n, ch_len, ch_com, ch_mass, ch_base, ch_visc, ch_coul, ch_fofs,
                 ch_smooth, ch_rest, gravity, q, u, out_h, cs):
    """Add ``-C(q,u)u - g(q) - tau_f(u)`` of every chain to ``out_h``."""
    gx = gravity[0]
    gy = gravity[1]
    for c in range(ch_off.shape[0]):
        off = ch_off[c]
        n = ch_n[c]
        _chain_com_kinematics(ch_off, ch_n, ch_len, ch_com, ch_base, c, q, u, cs)
        for i in range(n):
            m = ch_mass[c, i]
            # velocity-product acceleration of CoM i
            ax = 0.0
            ay = 0.0
            for j in range(i):
                w2 = cs[j, 5] * cs[j, 5] * ch_len[c, j]
                ax -= w2 * math.cos(cs[j, 4])
                ay -= w2 * math.sin(cs[j, 4])
            w2 = cs[i, 5] * cs[i, 5] * ch_com[c, i]
            ax -= w2 * math.cos(cs[i, 4])
            ay -= w2 * math.sin(cs[i, 4])
            fx = m * (gx - ax)
            fy = m * (gy - ay)
            for j in range(i + 1):
                jx = -(cs[i, 3] - cs[j, 1])
                jy = cs[i, 2] - cs[j, 0]
                out_h[off + j] += jx * fx + jy * fy
        for i in range(n):
            v = u[off + i]
            if ch_smooth[c] > 0.0:
                sg = math.tanh(ch_smooth[c] * v)
            else:
                sg = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
            fo = ch_fofs[c, i] if ch_rest[c] != 0 else ch_fofs[c, i] * abs(sg)
            out_h[off + i] -= ch_coul[c, i] * sg + fo + ch_visc[c, i] * v


@njit(cache=True)
def kv_forces(kv_kind, kv_a, kv_b, kv_pg, kv_k, kv_d, pt_frame, pt_local, pt_radius, hp_point,
              hp_normal, pg, pose, J, u, out_h, kv_f, wN, wT, sc):
    """Add the Kelvin–Voigt forces ``w_N max(0, k δ + d δ̇)`` (δ = -g_N > 0) to ``out_h``;
    their magnitudes go to ``kv_f``. ``pose``, ``J`` are the frames at the force's ``q``."""
    for i in range(kv_kind.shape[0]):
        g = pair_kinematics(pt_frame, pt_local, pt_radius, hp_point, hp_normal, pg, kv_kind[i],
                            kv_a[i], kv_b[i], kv_pg[i], pose, J, wN, wT, sc)
        f = 0.0
        if g < 0.0:
            gdot = 0.0
            for k in range(u.shape[0]):
                gdot += wN[k] * u[k]
            f = kv_k[i] * (-g) + kv_d[i] * (-gdot)
            if f < 0.0:
                f = 0.0
            for k in range(u.shape[0]):
                out_h[k] += wN[k] * f
        kv_f[i] = f


@njit(cache=True)
def spring_forces(sp_a, sp_b, sp_k, sp_d, sp_l0, pt_frame, pt_local, pt_radius, pose, J, u,
                  out_h, sc):
    """Add the forces of the springs (:class:`nsmb.model.Spring`) to ``out_h``.

    Tension ``f = k (ℓ - ℓ_0) + d ℓ̇`` along ``n = (p_b - p_a)/ℓ``; generalized force
    ``f (W_a - W_b)ᵀ n`` (a smooth force of (3.33)); none at ``ℓ = 0``. ``pose``, ``J`` are
    the frames at the force's ``q``; ``sc`` is the (8, n_u) point scratch.
    """
    nu = u.shape[0]
    for s in range(sp_a.shape[0]):
        point_kinematics(pt_frame, pt_local, pt_radius, sp_a[s], pose, J, sc, 0)
        point_kinematics(pt_frame, pt_local, pt_radius, sp_b[s], pose, J, sc, 1)
        dx = sc[1, 0] - sc[0, 0]
        dy = sc[1, 1] - sc[0, 1]
        ell = math.sqrt(dx * dx + dy * dy)
        if ell == 0.0:
            continue
        nx = dx / ell
        ny = dy / ell
        ldot = 0.0
        for k in range(nu):
            ldot += (nx * (sc[4, k] - sc[2, k]) + ny * (sc[5, k] - sc[3, k])) * u[k]
        f = sp_k[s] * (ell - sp_l0[s]) + sp_d[s] * ldot
        for k in range(nu):
            out_h[k] += f * (nx * (sc[2, k] - sc[4, k]) + ny * (sc[3, k] - sc[5, k]))


@njit(cache=True)
def joint_spring_forces(js_dof, js_k, js_d, js_q0, q, u, out_h):
    """Add ``-k (q_j - q0) - d u_j`` of every joint spring
    (:class:`nsmb.model.JointSpring`) to ``out_h``."""
    for s in range(js_dof.shape[0]):
        j = js_dof[s]
        out_h[j] -= js_k[s] * (q[j] - js_q0[s]) + js_d[s] * u[j]


# --------------------------------------------------------------------------- plain calls
def chain_scratch(fm) -> np.ndarray:
    """The (n_max + 1, 8) chain scratch array for ``fm``."""
    return np.zeros((fm.ch_len.shape[1] + 1, 8))


def flat_mass_matrix(fm, q: np.ndarray) -> np.ndarray:
    """``M(q)`` of a flat model (dense)."""
    M = np.zeros((fm.n_u, fm.n_u))
    mass_matrix(fm.rb_off, fm.rb_mass, fm.rb_inertia, fm.ch_off, fm.ch_n, fm.ch_len, fm.ch_com,
                fm.ch_mass, fm.ch_inertia, fm.ch_base, np.ascontiguousarray(q, dtype=float), M,
                chain_scratch(fm))
    return M


def flat_smooth_forces(fm, q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(h(q, u), kv_force)`` of a flat model, actuation excluded."""
    from nsmb.geometry import frames, scratch

    q = np.ascontiguousarray(q, dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    out = np.zeros(fm.n_u)
    kv = np.zeros(fm.kv_kind.shape[0])
    rigid_gravity(fm.rb_off, fm.rb_mass, fm.gravity, out)
    chain_forces(fm.ch_off, fm.ch_n, fm.ch_len, fm.ch_com, fm.ch_mass, fm.ch_base, fm.ch_visc,
                 fm.ch_coul, fm.ch_fofs, fm.ch_smooth, fm.ch_rest, fm.gravity, q, u, out,
                 chain_scratch(fm))
    pose, J = frames(fm, q)
    kv_forces(fm.kv_kind, fm.kv_a, fm.kv_b, fm.kv_pg, fm.kv_k, fm.kv_d, fm.pt_frame,
              fm.pt_local, fm.pt_radius, fm.hp_point, fm.hp_normal, fm.pg, pose, J, u, out, kv,
              np.zeros(fm.n_u), np.zeros(fm.n_u), scratch(fm.n_u))
    spring_forces(fm.sp_a, fm.sp_b, fm.sp_k, fm.sp_d, fm.sp_l0, fm.pt_frame, fm.pt_local,
                  fm.pt_radius, pose, J, u, out, scratch(fm.n_u))
    joint_spring_forces(fm.js_dof, fm.js_k, fm.js_d, fm.js_q0, q, u, out)
    return out, kv
