"""The blocks of the Moreau step every family shares (numba, in place, no allocation).

The per-step problem ``ξ = G Λ + c`` (thesis (3.39)–(3.41) eliminated for the impulses) has
its unknowns ordered ``[bilateral, normals, tangents]``: ``nb`` bilateral rows, one normal
row per active contact, and ``nt`` tangent rows per active contact (``nt = 1``: planar
Coulomb disk; ``nt = 2``: spatial Coulomb cone). These kernels assemble its rows, its
right-hand side with the contact laws, apply its impulses, keep the warm starts and write
the per-step records; the family kernels (:mod:`nsmb.stepping`, :mod:`nsmb.spatial.step`)
supply the kinematics, the dynamics, the Delassus matrix and the compiled solvers.

They are inlined into the loop at numba's IR level (``inline="always"``), so the family's
closure constants (``nt`` above all) fold into them: as separately compiled calls the
bouncing ball's step took 1.02 µs against 0.85 µs inlined, the non-fixed grasp's 3.36 against
3.14 µs (best of 9, ``python benchmarks/bench_scenes.py --against OTHER_CHECKOUT --only
bouncing-ball nonfixed-grasp --repeat 9``, load 2.7–2.9), with the same bits.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def active_set(gaps, warmN, ct_k, gap_tol, proj, proj_tol, act):
    """Indices of the active contacts into ``act``, their number returned.

    A contact is active at ``q_M`` when ``g_N(q_M) <= gap_tol`` (gap prediction); with the
    position projection (``proj``) a rigid contact loaded in the previous step
    (``warmN > 0``) also stays active while ``g_N(q_M) <= proj_tol``.
    """
    # an int64 from the start: a literal 0 would type the callers' uses of the count as
    # Literal[int](0) first, compiling the kernels it is passed to twice
    na = np.int64(0)
    for i in range(gaps.shape[0]):
        if gaps[i] <= gap_tol or (proj and warmN[i] > 0.0 and gaps[i] <= proj_tol
                                  and ct_k[i] == np.inf):
            act[na] = i
            na += 1
    return na


@njit(cache=True, inline="always")
def assemble(WB, WN, WT1, WT2, nt, act, na, nb, ct_mu, Wa, mu_a):
    """The rows ``W^T`` of the step problem into ``Wa``: ``[W_B; W_N; W_T]`` of the ``na``
    active contacts ``act``, tangents ``nt`` per contact (``WT2`` read when ``nt == 2``);
    their friction coefficients into ``mu_a``."""
    nu = Wa.shape[1]
    for r in range(nb):
        for j in range(nu):
            Wa[r, j] = WB[r, j]
    for a in range(na):
        i = act[a]
        t = nb + na + nt * a
        for j in range(nu):
            Wa[nb + a, j] = WN[i, j]
            Wa[t, j] = WT1[i, j]
            if nt == 2:
                Wa[t + 1, j] = WT2[i, j]
        mu_a[a] = ct_mu[i]


@njit(cache=True, inline="always")
def right_hand_side(Wa, ufree, u_A, G, m, nb, na, nt, act, gB, gaps, ct_k, ct_d, ct_eN, ct_eT,
                    beta, h, theta, theta_scheme, proj, imp, warmB, warmN, warmT, c, lam):
    """``c`` of ``ξ = G Λ + c`` with the contact laws, and the warm start ``lam``.

    Row by row, with ``v_f = W^T u_free`` and ``v_A = W^T u_A``:

    * bilateral: ``c_B = v_f + β g_B(q_M)/(h/2)`` (the predicted ``g_B(q_E) = 0``), with the
      θ-method ``c_B = v_f + β (g_B + h(1/2 − θ) v_A)/(θ h)``;
    * rigid normal, Newton's impact law (D.26): ``c_N = v_f + e_N v_A``; with the position
      projection (``proj``) Newton's law acts on resolvable impacts only, approaching faster
      than one step's free-flight change ``|v_f − v_A|`` (``imp[i] = 1`` then), the slower
      ones close inelastically and are held by the projection;
    * compliant normal (finite ``k``, Kelvin–Voigt (3.119) at the step's end):
      ``Λ_N ≥ 0 ⊥ ξ_N + Λ_N/(h s) + k g̃/s ≥ 0``, ``s = d + θ h k``, ``g̃ = g_N(q_M) + h(1/2 − θ)
      v_A`` (midpoint: ``θ = 1/2``, ``g̃ = g_N(q_M)``), i.e. ``G_NN += 1/(h s)``;
    * tangent: ``c_T = v_f + e_T v_A``.

    ``G`` is changed on the compliant rows' diagonal.
    """
    nu = Wa.shape[1]
    half = 0.5 * h
    for r in range(m):
        vf = 0.0
        va = 0.0
        for j in range(nu):
            vf += Wa[r, j] * ufree[j]
            va += Wa[r, j] * u_A[j]
        if r < nb:
            # drift correction: predicted g_B(q_E) ~ g_B(q_M) + W_B (q_E - q_M) = 0
            if theta_scheme:
                c[r] = vf + beta * (gB[r] + h * (0.5 - theta) * va) / (theta * h)
            else:
                c[r] = vf + beta * gB[r] / half
            lam[r] = warmB[r]
        elif r < nb + na:
            i = act[r - nb]
            kc = ct_k[i]
            if kc < np.inf:
                # Lambda_N = h max(0, f_E), f_E = -k g_N(q_E) - d xi_N with
                # g_N(q_E) ~ g_tilde + theta h xi_N
                if theta_scheme:
                    s_c = ct_d[i] + theta * h * kc
                    c[r] = vf + kc * (gaps[i] + h * (0.5 - theta) * va) / s_c
                else:
                    s_c = ct_d[i] + half * kc
                    c[r] = vf + kc * gaps[i] / s_c
                G[r, r] += 1.0 / (h * s_c)
            elif proj:
                e_i = ct_eN[i] if va < -abs(vf - va) else 0.0
                imp[i] = 1 if e_i > 0.0 else 0
                c[r] = vf + e_i * va
            else:
                c[r] = vf + ct_eN[i] * va
            lam[r] = warmN[i]
        else:
            a = (r - nb - na) // nt
            i = act[a]
            c[r] = vf + ct_eT[i] * va
            lam[r] = warmT[i, (r - nb - na) % nt]


@njit(cache=True, inline="always")
def apply_impulses(lam, Y, m, blk, mask, u_E):
    """``u_E += M⁻¹ W Λ`` with the rows ``Y = M⁻¹ W`` (column blocks ``blk`` of the block
    diagonal ``M``; a row touches block ``b`` when bit ``b`` of ``mask[r]`` is set)."""
    for r in range(m):
        lr = lam[r]
        if lr != 0.0:
            for b in range(blk.shape[0]):
                if mask[r] & (1 << b):
                    for j in range(blk[b, 0], blk[b, 1]):
                        u_E[j] += lr * Y[r, j]


@njit(cache=True, inline="always")
def store_warm(lam, act, na, nb, nt, warmB, warmN, warmT):
    """The step's impulses per constraint and contact (0 on inactive contacts): the next
    step's warm start and what the controller's sensors read."""
    for i in range(warmN.shape[0]):
        warmN[i] = 0.0
        for s in range(nt):
            warmT[i, s] = 0.0
    for r in range(nb):
        warmB[r] = lam[r]
    for a in range(na):
        i = act[a]
        warmN[i] = lam[nb + a]
        for s in range(nt):
            warmT[i, s] = lam[nb + na + nt * a + s]


@njit(cache=True, inline="always")
def record_normals(k, warmB, warmN, gaps, WN, u_E, kv_f, LB, LN, GAP, GN, KV):
    """Row ``k`` of the records every family writes: ``Λ_B``, ``Λ_N``, ``g_N(q_M)``,
    ``γ_N,E = W_N^T u_E`` and the Kelvin–Voigt forces."""
    for r in range(warmB.shape[0]):
        LB[k, r] = warmB[r]
    for i in range(warmN.shape[0]):
        LN[k, i] = warmN[i]
        GAP[k, i] = gaps[i]
        gn = 0.0
        for j in range(u_E.shape[0]):
            gn += WN[i, j] * u_E[j]
        GN[k, i] = gn
    for i in range(kv_f.shape[0]):
        KV[k, i] = kv_f[i]


@njit(cache=True, inline="always")
def all_finite(q, u):
    """True when every entry of ``q`` and ``u`` is finite."""
    for j in range(q.shape[0]):
        if not np.isfinite(q[j]):
            return False
    for j in range(u.shape[0]):
        if not np.isfinite(u[j]):
            return False
    return True
