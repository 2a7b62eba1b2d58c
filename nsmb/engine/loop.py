"""The compiled time-stepping loop: one Moreau step for every family of systems.

See :mod:`nsmb.engine` for the step and the family seam.
"""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np
from numba import njit

from contact.kernels import (
    natural_map_residual_planar_box,
    natural_map_residual_spatial_box,
)
from nsmb.engine.options import (
    CTRL_COMPILED,
    CTRL_PYTHON,
    LAW_CASCADE,
    LAW_FTHIC,
    LAW_NONE,
    METHOD_EXTERNAL,
    METHOD_NONE,
    SCHEME_THETA,
    SOLVER_EXTERNAL,
    STATUS_NONFINITE,
    STATUS_NOT_SPD,
    STATUS_OK,
    STATUS_PROJECTION,
    STATUS_STOPPED,
    STATUS_UNCONVERGED,
    StepControl,
    StepOptions,
    normalized_control,
    normalized_options,
)
from nsmb.engine.rows import (
    active_set,
    all_finite,
    apply_impulses,
    assemble,
    record_normals,
    right_hand_side,
    store_warm,
)
from nsmb.hooks import call_controller, call_solver, call_solver_box

#: the family kernel modules, imported by the first loop of their family (a planar run
#: imports no spatial code), and the sparse path's (:mod:`nsmb.engine.sparse`)
planar: Any = None
spatial: Any = None
sparse: Any = None


def _bind_family(is_spatial: bool, is_sparse: bool = False) -> None:
    module = "nsmb.spatial.step" if is_spatial else "nsmb.stepping"
    globals()["spatial" if is_spatial else "planar"] = importlib.import_module(module)
    if is_sparse:
        globals()["sparse"] = importlib.import_module("nsmb.engine.sparse")


def _make_loop(SPATIAL: bool, LU: bool, PROJ: bool, PY: bool, LAW: int,  # noqa: N803
               SPARSE: int = 0):  # noqa: N803
    """Compile-time specialisation of the loop (see :func:`run_steps`).

    ``SPATIAL``: the family (spatial: free bodies with quaternions, DH chains, welds,
    Coulomb cones; planar: frames, planar chains, pins, Coulomb disks); ``LU``: θ-method
    with state-dependent forces (``M_hat``, LU factors; planar); ``PROJ``: the position
    projection; ``PY``: the ``numba.objmode`` hooks (Python controller / solver); ``LAW``:
    the spatial compiled law (``LAW_NONE``, ``LAW_CASCADE``, ``LAW_FTHIC``); ``SPARSE``: the
    planar model's contact group on the sparse path (:mod:`nsmb.engine.sparse`: ``pw`` is its
    ``SparseWork``; rigid bodies only, no dense rows), 1 for equal disks (their properties
    as scalars), 2 for disks of different size or mass, 0 without a group. All are closure
    constants, so numba prunes the branches a run does not take before typing and their
    kernels (the other family's above all) are neither compiled nor linked. Every
    specialisation executes the same floating-point operations as the others on the paths
    they share.
    """
    EQUAL = SPARSE == 1  # noqa: N806
    SPARSE = SPARSE > 0  # noqa: N806
    _bind_family(SPATIAL, SPARSE)
    PLANAR = not SPATIAL  # noqa: N806 (compile-time constants)
    DENSE = not SPARSE  # noqa: N806 the dense per-step problem (rows, G, its solvers)
    NT = 2 if SPATIAL else 1  # noqa: N806 tangent rows per contact
    SYM = not LU  # noqa: N806 G is symmetric unless M_hat is
    CASCADE = SPATIAL and LAW == LAW_CASCADE  # noqa: N806
    FTHIC = SPATIAL and LAW == LAW_FTHIC  # noqa: N806

    def loop(fm, w, pw, opts, rec, k0, k1, t0, ctrl, kb):
        """One specialisation of :func:`run_steps` (same arguments)."""
        # the options, the actuation and the records by name, once
        h, scheme, theta, solver = opts.h, opts.scheme, opts.theta, opts.solver
        tol, max_iter, max_pivots = opts.tol, opts.max_iter, opts.max_pivots
        beta, gap_tol, proj = opts.beta, opts.gap_tol, opts.proj
        proj_tol, proj_iter, proj_welds = opts.proj_tol, opts.proj_iter, opts.proj_welds
        mode, tau, stop, law = ctrl.mode, ctrl.tau, ctrl.stop, ctrl.law
        Q, U, LN, LT, LB, GAP = rec.Q, rec.U, rec.LN, rec.LT, rec.LB, rec.GAP
        GN, GT, KV, RES, ITS = rec.GN, rec.GT, rec.KV, rec.RES, rec.ITS
        METH, STAT, NACT, PRES, PITS = rec.METH, rec.STAT, rec.NACT, rec.PRES, rec.PITS
        qM, M, L, hv, ufree, kv_f = w.qM, w.M, w.L, w.hv, w.ufree, w.kv_f
        gaps, WN, gB, WB, act = w.gaps, w.WN, w.gB, w.WB, w.act
        Wa, Y, Gbuf, cvec, lam, xi, mu_a = w.Wa, w.Y, w.Gbuf, w.c, w.lam, w.xi, w.mu_a
        warmB, warmN, warmT, blk, mask = w.warmB, w.warmN, w.warmT, w.blk, w.mask
        ct_mu, ct_eN, ct_eT, ct_k, ct_d = fm.ct_mu, fm.ct_eN, fm.ct_eT, fm.ct_k, fm.ct_d
        if SPATIAL:
            WT1, WT2, imp = w.WT1, w.WT2, pw.imp
            FP, FR, FJ = w.FP, w.FR, w.FJ
        else:
            # unpack once: the planar kernels get explicit arrays (cheap calls)
            WT1, WT2, imp = w.WT, w.WT, w.imp
            GNPRE = rec.GNPRE
            fr_kind, fr_owner, fr_link = fm.fr_kind, fm.fr_owner, fm.fr_link
            rb_off, rb_mass, rb_inertia = fm.rb_off, fm.rb_mass, fm.rb_inertia
            ch_off, ch_n, ch_len, ch_com = fm.ch_off, fm.ch_n, fm.ch_len, fm.ch_com
            ch_mass, ch_inertia, ch_base = fm.ch_mass, fm.ch_inertia, fm.ch_base
            pt_frame, pt_local, pt_radius = fm.pt_frame, fm.pt_local, fm.pt_radius
            hp_point, hp_normal = fm.hp_point, fm.hp_normal
            ct_kind, ct_a, ct_b = fm.ct_kind, fm.ct_a, fm.ct_b
            ct_pg, pg = fm.ct_pg, fm.pg
            pin_a, pin_b, ang_a, ang_b = fm.pin_a, fm.pin_b, fm.ang_a, fm.ang_b
            ang_val, gravity = fm.ang_val, fm.gravity
            pose, J, sc, cs, wN, wT = w.pose, w.J, w.sc, w.cs, w.wN, w.wT
            pose2, J2, gN2, WN2, WT2b, gB2, WB2 = (w.pose2, w.J2, w.gN2, w.WN2, w.WT2,
                                                   w.gB2, w.WB2)
            qN = w.qN
            n_ch = ch_off.shape[0]
            n_kv = fm.kv_kind.shape[0]
            n_sp = fm.sp_a.shape[0]
            # prescribed half-plane motion: the boundary at t_M,
            # p(t_M) = p0 + v t_M + a sin(ω t_M + φ), and the contacts' n·ṗ, t·ṗ
            moving = False
            waving = False
            hp_vel, hp_amp, hp_wave = fm.hp_vel, fm.hp_amp, fm.hp_wave
            for i in range(hp_vel.shape[0]):
                if hp_vel[i, 0] != 0.0 or hp_vel[i, 1] != 0.0:
                    moving = True
                if hp_amp[i, 0] != 0.0 or hp_amp[i, 1] != 0.0:
                    moving = True
                    waving = True
            hp_now = hp_point.copy() if moving else hp_point
            # waving planes: the boundary's secant velocities over the step, (p(t_M + h) −
            # p(t_M))/h (to u_E) and (p(t_M) − p(t_M − h))/h (to u_A)
            ct_vN = fm.ct_vN.copy() if waving else fm.ct_vN
            ct_vT = fm.ct_vT.copy() if waving else fm.ct_vT
            ct_vNA = fm.ct_vN.copy() if waving else fm.ct_vN
            ct_vTA = fm.ct_vT.copy() if waving else fm.ct_vT
            n_js = fm.js_dof.shape[0]
            if SPARSE:
                cg_off, cg_pp, cg_pn = fm.cg_off, fm.cg_pp, fm.cg_pn
                if EQUAL:  # one disk's properties, as scalars (nsmb.engine.sparse)
                    cg_bd = (fm.cg_bd[0, 0], fm.cg_bd[0, 1], fm.cg_bd[0, 2], fm.cg_bd[0, 3])
                else:
                    cg_bd = fm.cg_bd
                cg_mu, cg_e, PEN = fm.cg_par[0], fm.cg_par[1], rec.PEN
                omega, aa_start, lemke_max = opts.omega, opts.aa_start, opts.lemke_max
                rb_im, rb_ii = 1.0 / rb_mass, 1.0 / rb_inertia  # once per call, not per step
        # set-valued joint friction: box rows W_F = e_i, bounds h τ_c (the last rows)
        jf_dof, jf_tau, box, warmF, LF = fm.jf_dof, fm.jf_tau, w.box, w.warmF, rec.LF
        nf = jf_dof.shape[0]
        for f in range(nf):
            box[f] = h * jf_tau[f]
        nu = U.shape[1]
        nb = gB.shape[0]
        nc = gaps.shape[0]
        info = np.zeros(3)
        half = 0.5 * h
        theta_scheme = PLANAR and scheme == SCHEME_THETA
        # planar projection: its last kinematics were evaluated at the next midpoint, reused
        # (copied) when that is bit for bit this step's q_M
        reuse = False
        for k in range(k0, k1):
            kk = kb + k
            t_A = t0 + kk * h
            q_A = Q[k]
            u_A = U[k]
            q_E = Q[k + 1]
            u_E = U[k + 1]
            # 1. midpoint q_M, controller (zero-order hold)
            if SPATIAL:
                spatial.advance(fm, q_A, u_A, half, qM)
            else:
                for j in range(nu):
                    qM[j] = q_A[j] + half * u_A[j]
            if PY and mode == CTRL_PYTHON:
                call_controller(kk, t_A + half)
                if stop[0] != 0:
                    STAT[k] = STATUS_STOPPED
                    return k
            elif PLANAR and mode == CTRL_COMPILED:
                planar.eval_law(law, t_A + half, qM, u_A, ctrl.fp, ctrl.ip, tau)
            elif FTHIC:
                # its references are tabulated at t_A + h/2 (row kk)
                big = spatial.fthic_law(kk, qM, u_A, tau, ctrl.data)
                if not big <= ctrl.data.par[2]:
                    STAT[k] = STATUS_STOPPED
                    return k
            # 2. M, h at the midpoint, u_free = u_A + h M^{-1} h_M
            if SPARSE:
                # rigid bodies, M = diag(m, m, I): u_E = u_free = u_A + h (g + M^{-1} tau)
                for i in range(rb_off.shape[0]):
                    o = rb_off[i]
                    u_E[o] = u_A[o] + h * (gravity[0] + tau[o] * rb_im[i])
                    u_E[o + 1] = u_A[o + 1] + h * (gravity[1] + tau[o + 1] * rb_im[i])
                    u_E[o + 2] = u_A[o + 2] + h * (tau[o + 2] * rb_ii[i])
            elif SPATIAL:
                spatial.chain_fk(fm, qM, w.Tbuf, w.qbuf)
                # np.bool_: a plain bool argument, so frames_at / weld_rows compile once (a
                # literal True and a literal False are two numba types)
                spatial.frames_at(fm, qM, w.Tbuf, FP, FR, FJ, np.bool_(True))
                spatial.chain_dynamics(fm, qM, u_A, w.qbuf, w.ubuf, w.Mbuf, w.bbuf, w.fbuf)
                if CASCADE:
                    big = spatial.cascade_law(kk, t_A + half, qM, u_A, warmB, FP, FR, FJ,
                                              w.Mbuf, w.bbuf, tau, ctrl.data)
                    if not big <= ctrl.data.par[2]:
                        STAT[k] = STATUS_STOPPED
                        return k
                spatial.smooth_dynamics(fm, u_A, tau, FP, FJ, M, hv, kv_f, w.Mbuf, w.bbuf,
                                        w.fbuf)
                if not spatial.free_velocity(M, L, hv, u_A, h, blk, ufree):
                    STAT[k] = STATUS_NOT_SPD
                    return k
            else:
                if reuse:
                    for j in range(nu):
                        if qM[j] != qN[j]:
                            reuse = False
                if reuse:
                    pose[:, :] = pose2
                    J[:, :, :] = J2
                else:
                    planar.compute_frames(fr_kind, fr_owner, fr_link, rb_off, ch_off, ch_base,
                                          ch_len, qM, pose, J)
                if n_ch > 0 or k == k0:  # rigid bodies only: M is constant
                    planar.mass_matrix(rb_off, rb_mass, rb_inertia, ch_off, ch_n, ch_len,
                                       ch_com, ch_mass, ch_inertia, ch_base, qM, M, cs)
                if not planar.mass_factor(rb_off, ch_off, ch_n, M, L):
                    STAT[k] = STATUS_NOT_SPD
                    return k
                if LU:
                    if not planar.theta_free_velocity(fm, w, q_A, u_A, tau, h, theta):
                        STAT[k] = STATUS_NOT_SPD
                        return k
                else:
                    planar.rigid_gravity(rb_off, rb_mass, gravity, hv)
                    if n_ch > 0:
                        planar.chain_forces(ch_off, ch_n, ch_len, ch_com, ch_mass, ch_base,
                                            fm.ch_visc, fm.ch_coul, fm.ch_fofs, fm.ch_smooth,
                                            fm.ch_rest, gravity, qM, u_A, hv, cs)
                    if n_kv > 0:
                        planar.kv_forces(fm.kv_kind, fm.kv_a, fm.kv_b, fm.kv_pg, fm.kv_k,
                                         fm.kv_d, pt_frame, pt_local, pt_radius, hp_point,
                                         hp_normal, pg, pose, J, u_A, hv, kv_f, wN, wT, sc)
                    if n_sp > 0:
                        planar.spring_forces(fm.sp_a, fm.sp_b, fm.sp_k, fm.sp_d, fm.sp_l0,
                                             pt_frame, pt_local, pt_radius, pose, J, u_A, hv,
                                             sc)
                    if n_js > 0:
                        planar.joint_spring_forces(fm.js_dof, fm.js_k, fm.js_d, fm.js_q0, qM,
                                                   u_A, hv)
                    for j in range(nu):
                        ufree[j] = h * (hv[j] + tau[j])
                    planar.mass_solve(rb_off, ch_off, ch_n, M, L, ufree)
                for j in range(nu):
                    ufree[j] += u_A[j]
            if DENSE:  # (the sparse path writes u_free into u_E itself)
                for j in range(nu):
                    u_E[j] = ufree[j]
            # 3. rows at q_M: bilateral, contacts, active set by gap prediction
            if SPATIAL:
                if nb > 0:
                    spatial.weld_rows(fm, FP, FR, FJ, gB, WB, np.bool_(True))
                if nc > 0:
                    spatial.contact_rows(fm, FP, FR, FJ, gaps, WN, WT1, WT2)
            elif DENSE:
                if reuse:
                    gaps[:] = gN2
                    WN[:, :] = WN2
                    WT1[:, :] = WT2b
                else:
                    if moving:
                        tm = t_A + half
                        for i in range(hp_now.shape[0]):
                            hp_now[i, 0] = hp_point[i, 0] + hp_vel[i, 0] * tm
                            hp_now[i, 1] = hp_point[i, 1] + hp_vel[i, 1] * tm
                            if waving:
                                sw = np.sin(hp_wave[i, 0] * tm + hp_wave[i, 1])
                                hp_now[i, 0] += hp_amp[i, 0] * sw
                                hp_now[i, 1] += hp_amp[i, 1] * sw
                        if waving:
                            for i in range(ct_kind.shape[0]):
                                if ct_kind[i] == 0:
                                    ib = ct_b[i]
                                    om, ph = hp_wave[ib, 0], hp_wave[ib, 1]
                                    s0 = np.sin(om * tm + ph)
                                    dE = (np.sin(om * (tm + h) + ph) - s0) / h
                                    dA = (s0 - np.sin(om * (tm - h) + ph)) / h
                                    nx, ny = hp_normal[ib, 0], hp_normal[ib, 1]
                                    vx = hp_vel[ib, 0] + hp_amp[ib, 0] * dE
                                    vy = hp_vel[ib, 1] + hp_amp[ib, 1] * dE
                                    ct_vN[i] = nx * vx + ny * vy
                                    ct_vT[i] = -ny * vx + nx * vy
                                    vx = hp_vel[ib, 0] + hp_amp[ib, 0] * dA
                                    vy = hp_vel[ib, 1] + hp_amp[ib, 1] * dA
                                    ct_vNA[i] = nx * vx + ny * vy
                                    ct_vTA[i] = -ny * vx + nx * vy
                    planar.all_contacts(ct_kind, ct_a, ct_b, ct_pg, pt_frame, pt_local,
                                        pt_radius, hp_now, hp_normal, pg, pose, J, gaps,
                                        WN, WT1, sc)
                reuse = False
                if nb > 0:
                    planar.bilateral_kinematics(pt_frame, pt_local, pt_radius, pin_a, pin_b,
                                                ang_a, ang_b, ang_val, pose, J, gB, WB, sc)
            na = 0
            if DENSE:
                na = active_set(gaps, warmN, ct_k, gap_tol, proj, proj_tol, act)
            mc = nb + (1 + NT) * na  # the contact rows; the joint friction rows follow
            m = mc + nf
            meth = METHOD_NONE
            it = 0
            res = 0.0
            st = STATUS_OK
            nact = na
            if SPARSE:
                # 3.-5. the group: broad phase at q_M, sparse NSGS, u_E (docs: engine.sparse)
                nact, pen, it, res, st, meth = sparse.step(
                    cg_off, cg_bd, cg_pp, cg_pn, cg_mu, cg_e, pw, qM, u_A, u_E, gap_tol, tol,
                    max_iter, omega, aa_start, lemke_max)
                PEN[k] = pen
            if DENSE and m > 0:
                # 4.-5. the per-step problem xi = G Lambda + c, rows [bilateral, normals,
                # tangents, joint friction]
                assemble(WB, WN, WT1, WT2, NT, act, na, nb, ct_mu, Wa, mu_a)
                for f in range(nf):
                    for j in range(nu):
                        Wa[mc + f, j] = 0.0
                    Wa[mc + f, jf_dof[f]] = 1.0
                if SPATIAL:
                    spatial.solve_rows(L, Wa, Y, m, blk, mask)
                    G = spatial.delassus_blocks(Wa, Y, Gbuf, m, blk, mask)
                else:
                    for r in range(m):
                        for j in range(nu):
                            Y[r, j] = Wa[r, j]
                        if LU:
                            planar.lu_solve(w.Mhat, w.piv, Y[r])
                        else:
                            planar.mass_solve(rb_off, ch_off, ch_n, M, L, Y[r])
                    G = planar.delassus(Wa, Y, Gbuf, m, nu, SYM)
                right_hand_side(Wa, ufree, u_A, G, mc, nb, na, NT, act, gB, gaps, ct_k, ct_d,
                                ct_eN, ct_eT, beta, h, theta, theta_scheme, proj, imp, warmB,
                                warmN, warmT, cvec, lam)
                if PLANAR:
                    if moving:
                        # the relative velocity γ = W^T u − v of the contacts on moving planes
                        for a in range(na):
                            i = act[a]
                            if ct_kind[i] == 0 and waving:
                                # c = (W^T u_free − v_E) + e (W^T u_A − v_A)
                                if ct_k[i] < np.inf:
                                    cvec[nb + a] -= ct_vN[i]
                                else:
                                    cvec[nb + a] -= ct_vN[i] + ct_eN[i] * ct_vNA[i]
                                cvec[nb + na + a] -= ct_vT[i] + ct_eT[i] * ct_vTA[i]
                            elif ct_kind[i] == 0:
                                if ct_k[i] < np.inf:
                                    cvec[nb + a] -= ct_vN[i]
                                else:
                                    cvec[nb + a] -= (1.0 + ct_eN[i]) * ct_vN[i]
                                cvec[nb + na + a] -= (1.0 + ct_eT[i]) * ct_vT[i]
                # joint friction: ξ_F = u_E[i] = u_free[i] + (M⁻¹ W Λ)[i], c_F = u_free[i]
                for f in range(nf):
                    cvec[mc + f] = ufree[jf_dof[f]]
                    lam[mc + f] = warmF[f]
                c = cvec[:m]
                mu = mu_a[:na]
                lm = lam[:m]
                xm = xi[:m]
                if PY and solver >= SOLVER_EXTERNAL:
                    if nf > 0:
                        call_solver_box(kk, G, c, mu, nb, box, lm, xm, info)
                    else:
                        call_solver(kk, G, c, mu, nb, lm, xm, info)
                    meth = METHOD_EXTERNAL
                    it = int(info[0])
                    st = int(info[1])
                    if SPATIAL:
                        # box is empty without joint friction rows: the plain residual
                        res = natural_map_residual_spatial_box(G, c, mu, nb, box, lm, xm)
                    else:
                        res = natural_map_residual_planar_box(G, c, mu, nb, box, lm, xm)
                    if st == 0 and not res <= max(tol, 1e-8):
                        st = STATUS_UNCONVERGED
                elif SPATIAL:
                    meth, it, res, st = spatial.solve_problem(G, c, mu, nb, na, box, lm, xm,
                                                              solver, tol, max_iter, w.Lbuf,
                                                              warmB)
                else:
                    meth, it, res, st = planar.solve_problem(G, c, mu, nb, box, lm,
                                                             w.lam2[:m], xm, solver, tol,
                                                             max_iter, max_pivots)
                # u_E = u_free + M^{-1} W Lambda
                apply_impulses(lam, Y, m, blk, mask, u_E)
            # 6. end of step
            if SPATIAL:
                spatial.advance(fm, qM, u_E, half, q_E)
            elif theta_scheme:
                for j in range(nu):
                    q_E[j] = q_A[j] + h * ((1.0 - theta) * u_A[j] + theta * u_E[j])
            else:
                for j in range(nu):
                    q_E[j] = qM[j] + half * u_E[j]
            # warm starts and records
            store_warm(lam, act, na, nb, NT, warmB, warmN, warmT)
            for f in range(nf):
                warmF[f] = lam[mc + f]
                LF[k, f] = warmF[f]
            METH[k] = meth
            ITS[k] = it
            RES[k] = res
            STAT[k] = st
            NACT[k] = nact
            record_normals(k, warmB, warmN, gaps, WN, u_E, kv_f, LB, LN, GAP, GN, KV)
            if SPATIAL:
                spatial.record_tangents(k, warmT, WT1, WT2, u_E, LT, GT)
            else:
                planar.record_tangents(k, warmT, WT1, WN, u_A, u_E, LT, GT, GNPRE)
            finite = all_finite(q_E, u_E)
            if SPARSE and st == STATUS_NONFINITE:
                finite = False
            if PROJ and finite:
                if SPATIAL:
                    n_p, p_it, p_res = spatial.project(fm, w, pw, q_E, u_E, half, na, nb, lam,
                                                       proj_tol, proj_iter, proj_welds)
                else:
                    n_p, p_it, p_res = planar.project(
                        fr_kind, fr_owner, fr_link, rb_off, ch_off, ch_n, ch_base, ch_len,
                        ct_kind, ct_a, ct_b, ct_pg, ct_k, pt_frame, pt_local, pt_radius,
                        hp_point, hp_normal, pg, pin_a, pin_b, ang_a, ang_b, ang_val, M, L,
                        pose2, J2, gN2, WN2, WT2b, gB2, WB2, sc, act, w.prow, w.Wp, w.Yp, w.Gp,
                        w.cp, w.Pp, w.wp, w.Pacc, w.gp, qN, q_E, u_E, half, na, nb, lam, imp,
                        proj_tol, proj_iter)
                    reuse = n_p > 0
                PRES[k] = p_res
                PITS[k] = p_it
                if n_p > 0 and not p_res <= proj_tol and st == STATUS_OK:
                    STAT[k] = STATUS_PROJECTION
                finite = all_finite(q_E, u_E)
            if SPATIAL and nb > 0:
                # closure drift at q_E (positions only, no Jacobians)
                spatial.chain_fk(fm, q_E, w.Tbuf, w.qbuf)
                spatial.frames_at(fm, q_E, w.Tbuf, FP, FR, FJ, np.bool_(False))
                spatial.weld_rows(fm, FP, FR, FJ, w.gE, WB, np.bool_(False))
                dp, dr = spatial.weld_error(w.gE, nb // 6)
                rec.DRIFT[k, 0] = dp
                rec.DRIFT[k, 1] = dr
            if not finite:
                STAT[k] = STATUS_NONFINITE
                return k + 1
        return k1

    # one numba cache index per family: loading an index unpickles the argument types of every
    # specialisation in it, which would import the other family's modules
    # (and one for the sparse path, whose work type lives in nsmb.engine.sparse)
    loop.__qualname__ = f"{'spatial' if SPATIAL else 'sparse' if SPARSE else 'planar'}_loop"
    return njit(cache=True)(loop)


_LOOPS: dict[tuple[bool, bool, bool, bool, int, int], object] = {}


def loop_key(spatial: bool, opts: StepOptions, ctrl: StepControl, sparse: int = 0
             ) -> tuple[bool, bool, bool, bool, int, int]:
    """The specialisation ``(SPATIAL, LU, PROJ, PY, LAW, SPARSE)`` of the loop a run with
    these settings uses (``sparse``: a planar model's contact group, 1 of equal disks, 2 of
    unequal ones, 0 none)."""
    lu = bool(not spatial and opts.scheme == SCHEME_THETA and opts.stdep)
    py = bool(ctrl.mode == CTRL_PYTHON or opts.solver >= SOLVER_EXTERNAL)
    law = int(ctrl.law) if spatial and ctrl.mode == CTRL_COMPILED else LAW_NONE
    return bool(spatial), lu, bool(opts.proj), py, law, 0 if spatial else int(sparse)


def compiled_loop(key: tuple[bool, bool, bool, bool, int, int]):
    """The numba dispatcher of specialisation ``key`` (created on first use, compiled on its
    first call or loaded from numba's cache)."""
    loop = _LOOPS.get(key)
    if loop is None:
        loop = _LOOPS[key] = _make_loop(*key)
    return loop


#: the ``pw`` argument of a family without projection work arrays (never read)
_NO_WORK = np.zeros(1)
#: ``rec.LF`` of a planar run without joint friction rows (never written)
_NO_LF = np.zeros((1, 0))
#: ``rec.PEN`` of a run without a contact group (never written)
_NO_PEN = np.zeros(1)


def run_steps(fm: Any, w: Any, opts: StepOptions, rec: Any, k0: int, k1: int, t0: float,
              ctrl: StepControl, kb: int = 0, pw: Any = None) -> int:
    """Integrate steps ``k0 .. k1-1`` in place; returns the index of the last state written.

    Parameters
    ----------
    fm
        The flat model (:meth:`nsmb.model.Model.flatten`,
        :meth:`nsmb.spatial.SpatialModel.flatten`).
    w
        Its work arrays (:func:`nsmb.stepping.make_work`, :func:`nsmb.spatial.step.make_work`);
        their type names the family.
    opts
        The run's step settings; each value is converted to its field's type.
    rec
        The states and per-step records (the family's ``Records``), written in place:
        ``rec.Q[k0], rec.U[k0]`` is the start state, steps ``k0 .. k1-1`` write rows
        ``k0 + 1 .. k1`` of ``Q``, ``U`` and rows ``k0 .. k1-1`` of the per-step arrays.
    k0, k1
        The rows of the steps to take.
    t0
        Time of row ``-kb`` (s): ``Q[k], U[k]`` is the state at ``t0 + (kb + k) h``.
    ctrl
        The actuation: a Python controller, a compiled law or a fixed ``tau``.
    kb
        Offset of the rows in the run (``kb`` > 0: the arrays hold a window of a longer run,
        e.g. one batch of a run that stores every N-th state); the hooks and the compiled
        law get step ``kb + k``.
    pw
        The spatial projection's work arrays (:func:`nsmb.spatial.projection.make_proj_work`;
        placeholders when ``opts.proj`` is False); for a planar model with a contact group
        its sparse work (:func:`nsmb.engine.sparse.make_sparse_work`); None otherwise.

    Returns
    -------
    int
        ``k1``, or the row the run stopped at: ``k`` when the controller or the law stopped
        it or the mass matrix is not SPD, ``k + 1`` on a non-finite state (``rec.STAT`` tells
        which).

    Notes
    -----
    The specialisation (:func:`loop_key`) follows from the family, the model's contact
    group and the settings.
    """
    opts, ctrl = normalized_options(opts), normalized_control(ctrl)
    spatial = bool(type(w).SPATIAL)
    sparse = 0 if spatial or fm.cg_off.shape[0] == 0 else 1 + bool(np.any(fm.cg_bd != fm.cg_bd[0]))
    key = loop_key(spatial, opts, ctrl, sparse)
    if sparse:
        _check_sparse(pw, opts, rec)
    elif rec.PEN is None:
        rec = rec._replace(PEN=_NO_PEN)
    if rec.LF is None:
        if fm.jf_dof.shape[0]:
            raise ValueError(f"rec.LF must be an array of shape ({rec.STAT.shape[0]}, "
                             f"{fm.jf_dof.shape[0]}) for a model with joint friction rows; "
                             "got None")
        rec = rec._replace(LF=_NO_LF)
    return compiled_loop(key)(fm, w, _NO_WORK if pw is None else pw, opts, rec, int(k0),
                              int(k1), float(t0), ctrl, int(kb))


def _check_sparse(pw: Any, opts: StepOptions, rec: Any) -> None:
    """``ValueError`` for a contact group run without its work or records, or with a setting
    the sparse path does not have."""
    sw = type(pw).__name__ == "SparseWork"
    for ok, what, got in (
            (sw, "pw must be its SparseWork (make_sparse_work)", type(pw).__name__),
            (not opts.proj, "opts.proj must be False", opts.proj),
            (not sw or opts.gap_tol <= pw.gf[3], "opts.gap_tol must be <= the work's",
             opts.gap_tol),
            (opts.solver < SOLVER_EXTERNAL, "opts.solver must be compiled", opts.solver),
            (rec.PEN is not None and rec.PEN.shape == rec.STAT.shape,
             f"rec.PEN must have shape {rec.STAT.shape}", rec.PEN)):
        if not ok:
            raise ValueError(f"{what} for a model with a contact group, got {got!r}")
