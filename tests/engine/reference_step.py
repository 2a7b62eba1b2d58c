"""Plain-numpy reference of the Moreau midpoint step, for the tests.

Independent of the compiled path in :mod:`nsmb.stepping`: positions of contact features are
computed from the model objects with numpy, the force directions ``W_N``, ``W_T`` are central
finite differences of contact-point positions (not the analytic Jacobians), chain dynamics come
from :class:`nsmb.robots.planar.PlanarChain` methods, and the per-step problem is solved by
:func:`contact.solve`. Slow (Python per step); use it on short runs only.
"""

from __future__ import annotations

import math

import numpy as np

from nsmb.model import (
    Box,
    ChainBody,
    Contact,
    Disk,
    FixedCircle,
    HalfPlane,
    Model,
    Pin,
    RigidBody,
    Segment,
    State,
    Weld,
)


def _rot(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def _frame(model: Model, name: str, q: np.ndarray) -> tuple[np.ndarray, float]:
    """Origin and angle of a body's frame (chain: last link, origin at the last joint)."""
    if name == "world":
        return np.zeros(2), 0.0
    b = model.body(name)
    qs = q[model.body_slice(name)]
    if isinstance(b, RigidBody):
        return qs[:2].copy(), float(qs[2])
    phis = np.cumsum(qs)
    L = np.asarray(b.chain.lengths, float)
    p = np.asarray(b.chain.base, float).copy()
    for i in range(b.n_dof - 1):
        p = p + L[i] * np.array([math.cos(phis[i]), math.sin(phis[i])])
    return p, float(phis[-1])


def _features(model: Model, name: str) -> list[tuple[np.ndarray, float]]:
    b = model.body(name)
    if isinstance(b, RigidBody):
        sh = b.shape
        if isinstance(sh, Disk):
            return [(np.zeros(2), sh.radius)]
        if isinstance(sh, Box):
            a, c = sh.half_width, sh.half_height
            return [(np.array(v), 0.0) for v in ((-a, -c), (a, -c), (a, c), (-a, c))]
        if isinstance(sh, Segment):
            return [(np.array((-sh.half_length, 0.0)), sh.radius),
                    (np.array((sh.half_length, 0.0)), sh.radius)]
        return []
    L = np.asarray(b.chain.lengths, float)
    tip = np.array(b.tip_offset) if b.tip_offset is not None else np.array([L[-1], 0.0])
    return [(tip, b.tip_radius)]


def _point(model: Model, name: str, local: np.ndarray, q: np.ndarray) -> np.ndarray:
    o, phi = _frame(model, name, q)
    return o + _rot(phi) @ local


def contact_points(model: Model) -> list[tuple]:
    """Expanded contact list: ``(contact, a_name, a_local, r_a, b_obj_or_name, b_local, r_b)``."""
    out = []
    obst = {o.name: o for o in model.obstacles}
    for c in model.contacts:
        for loc, ra in _features(model, c.a):
            if c.b in obst:
                o = obst[c.b]
                out.append((c, c.a, loc, ra, o, None, o.radius if isinstance(o, FixedCircle)
                            else 0.0))
            else:
                (locb, rb), = _features(model, c.b)
                out.append((c, c.a, loc, ra, c.b, locb, rb))
    return out


def _gap_normal(model, item, q):
    c, a, la, ra, b, lb, rb = item
    pa = _point(model, a, la, q)
    if isinstance(b, HalfPlane):
        n = np.array(b.normal)
        return float(n @ (pa - np.array(b.point)) - ra), n, pa, None
    pb = np.array(b.center) if isinstance(b, FixedCircle) else _point(model, b, lb, q)
    d = pa - pb
    n = d / np.linalg.norm(d)
    return float(np.linalg.norm(d) - ra - rb), n, pa, pb


def _contact_velocity_rows(model, item, q, eps=1e-7):
    """``w_N``, ``w_T`` by central differences of the contact points' positions (both bodies),
    plus the rolling terms ``-r J_omega`` from the frame angles."""
    c, a, la, ra, b, lb, rb = item
    g, n, _, _ = _gap_normal(model, item, q)
    t = np.array([-n[1], n[0]])
    nu = q.size
    wN = np.zeros(nu)
    wT = np.zeros(nu)
    for k in range(nu):
        dq = np.zeros(nu)
        dq[k] = eps
        va = (_point(model, a, la, q + dq) - _point(model, a, la, q - dq)) / (2 * eps)
        oa = (_frame(model, a, q + dq)[1] - _frame(model, a, q - dq)[1]) / (2 * eps)
        if isinstance(b, HalfPlane | FixedCircle):
            vb, ob = np.zeros(2), 0.0
        else:
            vb = (_point(model, b, lb, q + dq) - _point(model, b, lb, q - dq)) / (2 * eps)
            ob = (_frame(model, b, q + dq)[1] - _frame(model, b, q - dq)[1]) / (2 * eps)
        wN[k] = n @ (va - vb)
        wT[k] = t @ (va - vb) - ra * oa - rb * ob
    return g, wN, wT


def _bilateral_rows(model, q, eps=1e-7):
    rows, gs = [], []
    for con in model.constraints:
        def gfun(qq, con=con):
            pa = _point(model, con.a, np.array(con.a_point), qq) if con.a != "world" \
                else np.array(con.a_point)
            pb = _point(model, con.b, np.array(con.b_point), qq) if con.b != "world" \
                else np.array(con.b_point)
            out = list(pa - pb)
            if isinstance(con, Weld):
                out.append(_frame(model, con.a, qq)[1] - _frame(model, con.b, qq)[1] - con.angle)
            return np.array(out)
        g0 = gfun(q)
        Jb = np.zeros((g0.size, q.size))
        for k in range(q.size):
            dq = np.zeros(q.size)
            dq[k] = eps
            Jb[:, k] = (gfun(q + dq) - gfun(q - dq)) / (2 * eps)
        rows.append(Jb)
        gs.append(g0)
    if not rows:
        return np.zeros(0), np.zeros((0, q.size))
    return np.concatenate(gs), np.vstack(rows)


def mass_and_forces(model: Model, q: np.ndarray, u: np.ndarray):
    """``M(q)`` and ``h(q, u)`` (gravity, chain Coriolis/gravity/friction); no Kelvin–Voigt."""
    nu = q.size
    M = np.zeros((nu, nu))
    hvec = np.zeros(nu)
    g = np.array(model.gravity)
    for b in model.bodies:
        s = model.body_slice(b.name)
        if isinstance(b, RigidBody):
            M[s, s] = np.diag([b.mass, b.mass, b.inertia])
            hvec[s] = [b.mass * g[0], b.mass * g[1], 0.0]
        elif isinstance(b, ChainBody):
            M[s, s] = b.chain.mass_matrix(q[s])
            hvec[s] = -b.chain.bias(q[s], u[s]) - b.chain.friction_torque(u[s])
    return M, hvec


def _mixed_lcp_enumerate(G: np.ndarray, c: np.ndarray, n_eq: int) -> np.ndarray:
    """Exact solution of ``w = G P + c``, ``w_i = 0`` (i < n_eq, ``P_i`` free),
    ``0 ≤ P_i ⊥ w_i ≥ 0`` (other rows), by enumerating the active sets of the inequality rows
    (the reference's independent check of :func:`nsmb.projection.mixed_lcp_pgs`)."""
    m = c.size
    ineq = list(range(n_eq, m))
    best = None
    for mask in range(1 << len(ineq)):
        rows = list(range(n_eq)) + [ineq[b] for b in range(len(ineq)) if mask >> b & 1]
        P = np.zeros(m)
        if rows:
            sub = G[np.ix_(rows, rows)]
            P[rows] = np.linalg.lstsq(sub, -c[rows], rcond=None)[0]
        w = G @ P + c
        viol = max([0.0] + [abs(w[i]) for i in rows] + [-P[i] for i in rows if i >= n_eq]
                   + [-w[i] for i in ineq if i not in rows])
        if best is None or viol < best[0]:
            best = (viol, P)
        if viol <= 1e-15 * max(1.0, float(np.abs(c).max())):
            break
    return best[1]


def reference_projection(model: Model, q_E: np.ndarray, u_E: np.ndarray, h: float,
                         M: np.ndarray, loaded: list[int], other: list[int], *,
                         tol: float = 1e-10, max_iter: int = 5) -> tuple[np.ndarray, float, int]:
    """Position projection of :mod:`nsmb.projection` in plain numpy.

    Moves ``q_E`` along ``M^{-1} W`` so that at ``q_E + h/2 u_E`` the contacts ``loaded`` have
    ``g = 0`` and ``other`` have ``g ≥ 0``, with
    finite-difference ``W_N`` and an enumerated mixed LCP per Newton iteration; bilateral
    rows held, ``W_B^T Δq = 0``.
    Returns ``(q_E, residual, corrections)``.
    """
    items = contact_points(model)
    rows = list(loaded) + list(other)
    q = np.array(q_E, float)
    P_tot = np.zeros(len(rows))
    res, it = 0.0, 0
    if not rows:
        return q, res, it
    for it in range(max_iter + 1):
        qN = q + 0.5 * h * u_E
        kin = [_contact_velocity_rows(model, items[i], qN) for i in rows]
        g = np.array([k[0] for k in kin])
        res = max(abs(g[a]) if a < len(loaded) or P_tot[a] > 0.0 else max(0.0, -g[a])
                  for a in range(len(rows)))
        if res <= tol or it == max_iter:
            break
        _, WB = _bilateral_rows(model, qN)
        W = np.vstack([WB, np.array([k[1] for k in kin])]).T
        G = W.T @ np.linalg.solve(M, W)
        nb = WB.shape[0]
        P = _mixed_lcp_enumerate(G, np.concatenate([np.zeros(nb), g]), nb + len(loaded))
        q = q + np.linalg.solve(M, W @ P)
        P_tot += P[nb:]
    return q, float(res), it


def reference_step(model: Model, q_A: np.ndarray, u_A: np.ndarray, h: float,
                   tau: np.ndarray | None = None, *, tol: float = 1e-12, gap_tol: float = 1e-9,
                   beta: float = 0.5, projection: bool = False, projection_tol: float = 1e-10,
                   loaded: np.ndarray | None = None, friction_out: list | None = None):
    """One Moreau midpoint step. Returns ``(q_E, u_E, Lambda_N, Lambda_T, gaps)``.

    Set-valued joint friction (``ChainBody.joint_coulomb``): one box row ``e_i`` per joint
    with ``τ_c > 0``, after the contact rows, bound ``h τ_c``; its impulses are appended to
    ``friction_out`` (a list) when given.

    ``projection``: the position projection of :mod:`nsmb.projection` after the step
    (:func:`reference_projection`; equality rows for the loaded contacts that are not a
    rebounding impact, restitution on resolvable impacts only, as in the compiled loop);
    ``loaded`` (bool per contact: ``Λ_N > 0`` in the previous
    step) keeps a contact active while ``g_N(q_M) ≤ projection_tol``. ``beta``: the bilateral
    rows' drift gain, default that of :func:`nsmb.simulate.simulate` (``BILATERAL_BETA``).
    """
    import contact

    if model.compliant:
        raise ValueError("the reference step does not model Kelvin–Voigt contacts")
    q_A = np.asarray(q_A, float)
    u_A = np.asarray(u_A, float)
    tau = np.zeros_like(u_A) if tau is None else np.asarray(tau, float)
    q_M = q_A + 0.5 * h * u_A
    M, hvec = mass_and_forces(model, q_M, u_A)
    u_free = u_A + np.linalg.solve(M, h * (hvec + tau))
    items = contact_points(model)
    rows = [_contact_velocity_rows(model, it, q_M) for it in items]
    gaps = np.array([r[0] for r in rows])
    keep = np.zeros(len(items), bool) if loaded is None or not projection \
        else np.asarray(loaded, bool)
    act = [i for i, g in enumerate(gaps) if g <= gap_tol
           or (keep[i] and g <= projection_tol and not items[i][0].compliant)]
    gB, WB = _bilateral_rows(model, q_M)
    nb = gB.size
    jf_rows, jf_box = [], []
    off = 0
    for b in model.bodies:
        for j, tc in enumerate(getattr(b, "joint_coulomb", None) or ()):
            if tc > 0.0:
                jf_rows.append(np.eye(q_A.size)[off + j])
                jf_box.append(h * tc)
        off += b.n_dof
    nf = len(jf_rows)
    LF = np.zeros(nf)
    LN = np.zeros(len(items))
    LT = np.zeros(len(items))
    imp = np.zeros(len(act), bool)
    if not act and nb == 0 and nf == 0:
        u_E = u_free
    else:
        W = np.vstack([WB] + [np.array([rows[i][1] for i in act]).reshape(-1, q_A.size),
                              np.array([rows[i][2] for i in act]).reshape(-1, q_A.size),
                              np.array(jf_rows).reshape(-1, q_A.size)]).T
        eN = np.array([items[i][0].e_N for i in act])
        eT = np.array([items[i][0].e_T for i in act])
        E = np.concatenate([np.zeros(nb), eN, eT, np.zeros(nf)])
        G = W.T @ np.linalg.solve(M, W)
        if projection:   # Newton's law on resolvable impacts only (see nsmb.stepping)
            vf, va = W.T @ u_free, W.T @ u_A
            imp = (va[nb:nb + len(act)] < -np.abs(vf - va)[nb:nb + len(act)]) & (eN > 0)
            E[nb:nb + len(act)] = np.where(imp, eN, 0.0)
        c = W.T @ u_free + E * (W.T @ u_A)
        c[:nb] += beta * gB / (0.5 * h)
        for a, i in enumerate(act):  # compliant (Kelvin–Voigt) normal rows, see Contact
            ct = items[i][0]
            if ct.compliant:
                s_c = ct.d + 0.5 * h * ct.k
                G[nb + a, nb + a] += 1.0 / (h * s_c)
                c[nb + a] += ct.k * gaps[i] / s_c
        mu = np.array([items[i][0].mu for i in act])
        prob = contact.ContactProblem.planar(0.5 * (G + G.T), c, mu, n_bilateral=nb,
                                             box_bound=np.array(jf_box))
        sol = contact.solve(prob, method="lemke", tol=tol, tol_kind="absolute")
        if not (sol.success and sol.residual <= 1e-9):
            sol = contact.solve(prob, method="prox", tol=tol, max_iter=100_000,
                                tol_kind="absolute")
        if not (sol.success and sol.residual <= 1e-9):
            raise RuntimeError(f"reference step: no solver converged ({sol.message})")
        lam = sol.impulse
        u_E = u_free + np.linalg.solve(M, W @ lam)
        na = len(act)
        LN[act] = lam[nb:nb + na]
        LT[act] = lam[nb + na:nb + 2 * na]
        LF = lam[nb + 2 * na:]
    if friction_out is not None:
        friction_out.append(LF)
    q_E = q_M + 0.5 * h * u_E
    if projection:
        rigid = [i for i in act if not items[i][0].compliant]
        # closed: loaded and not a rebounding impact (that one only gets the push-out row)
        rebound = {i for a, i in enumerate(act) if imp[a]}
        closed = [i for i in rigid if LN[i] > 0 and i not in rebound]
        q_E, _, _ = reference_projection(model, q_E, u_E, h, M, closed,
                                         [i for i in rigid if i not in closed],
                                         tol=projection_tol)
    return q_E, u_E, LN, LT, gaps


def reference_run(model: Model, state0: State, h: float, n_steps: int, controller=None, *,
                  gap_tol: float = 1e-9, projection: bool = False,
                  projection_tol: float = 1e-10, friction_out: list | None = None):
    """``n_steps`` reference steps; returns ``(Q, U, LN, LT)`` arrays (and appends each
    step's joint friction impulses to ``friction_out``, when given)."""
    q, u = state0.q.copy(), state0.u.copy()
    Q, U, LNs, LTs = [q], [u], [], []
    if controller is not None:
        controller.reset()
    from nsmb.control.base import Sensors

    sens = Sensors(h=h)
    for k in range(n_steps):
        tau = None
        if controller is not None:
            tau = controller(state0.t + (k + 0.5) * h, q + 0.5 * h * u, u.copy(), sens)
        q, u, ln, lt, g = reference_step(model, q, u, h, tau, gap_tol=gap_tol,
                                         projection=projection, projection_tol=projection_tol,
                                         loaded=LNs[-1] > 0 if LNs else None,
                                         friction_out=friction_out)
        sens.Lambda_N, sens.Lambda_T, sens.g_N = ln, lt, g
        Q.append(q)
        U.append(u)
        LNs.append(ln)
        LTs.append(lt)
    return np.array(Q), np.array(U), np.array(LNs), np.array(LTs)


__all__ = ["Contact", "Pin", "contact_points", "mass_and_forces", "reference_projection",
           "reference_run", "reference_step"]
