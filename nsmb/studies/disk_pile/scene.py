"""``disk-pile``: N equal disks fall into a box (many-body scene of issue 10).

Disks of radius ``r`` = 0.05 m and mass ``m`` = 1 kg (inertia ``m r^2 / 2``), friction ``mu`` =
0.3 and Newton restitution ``e`` = 0.5 against each other, the floor ``y = 0`` and the walls
``x = +-width/2`` with ``width = max(1, sqrt(N) * 0.12)`` m, released at rest from the jittered
grid of ``benchmarks/peers/pymunk_disk_pile.py`` (same seed, same draws: the same start as the
pymunk peer). h = 1e-3 s, 2 s.

The scene is an engine :class:`~nsmb.model.Model` (:func:`pile_model`: N rigid disks, the floor
and the two walls as half-planes, one :class:`~nsmb.model.ContactGroup`) run by
:func:`nsmb.simulate.simulate` on the engine's sparse path (:mod:`nsmb.engine.sparse`: grid
broad phase, sparse ``W``, warm-started NSGS -- optionally Anderson-accelerated,
``aa_mem > 0`` -- with an exact natural-map-residual stop).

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
largest penetration of the run is in ``metadata["max_penetration"]``. :class:`DiskPile` steps
the same model through :func:`nsmb.engine.run_steps` for the step-level tests and fixtures.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from nsmb.engine import (
    CTRL_NONE,
    METHOD_LEMKE,
    SOLVER_PROX,
    STATUS_OK,
    STATUS_UNCONVERGED,
    Records,
    StepControl,
    StepOptions,
    run_steps,
)
from nsmb.engine import sparse as S
from nsmb.model import ContactGroup, Disk, HalfPlane, Model, RigidBody
from nsmb.stepping import make_work
from nsmb.studies.base import Scene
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
#: the box's half-planes, in the order the broad phase meets them (partner codes -1, -2, -3)
PLANES = ("floor", "wall_left", "wall_right")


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


def inside(q: np.ndarray, width: float) -> bool:
    """The pymunk peer's test of state ``q``: every centre has ``|x| <= width/2``, ``y >= 0``."""
    return bool(np.all(np.abs(q[0::3]) <= 0.5 * width) and np.all(q[1::3] >= 0.0))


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


def pile_model(p: dict[str, Any], xy: np.ndarray, width: float) -> Model:
    """The engine model of the pile: ``n`` rigid disks ``disk0 ...`` (coordinates in disk
    order), the floor and the walls as half-planes and one :class:`ContactGroup` of them all,
    its grid over the box up to 2 r above the highest start."""
    n, r, m = int(p["n"]), float(p["r"]), float(p["m"])
    inertia = 0.5 * m * r ** 2
    half = 0.5 * width
    planes = (HalfPlane(PLANES[0], (0.0, 0.0), (0.0, 1.0)),
              HalfPlane(PLANES[1], (-half, 0.0), (1.0, 0.0)),
              HalfPlane(PLANES[2], (half, 0.0), (-1.0, 0.0)))
    bodies = tuple(RigidBody(f"disk{i}", m, inertia, Disk(r)) for i in range(n))
    group = ContactGroup(tuple(b.name for b in bodies), PLANES, mu=float(p["mu"]),
                         e=float(p["e"]),
                         grid=(-half, 0.0, half, float(xy[:, 1].max()) + 2 * r))
    return Model(bodies, planes, gravity=(0.0, -float(p["g"])), name="disk-pile",
                 group=group)


#: steps per engine call of :meth:`DiskPile.step`
CHUNK = 256


class DiskPile:
    """A disk pile's state; :meth:`step` advances it with the engine's sparse path."""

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
        self.model = pile_model(p, xy, self.width)
        self.fm = self.model.flatten()
        self.q = np.zeros(3 * self.n)
        self.q[0::3], self.q[1::3] = xy[:, 0], xy[:, 1]
        self.u = np.zeros(3 * self.n)
        self.t = 0.0
        self.w = make_work(self.fm)
        self.sw = S.make_sparse_work(self.fm, self.q, int(p["aa_mem"]))
        so = sparse_options(p)
        self.opts = StepOptions(h=self.h, solver=SOLVER_PROX, tol=float(p["tol"]),
                                max_iter=sweep_cap(p)[0], beta=0.0, gap_tol=0.0,
                                omega=so["omega"], aa_start=so["aa_start"],
                                lemke_max=so["lemke_max"])
        self.ctrl = StepControl(mode=CTRL_NONE, tau=np.zeros(3 * self.n))
        self._rec: dict[int, Records] = {}
        self._one = {k: np.zeros(1, dtype=d) for k, d in
                     (("res", float), ("its", np.int64), ("st", np.int64), ("nc", np.int64),
                      ("pen", float), ("lemke", np.int64))}

    def records(self, n_steps: int) -> Records:
        """The engine records of ``n_steps`` steps (kept per length; no contact columns)."""
        rec = self._rec.get(n_steps)
        if rec is None:
            nu, z = 3 * self.n, np.zeros
            e = z((n_steps, 0))
            ints = [np.zeros(n_steps, np.int64) for _ in range(4)]
            rec = self._rec[n_steps] = Records(
                np.empty((n_steps + 1, nu)), np.empty((n_steps + 1, nu)), e, e, e, e, e, e, e,
                e, z(n_steps), *ints, z(1), np.zeros(1, np.int64), PEN=z(n_steps))
        return rec

    def step(self, n_steps: int, out: dict[str, np.ndarray] | None = None,
             offset: int = 0) -> int:
        """Advance ``n_steps`` by :func:`nsmb.engine.run_steps` (calls of at most
        :data:`CHUNK` steps); per-step records go to ``out[...][offset:offset+n_steps]``.
        Returns the steps done."""
        if out is None:
            if n_steps != 1:
                raise ValueError(f"n_steps must be 1 without out arrays, got {n_steps!r}")
            out, offset = self._one, 0
        total = 0
        while total < n_steps:
            k = min(CHUNK, int(n_steps) - total)
            rec = self.records(k)
            rec.Q[0], rec.U[0] = self.q, self.u
            done = run_steps(self.fm, self.w, self.opts, rec, 0, k, self.t, self.ctrl,
                             pw=self.sw)
            self.q[:], self.u[:] = rec.Q[done], rec.U[done]
            sl = slice(offset + total, offset + total + done)
            out["res"][sl], out["its"][sl], out["st"][sl] = rec.RES[:done], rec.ITS[:done], \
                rec.STAT[:done]
            out["nc"][sl], out["pen"][sl] = rec.NACT[:done], rec.PEN[:done]
            out["lemke"][sl] = rec.METH[:done] == METHOD_LEMKE
            self.t += done * self.h
            total += done
            if done < k:
                break
        return total

    def inside(self) -> bool:
        """Every disk inside the box: the peer script's test (centres ``|x| <= width/2``,
        ``y >= 0``)."""
        return inside(self.q, self.width)

    def step_data(self) -> dict[str, Any]:
        """The sparse inputs of the next step's contact problem at the current state.

        Detection at the midpoint ``q_M = q + h/2 u``, the pre-impact normal velocities
        ``gamma_N^A``, the free velocities ``u_free = u - h g e_y`` and the warm start from the
        previous step's impulses of the same pairs -- exactly what the engine's sparse step
        hands to the solver (for tests, fixtures and the dense cross-checks). Copies, the
        work arrays are left untouched.
        """
        p, w, fm, n, h = self.p, self.sw, self.fm, self.n, self.h
        xm = self.q[0::3] + 0.5 * h * self.u[0::3]
        ym = self.q[1::3] + 0.5 * h * self.u[1::3]
        d = {k: np.zeros_like(getattr(w, k)) for k in ("ca", "cb", "nx", "ny", "gap", "gpre",
                                                        "ln", "lt")}
        nc = S.detect(xm, ym, n, fm.cg_bd, fm.cg_pp, fm.cg_pn, 0.0, w.gf[0], w.gf[1], w.gf[2],
                      w.gi[0], w.gi[1], w.cell_of.copy(), w.cell_start.copy(),
                      w.cursor.copy(), w.order.copy(), d["ca"], d["cb"], d["nx"], d["ny"],
                      d["gap"])
        nc = min(nc, d["ca"].shape[0])
        ux, uy, uw = self.u[0::3].copy(), self.u[1::3].copy(), self.u[2::3].copy()
        for c in range(nc):
            d["gpre"][c] = S._rel_vel(c, d["ca"], d["cb"], d["nx"], d["ny"], ux, uy, uw,
                                      fm.cg_bd)[0]
        S._warm(nc, d["ca"], d["cb"], d["ln"], d["lt"], w.slot_b, w.slot_n, w.slot_t,
                w.slot_c)
        out = {k: v[:nc].copy() for k, v in d.items()}
        out.update(nc=nc, fx=ux, fy=uy - h * float(p["g"]), fw=uw, m=self.m,
                   inertia=self.inertia, r=self.r, mu=float(p["mu"]), e=float(p["e"]))
        return out


def body_data(d: dict[str, Any]) -> np.ndarray:
    """Per-disk ``(1/m, 1/I, r/I, r)`` (the ``bd`` of :mod:`nsmb.engine.sparse`) of a
    :meth:`DiskPile.step_data` dict (equal disks)."""
    m, inertia, r = float(d["m"]), float(d["inertia"]), float(d["r"])
    return np.tile([1.0 / m, 1.0 / inertia, r / inertia, r], (d["fx"].shape[0], 1))


def sparse_options(p: dict[str, Any]) -> dict[str, Any]:
    """The engine's sparse-path settings of parameters ``p`` (:func:`nsmb.simulate.simulate`)."""
    return {"omega": float(p["omega"]), "aa_mem": int(p["aa_mem"]),
            "aa_start": int(p["aa_start"]), "lemke_max": sweep_cap(p)[1]}


def run(p: dict[str, Any], *, h: float, t_final: float, solver: str = "prox",
        progress: bool = False):
    """Simulate the pile with :func:`nsmb.simulate.simulate`; returns its
    :class:`~nsmb.trajectory.Trajectory` with the scene's metadata (see module doc)."""
    from nsmb.model import State
    from nsmb.simulate import simulate

    if solver != "prox":
        raise ValueError(f"solver must be 'prox' for disk-pile (sparse projected "
                         f"Gauss-Seidel), got {solver!r}")
    if not t_final > 0.0:
        raise ValueError(f"t_final must be > 0, got {t_final!r}")
    check_params(p)
    n, r = int(p["n"]), float(p["r"])
    xy, width = initial_positions(n, r, int(p["seed"]))
    q0 = np.zeros(3 * n)
    q0[0::3], q0[1::3] = xy[:, 0], xy[:, 1]
    traj = simulate(pile_model(p, xy, width), State(0.0, q0, np.zeros(3 * n)), h=h,
                    t_final=t_final, tol=float(p["tol"]), max_iter=sweep_cap(p)[0],
                    gap_tol=0.0, progress=progress, record_every=int(p["record_every"]),
                    sparse_options=sparse_options(p))
    md = traj.metadata
    done, loop = int(md["steps"]), float(md["loop_wall_s"])
    st, nc, its = traj.status[:done], traj.n_active[:done], traj.iterations[:done]
    out = {"res": traj.residual[:done], "st": st}
    md.update({
        "steps_simulated": done, "width": width,
        "unconverged_steps": int(np.count_nonzero(st)),
        "lemke_steps": int(np.count_nonzero(traj.method[:done] == METHOD_LEMKE)),
        "contact_steps": int(nc.sum()),
        "us_per_contact_step": 1e6 * loop / max(int(nc.sum()), 1),
        "max_sweeps": int(its.max()) if done else 0,
        "mean_sweeps": float(its.mean()) if done else 0.0,
        "contacts_end": int(nc[done - 1]) if done else 0,
        "inside": inside(traj.q[-1], width),
        **_mode_record(p, out, done)})
    return traj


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
    reached = int(np.count_nonzero(st == STATUS_UNCONVERGED))
    solved = int(np.count_nonzero(st == STATUS_OK))
    note = (f"fixed-budget mode: at most {budget} sweeps per step; {solved} of {done} "
            f"steps converged (residual <= tol {tol:.3g}), {reached} budget reached")
    if reached:
        worst = float(res[st == STATUS_UNCONVERGED].max())
        note += f" (residual > tol, largest {worst:.2g}, flagged)"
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
