"""``disk-pile``: N equal disks fall into a box (many-body scene of issue 10).

Disks of radius ``r`` = 0.05 m and mass ``m`` = 1 kg (inertia ``m r^2 / 2``), friction ``mu`` =
0.3 and Newton restitution ``e`` = 0.5 against each other, the floor ``y = 0`` and the walls
``x = +-width/2`` with ``width = max(1, sqrt(N) * 0.12)`` m, released at rest from the jittered
grid of ``benchmarks/peers/pymunk_disk_pile.py`` (same seed, same draws: the same start as the
pymunk peer). h = 1e-3 s, 2 s.

The step is the compiled sparse Moreau midpoint step of :mod:`nsmb.studies.disk_pile.step`
(grid broad phase and sparse ``W`` of :mod:`nsmb.studies.disk_pile.kernels`, warm-started
NSGS -- optionally Anderson-accelerated, ``aa_mem > 0``, :mod:`nsmb.studies.disk_pile.aa` --
with an exact natural-map-residual stop); the result is an engine
:class:`~nsmb.trajectory.Trajectory`.

Two modes. **Converged** (``budget = 0``, the default): a step sweeps until its exact
natural-map residual is ``<= tol`` (at most ``max_iter`` sweeps, then the dense Lemke fallback
for at most ``lemke_max`` contacts); a step neither reaches is flagged (status 1).
**Fixed budget** (``budget = K > 0``, ``--set budget=K``, like a game engine's fixed
iteration count): at most ``K`` plain NSGS sweeps per step and no fallback; the step stops
early once its exact residual is ``<= tol``. Every step's residual is measured after its last
sweep (one pass over the contacts on velocities rebuilt from the impulses), and a step that
used its ``K`` sweeps without reaching ``tol`` keeps that residual with status 1 ("budget
reached", counted as flagged), never status 0. ``metadata["mode"]``, ``["budget"]``,
``["budget_reached_steps"]`` and ``["solver_note"]`` say which mode ran and how it ended.
Contacts appear and vanish every step, so the per-contact arrays of the trajectory have no
columns; per step it stores the residual, sweeps, status and the number of contacts, and the
largest penetration per step is in ``metadata["max_penetration"]``.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from nsmb.studies.base import Scene
from nsmb.studies.disk_pile import aa as A
from nsmb.studies.disk_pile import kernels as K
from nsmb.studies.disk_pile import step as S
from nsmb.studies.disk_pile.visual import disk_pile_visual

# tol: natural-map residual (rho = 1) every step must reach; max_iter: sweeps per step;
# omega: relaxation of the sweeps; aa_mem: Anderson memory (0 = plain NSGS, the default: the
# faster one over 2 s at N = 30/100; 10 converges more steps under an iteration cap at
# N = 1000, docs/sweeps.md); aa_start: plain sweeps before the acceleration starts;
# lemke_max: largest index set handed to the dense Lemke fallback when the sweeps do not
# converge; budget: 0 = converged mode (the above), K > 0 = fixed-budget mode (at most K
# plain NSGS sweeps per step, no Lemke fallback, every step's residual measured and a step
# above tol flagged); record_every: steps per stored state
DEFAULTS: dict[str, Any] = {"n": 10, "r": 0.05, "m": 1.0, "mu": 0.3, "e": 0.5, "g": 9.81,
                            "seed": 1, "tol": 1e-6, "max_iter": 100_000, "omega": 1.0,
                            "aa_mem": 0, "aa_start": 20, "lemke_max": 150, "budget": 0,
                            "record_every": 1}


def box_width(n: int) -> float:
    """Box width of the pymunk peer, ``max(1, sqrt(N) * 0.12)`` m."""
    return max(1.0, math.sqrt(n) * 0.12)


def initial_positions(n: int, r: float, seed: int) -> tuple[np.ndarray, float]:
    """Start grid of the pymunk peer: rows of ``width / (2.4 r)`` disks, x jitter ±0.1 r.

    Returns ``(xy (n, 2), width)``; the draws are ``default_rng(seed).uniform(-0.1, 0.1)`` in
    disk order, as in ``pymunk_disk_pile.py``.
    """
    rng = np.random.default_rng(seed)
    width = box_width(n)
    per_row = max(1, int(width / (2.4 * r)))
    xy = np.empty((n, 2))
    for i in range(n):
        row, col = divmod(i, per_row)
        xy[i, 0] = -width / 2 + 1.2 * r + col * 2.4 * r + rng.uniform(-0.1, 0.1) * r
        xy[i, 1] = 2 * r + row * 2.4 * r + 0.2
    return xy, width


def check_params(p: dict[str, Any]) -> None:
    """``ValueError`` naming the first out-of-range parameter."""
    if int(p["n"]) < 1:
        raise ValueError(f"n must be >= 1, got {p['n']!r}")
    for key in ("r", "m", "tol"):
        if not float(p[key]) > 0.0:
            raise ValueError(f"{key} must be > 0, got {p[key]!r}")
    if not float(p["mu"]) >= 0.0:
        raise ValueError(f"mu must be >= 0, got {p['mu']!r}")
    if not 0.0 <= float(p["e"]) <= 1.0:
        raise ValueError(f"e must lie in [0, 1], got {p['e']!r}")
    if int(p["max_iter"]) < 1:
        raise ValueError(f"max_iter must be >= 1, got {p['max_iter']!r}")
    if int(p["aa_mem"]) < 0:
        raise ValueError(f"aa_mem must be >= 0, got {p['aa_mem']!r}")
    if int(p["aa_start"]) < 0:
        raise ValueError(f"aa_start must be >= 0, got {p['aa_start']!r}")
    if int(p["record_every"]) < 1:
        raise ValueError(f"record_every must be >= 1, got {p['record_every']!r}")
    budget = p.get("budget", 0)
    if not isinstance(budget, (int, np.integer)) or isinstance(budget, bool) or budget < 0:
        raise ValueError(f"budget must be an integer >= 0 (0 = converged mode, K > 0 = at "
                         f"most K sweeps per step), got {budget!r}")
    if int(budget) > 0 and int(p["aa_mem"]) > 0:
        raise ValueError(f"budget counts plain NSGS sweeps and needs aa_mem = 0, got "
                         f"budget={budget!r} with aa_mem={p['aa_mem']!r}")


def sweep_cap(p: dict[str, Any]) -> tuple[int, int]:
    """``(sweeps per step, largest index set for the Lemke fallback)`` of parameters ``p``.

    Converged mode (``budget = 0``): ``(max_iter, lemke_max)``. Fixed-budget mode
    (``budget = K > 0``): ``(K, -1)``, i.e. at most ``K`` sweeps and no fallback; a step
    whose exact residual after them is above ``tol`` keeps that residual and status 1.
    """
    budget = int(p.get("budget", 0))
    if budget > 0:
        return budget, -1
    return int(p["max_iter"]), int(p["lemke_max"])


class DiskPile:
    """A disk pile's state and workspace; :meth:`step` advances it with the compiled kernel."""

    def __init__(self, p: dict[str, Any], h: float) -> None:
        check_params(p)
        if not h > 0.0:
            raise ValueError(f"h must be > 0, got {h!r}")
        self.p = dict(p)
        self.h = float(h)
        self.n = int(p["n"])
        self.r = float(p["r"])
        self.m = float(p["m"])
        self.inertia = 0.5 * self.m * self.r ** 2
        xy, self.width = initial_positions(self.n, self.r, int(p["seed"]))
        self.q = np.zeros(3 * self.n)
        self.q[0::3], self.q[1::3] = xy[:, 0], xy[:, 1]
        self.u = np.zeros(3 * self.n)
        self.t = 0.0
        self.ws = K.make_workspace(self.n, self.width, float(xy[:, 1].max()) + 2 * self.r,
                                   self.r)
        self.ws.update(A.make_aa_workspace(self.ws["ca"].shape[0], int(p["aa_mem"])))
        self._one = {k: np.zeros(1, dtype=d) for k, d in
                     (("res", float), ("its", np.int64), ("st", np.int64), ("nc", np.int64),
                      ("pen", float), ("lemke", np.int64))}

    def step(self, n_steps: int, out: dict[str, np.ndarray] | None = None,
             offset: int = 0) -> int:
        """Advance ``n_steps``; per-step records go to ``out[...][offset:offset+n_steps]``."""
        p, w = self.p, self.ws
        if out is None:
            if n_steps != 1:
                raise ValueError(f"n_steps must be 1 without out arrays, got {n_steps!r}")
            o = self._one
            views = (o["res"], o["its"], o["st"], o["nc"], o["pen"], o["lemke"])
        else:
            sl = slice(offset, offset + n_steps)
            views = (out["res"][sl], out["its"][sl], out["st"][sl], out["nc"][sl],
                     out["pen"][sl], out["lemke"][sl])
        max_iter, lemke_max = sweep_cap(p)
        done = S.run_steps(self.q, self.u, int(n_steps), self.h, self.m, self.inertia, self.r,
                           float(p["mu"]), float(p["e"]), float(p["g"]), 0.5 * self.width,
                           float(p["tol"]), max_iter, float(p["omega"]), lemke_max,
                           int(p["aa_start"]),
                           *(w[k] for k in A.AA_KEYS), w["grid"], w["cell_of"],
                           w["cell_start"], w["cursor"], w["order"], w["xm"], w["ym"],
                           w["ux"], w["uy"], w["uw"], w["fx"], w["fy"], w["fw"], w["ca"],
                           w["cb"], w["nx"], w["ny"], w["gap"], w["gpre"], w["ln"], w["lt"],
                           w["slot_b"], w["slot_n"], w["slot_t"], w["slot_c"], *views)
        self.t += done * self.h
        return int(done)

    def inside(self, tol: float | None = None) -> bool:
        """Every disk inside the box.

        With ``tol=None`` the peer script's test (centres: ``|x| <= width/2``, ``y >= 0``);
        with a number, the disks themselves up to a penetration ``tol``:
        ``|x| <= width/2 - r + tol`` and ``y >= r - tol``.
        """
        x, y = self.q[0::3], self.q[1::3]
        if tol is None:
            return bool(np.all(np.abs(x) <= 0.5 * self.width) and np.all(y >= 0.0))
        return bool(np.all(np.abs(x) <= 0.5 * self.width - self.r + tol)
                    and np.all(y >= self.r - tol))

    def step_data(self) -> dict[str, Any]:
        """The sparse inputs of the next step's contact problem at the current state.

        Detection at the midpoint ``q_M = q + h/2 u``, the pre-impact normal velocities
        ``gamma_N^A``, the free velocities ``u_free = u - h g e_y`` and the warm start from the
        previous step's impulses of the same pairs -- exactly what ``run_steps`` hands to
        the solver (for tests, fixtures and the dense cross-checks). Copies, the workspace is
        left untouched.
        """
        p, w, n, h = self.p, self.ws, self.n, self.h
        xm = self.q[0::3] + 0.5 * h * self.u[0::3]
        ym = self.q[1::3] + 0.5 * h * self.u[1::3]
        ncx, ncy = w["grid"]
        d = {k: np.zeros_like(w[k]) for k in ("ca", "cb", "nx", "ny", "gap", "gpre", "ln",
                                               "lt")}
        nc = K.detect(xm, ym, n, self.r, 0.5 * self.width, ncx, ncy, w["cell_of"].copy(),
                      w["cell_start"].copy(), w["cursor"].copy(), w["order"].copy(),
                      d["ca"], d["cb"], d["nx"], d["ny"], d["gap"])
        nc = min(nc, d["ca"].shape[0])
        ux, uy, uw = self.u[0::3].copy(), self.u[1::3].copy(), self.u[2::3].copy()
        for c in range(nc):
            d["gpre"][c] = K._rel_vel(c, d["ca"], d["cb"], d["nx"], d["ny"], ux, uy, uw,
                                      self.r)[0]
        K._warm(nc, d["ca"], d["cb"], d["ln"], d["lt"], w["slot_b"], w["slot_n"],
                w["slot_t"], w["slot_c"])
        out = {k: v[:nc].copy() for k, v in d.items()}
        out.update(nc=nc, fx=ux, fy=uy - h * float(p["g"]), fw=uw, m=self.m,
                   inertia=self.inertia, r=self.r, mu=float(p["mu"]), e=float(p["e"]))
        return out

    def contact_problem(self):
        """The next step's contact problem as a ``contact.ContactProblem`` (dense ``G``).

        Built by the compiled :func:`~nsmb.studies.disk_pile.kernels.dense_problem` from
        :meth:`step_data` (for the tests: lets ``contact``'s own residual and solvers check
        the compiled step). Returns ``(problem, nc)`` with ``G = W^T M^{-1} W`` and
        ``c = W^T u_free + e W_N^T u_A`` in ``contact``'s ordering ``[normals..., tangents...]``.
        """
        from contact import ContactProblem

        d = self.step_data()
        return problem_from_step_data(d, ContactProblem), d["nc"]


def problem_from_step_data(d: dict[str, Any], cls=None):
    """Dense ``contact.ContactProblem`` of a :meth:`DiskPile.step_data` dict.

    Assembled with scipy from the contact normals, independently of the compiled kernels:
    ``W^T`` rows ``W_N = (n, 0)``, ``W_T = (t, -r)`` with ``t = (-n_y, n_x)`` (sign -1 on the
    second disk's translation), ``G = W^T M^{-1} W``, ``c = W^T u_free + e [gamma_N^A; 0]``.
    """
    import scipy.sparse as sp

    if cls is None:
        from contact import ContactProblem as cls
    nc = int(d["nc"])
    n = d["fx"].shape[0]
    rr = float(d["r"])
    rows, cols, vals = [], [], []
    for c in range(nc):
        a, b = int(d["ca"][c]), int(d["cb"][c])
        nx_, ny_ = float(d["nx"][c]), float(d["ny"][c])
        tx, ty = -ny_, nx_
        for body, sgn in ((a, 1.0), (b, -1.0)):
            if body < 0:
                continue
            rows += [c, c, nc + c, nc + c, nc + c]
            cols += [3 * body, 3 * body + 1, 3 * body, 3 * body + 1, 3 * body + 2]
            vals += [sgn * nx_, sgn * ny_, sgn * tx, sgn * ty, -rr]
    Wt = sp.csr_matrix((vals, (rows, cols)), shape=(2 * nc, 3 * n))
    minv = np.tile([1.0 / float(d["m"]), 1.0 / float(d["m"]), 1.0 / float(d["inertia"])], n)
    G = (Wt @ sp.diags(minv) @ Wt.T).toarray()
    ufree = np.empty(3 * n)
    ufree[0::3], ufree[1::3], ufree[2::3] = d["fx"], d["fy"], d["fw"]
    cvec = Wt @ ufree
    cvec[:nc] += float(d["e"]) * np.asarray(d["gpre"])
    return cls.planar(G, cvec, np.full(nc, float(d["mu"])))


def run(p: dict[str, Any], *, h: float, t_final: float, solver: str = "prox",
        progress: bool = False):
    """Simulate the pile; returns a :class:`~nsmb.trajectory.Trajectory` (see module doc)."""
    from nsmb import interrupt
    from nsmb.progress import ProgressBar
    from nsmb.runlimits import check_memory
    from nsmb.trajectory import Trajectory

    if solver != "prox":
        raise ValueError(f"solver must be 'prox' for disk-pile (sparse projected "
                         f"Gauss-Seidel), got {solver!r}")
    if not t_final > 0.0:
        raise ValueError(f"t_final must be > 0, got {t_final!r}")
    pile = DiskPile(p, h)
    n_steps = int(round(t_final / h))
    every = int(p["record_every"])
    out = {"res": np.zeros(n_steps), "its": np.zeros(n_steps, np.int64),
           "st": np.zeros(n_steps, np.int64), "nc": np.zeros(n_steps, np.int64),
           "pen": np.zeros(n_steps), "lemke": np.zeros(n_steps, np.int64)}
    n_rec = (n_steps + every - 1) // every
    check_memory(n_rec + 1, 8 * (2 * 3 * pile.n + 5))
    Q = np.empty((n_rec + 1, 3 * pile.n))
    U = np.empty_like(Q)
    T = np.empty(n_rec + 1)
    Q[0], U[0], T[0] = pile.q, pile.u, 0.0
    c0 = time.perf_counter()
    DiskPile(p, h).step(1)  # compiles, or loads numba's cache, outside the timed loop
    compile_s = time.perf_counter() - c0
    loop = 0.0
    done = 0
    stop = None
    with ProgressBar(n_steps, enabled=progress) as bar, interrupt.armed():
        for j in range(n_rec):
            if interrupt.requested() is not None:
                stop, n_rec = f"{interrupt.reason()} after step {done}", j
                break
            k = min(every, n_steps - done)
            t0 = time.perf_counter()
            got = pile.step(k, out, done)
            loop += time.perf_counter() - t0
            done += got
            Q[j + 1], U[j + 1], T[j + 1] = pile.q, pile.u, pile.t
            bar.update(done)
            if not (np.all(np.isfinite(pile.q)) and np.all(np.isfinite(pile.u))):
                out["st"][done - 1] = 2  # flagged: non-finite (status code of nsmb.trajectory)
                stop, n_rec = f"non-finite state after step {done - 1}", j + 1
                break
            if got < k:
                n_rec = j + 1
                break
    # per recorded interval: worst residual/status/sweeps, contacts at its last step
    idx = np.minimum(np.arange(n_rec) * every, done)
    ends = np.minimum(idx + every, done)
    res = np.maximum.reduceat(out["res"][:done], idx) if done else np.zeros(0)
    its = np.maximum.reduceat(out["its"][:done], idx) if done else np.zeros(0, np.int64)
    st = np.maximum.reduceat(out["st"][:done], idx) if done else np.zeros(0, np.int64)
    nact = out["nc"][ends - 1] if done else np.zeros(0, np.int64)
    z = np.zeros((n_rec, 0))
    meta = {"h": h, "t_final": t_final, "record_every": every, "steps_simulated": done,
            "loop_wall_s": loop, "us_per_step": 1e6 * loop / max(done, 1),
            "compile_s": compile_s, "width": pile.width,
            "max_penetration": float(out["pen"][:done].max()) if done else 0.0,
            "final_penetration": float(out["pen"][done - 1]) if done else 0.0,
            "unconverged_steps": int(np.count_nonzero(out["st"][:done])),
            "lemke_steps": int(out["lemke"][:done].sum()),
            "contact_steps": int(out["nc"][:done].sum()),
            "us_per_contact_step": 1e6 * loop / max(int(out["nc"][:done].sum()), 1),
            "max_sweeps": int(out["its"][:done].max()) if done else 0,
            "mean_sweeps": float(out["its"][:done].mean()) if done else 0.0,
            "contacts_end": int(out["nc"][done - 1]) if done else 0,
            "inside": pile.inside(), "stopped_early": stop, **_mode_record(p, out, done)}
    return Trajectory(t=T[: n_rec + 1], q=Q[: n_rec + 1], u=U[: n_rec + 1], lambda_n=z,
                      lambda_t=z, gap=z, gamma_n=z, gamma_t=z, gamma_n_pre=z, lambda_b=z,
                      kv_force=z, residual=res, iterations=its,
                      method=np.ones(n_rec, np.int64), status=st, n_active=nact,
                      metadata=meta)


def _mode_record(p: dict[str, Any], out: dict[str, np.ndarray], done: int) -> dict[str, Any]:
    """``mode``, ``budget``, ``budget_reached_steps`` and a one-line ``solver_note`` of a run.

    In fixed-budget mode a step that used its ``K`` sweeps without reaching ``tol`` is
    "budget reached" (status 1, its measured residual in the records); every other step
    reached ``tol``.
    """
    budget = int(p.get("budget", 0))
    st, res = out["st"][:done], out["res"][:done]
    tol = float(p["tol"])
    if budget == 0:
        return {"mode": "converged", "budget": 0, "budget_reached_steps": 0,
                "solver_note": f"converged mode: sweeps until the natural-map residual is "
                               f"<= tol {tol:.3g} (at most {int(p['max_iter'])}, then the "
                               f"Lemke fallback for <= {int(p['lemke_max'])} contacts)"}
    reached = int(np.count_nonzero(st == K.MAX_ITER))
    solved = int(np.count_nonzero(st == K.CONVERGED))
    note = (f"fixed-budget mode: at most {budget} sweeps per step; {solved} of {done} "
            f"steps converged (residual <= tol {tol:.3g}), {reached} budget reached")
    if reached:
        note += f" (residual > tol, largest {float(res[st == K.MAX_ITER].max()):.2g}, flagged)"
    if done - solved - reached:
        note += f", {done - solved - reached} flagged otherwise (non-finite or overflow)"
    return {"mode": "fixed-budget", "budget": budget, "budget_reached_steps": reached,
            "solver_note": note}


def summarize(traj: Any, params: dict[str, Any]) -> dict[str, Any]:
    """Sweep summary: contacts, cost per contact and step, penetration, all disks inside."""
    md = traj.metadata
    return {k: md[k] for k in ("unconverged_steps", "max_penetration", "final_penetration",
                               "us_per_contact_step", "mean_sweeps", "max_sweeps",
                               "contacts_end", "inside")}


SCENE = Scene("disk-pile", "N disks fall into a box (sparse broad phase + projected "
              "Gauss-Seidel; pymunk peer start)", DEFAULTS, None, h=1e-3, t_final=2.0, run=run,
              visual=disk_pile_visual)
