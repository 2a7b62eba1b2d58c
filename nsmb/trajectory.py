"""Simulation results: :class:`Trajectory` (named arrays, per-step solver stats, events).

Array layout (the ``trajectory.npz`` contract, field by field in docs/outputs.md): ``t`` (n+1),
``q``, ``u`` (n+1 × n_q); per step and contact (n × n_contacts): ``lambda_n``, ``lambda_t``
(impulses ``Lambda_N``, ``Lambda_T`` of the step, N·s), ``gap`` (``g_N(q_M)``, m), ``gamma_n``,
``gamma_t`` (``W^T u_E``, m/s), ``gamma_n_pre`` (``W_N^T u_A``); per step (n): ``residual``
(natural-map residual), ``iterations``, ``method`` (0 none, 1 prox, 2 lemke, 3 external,
4 direct: the Cholesky solve of the predicted active set),
``status`` (0 solved, 1 unconverged and flagged, 2 non-finite, 3 non-SPD mass matrix),
``n_active``; ``lambda_b`` (n × n_bilateral) and ``kv_force`` (n × n_compliant).
A run that stores every N-th state (``metadata["record_every"]`` = N > 1, ``nsmb run
--record-every N``) holds the m+1 states of steps 0, N, 2N, …, n in ``t``, ``q``, ``u`` and
m rows of the per-contact arrays (the step starting at each stored state but the last),
while the solver record (``residual``, ``iterations``, ``method``, ``status``,
``n_active``) keeps all n steps.
Runs with ``simulate(..., projection=True)`` add ``projection_residual`` (n, m) and
``projection_iterations`` (n) (``None`` otherwise, and then not in the file); status 4 marks
a step whose position projection missed its tolerance, status 6 a step whose
contact group found more contacts than its buffer holds. A model with set-valued joint friction
(:attr:`nsmb.model.ChainBody.joint_coulomb`) adds ``lambda_f`` (n × n_joint_friction, the
joint friction impulses of each step, N m s; not in the file otherwise). A scene that
solves no per-step contact problem leaves what it does not measure (:data:`UNMEASURED`:
``residual``, ``iterations``, ``method``, ``status``) as ``None``: absent from the file,
``null`` in :meth:`Trajectory.stats`.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from nsmb.outdir import atomic_path, write_json

if TYPE_CHECKING:
    from nsmb.spatial import SpatialModel, SpatialResult

METHOD_NAMES = ("none", "prox", "lemke", "external")
ARRAYS = ("t", "q", "u", "lambda_n", "lambda_t", "gap", "gamma_n", "gamma_t", "gamma_n_pre",
          "lambda_b", "kv_force", "residual", "iterations", "method", "status", "n_active")
#: written only when present (position projection on)
OPTIONAL_ARRAYS = ("projection_residual", "projection_iterations", "lambda_f")
#: per-step solver record a scene may leave ``None`` (not measured): not written then
UNMEASURED = ("residual", "iterations", "method", "status")


@dataclass
class Trajectory:
    """The result of :func:`nsmb.simulate.simulate`.

    Attributes are the arrays listed in the module docstring plus ``events`` (list of dicts,
    see :mod:`nsmb.events`), ``metadata`` (dict: problem, parameters, versions, timing),
    ``contact_labels`` (one per contact column) and, in memory only, ``model``.
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    u: NDArray[np.float64]
    lambda_n: NDArray[np.float64]
    lambda_t: NDArray[np.float64]
    gap: NDArray[np.float64]
    gamma_n: NDArray[np.float64]
    gamma_t: NDArray[np.float64]
    gamma_n_pre: NDArray[np.float64]
    lambda_b: NDArray[np.float64]
    kv_force: NDArray[np.float64]
    residual: NDArray[np.float64] | None
    iterations: NDArray[np.int64] | None
    method: NDArray[np.int64] | None
    status: NDArray[np.int64] | None
    n_active: NDArray[np.int64]
    events: list[dict[str, Any]] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)
    contact_labels: list[str] = field(default_factory=list)
    model: Any = field(default=None, repr=False, compare=False)
    #: in memory only: ``visual(traj) -> VisualScene``, the replay geometry of a run without
    #: an engine ``model`` (a study's ``visual`` module, e.g.
    #: :mod:`nsmb.studies.disk_pile.visual`); written by :meth:`write_dir`
    visual: Any = field(default=None, repr=False, compare=False)
    #: in memory only: closed-form coordinates of a validation scene, by coordinate name
    analytic: dict[str, Any] | None = field(default=None, repr=False, compare=False)
    projection_residual: NDArray[np.float64] | None = None
    projection_iterations: NDArray[np.int64] | None = None
    #: impulses of the set-valued joint friction rows (N m s; n × n_joint_friction, columns
    #: in the order of ``Model.joint_friction_dofs``); None without such rows
    lambda_f: NDArray[np.float64] | None = None

    # ------------------------------------------------------------------ summaries
    @property
    def record_every(self) -> int:
        """N of a run that stores every N-th state (1: every state)."""
        return int(self.metadata.get("record_every") or 1)

    @property
    def n_steps(self) -> int:
        """Steps of the run (all of them, also when only every N-th state is stored)."""
        if self.record_every > 1:
            return int(self.metadata["steps"])
        return int(self.t.shape[0] - 1)

    @property
    def h(self) -> float:
        return float(self.metadata.get("h", self.t[1] - self.t[0] if self.n_steps else 0.0))

    @property
    def n_unconverged(self) -> int | None:
        """Number of steps flagged as not solved (``status != 0``); ``None`` if not measured."""
        return None if self.status is None else int(np.count_nonzero(self.status))

    def _solver_stats(self) -> dict[str, Any]:
        """The per-step solver figures; ``None`` for each one the scene does not measure."""
        its, meth, res = self.iterations, self.method, self.residual
        solved = None if meth is None else meth > 0
        out: dict[str, Any] = {
            "steps_with_contact_problem": None if meth is None else int(np.count_nonzero(meth)),
            "lemke_steps": None if meth is None else int(np.count_nonzero(meth == 2)),
            "direct_steps": None if meth is None else int(np.count_nonzero(meth == 4)),
            "max_iterations": None if its is None else (int(its.max()) if its.size else 0),
            "mean_iterations": None,
            "max_residual": None if res is None else (float(res.max()) if res.size else 0.0),
        }
        if its is not None and solved is not None:
            out["mean_iterations"] = float(its[solved].mean()) if np.any(solved) else 0.0
        return out

    def stats(self) -> dict[str, Any]:
        """Solver statistics and timing (the content of ``stats.json``)."""
        return {
            "steps": self.n_steps,
            "loop_wall_s": _measured(self.metadata.get("loop_wall_s")),
            "us_per_step": _measured(self.metadata.get("us_per_step")),
            "compile_s": _measured(self.metadata.get("compile_s")),
            "unconverged_steps": self.n_unconverged,
            **self._solver_stats(),
            "min_gap": float(self.gap.min()) if self.gap.size else None,
            **self._state_gap_stats(),
            "n_events": len(self.events),
            "record_every": self.record_every,
            **self._decimated_stats(),
            **self._projection_stats(),
            "stopped_early": self.metadata.get("stopped_early"),
        }

    def _decimated_stats(self) -> dict[str, Any]:
        """A run storing every N-th state: the gap minima over every step (kept by the run,
        not recomputed from the stored rows) and no event count (the log is not detected)."""
        if self.record_every == 1:
            return {}
        m = self.metadata
        out: dict[str, Any] = {"min_gap": m.get("min_gap"), "n_events": None}
        if m.get("min_gap_states") is not None:
            out["min_gap_states"] = m["min_gap_states"]
            out["min_gap_states_t"] = float(m.get("t0", 0.0) + self.h * m["min_gap_states_step"])
        return out

    def _projection_stats(self) -> dict[str, Any]:
        """``projection_max_residual`` (m), ``projection_steps`` (steps with a correction)
        and ``projection_unconverged_steps`` (status 4) of a run with the projection on."""
        if self.projection_residual is None:
            return {}
        r, its = self.projection_residual, self.projection_iterations
        return {"projection_max_residual": float(r.max()) if r.size else 0.0,
                "projection_steps": int(np.count_nonzero(its)) if its is not None else 0,
                "projection_unconverged_steps": int(np.count_nonzero(self.status == 4))}

    def _state_gap_stats(self) -> dict[str, Any]:
        """``min_gap_states`` (m) and ``min_gap_states_t`` (s): the deepest penetration of the
        stored states ``q_k``, min over k and contacts of ``g_N(q_k)``.

        ``min_gap`` is the minimum of the recorded midpoint gaps ``g_N(q_M)`` (the activation test
        of the midpoint scheme, thesis (3.39)–(3.41)), which on an impact step lie up to ``h/2
        |γ_N^-|`` below any state of the trajectory; both are reported. Empty without a model in
        memory (e.g. after :meth:`load`) or without unilateral contacts.
        """
        if self.model is None or not self.gap.size:
            return {}
        cached = self.__dict__.get("_gap_states")  # stats() runs twice per `nsmb run`
        if cached is not None and cached[0] is self.q and cached[1] is self.model:
            return dict(cached[2])
        from nsmb.geometry import state_gap_minima

        gmin, arg = state_gap_minima(self.model.flatten(), self.q)
        i = int(np.argmin(gmin))
        out = {"min_gap_states": float(gmin[i]), "min_gap_states_t": float(self.t[arg[i]])}
        self.__dict__["_gap_states"] = (self.q, self.model, out)
        return dict(out)

    def kinetic_energy(self, model: Any = None) -> NDArray[np.float64]:
        """``T_k = 1/2 u_k^T M(q_k) u_k`` at every stored state."""
        from nsmb.energy import kinetic_energy

        return kinetic_energy(model or self.model, self.q, self.u)

    def energy(self, model: Any = None) -> NDArray[np.float64]:
        """Kinetic + gravitational potential energy at every stored state."""
        from nsmb.energy import total_energy

        return total_energy(model or self.model, self.q, self.u)

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Write a lossless ``.npz`` (arrays verbatim; events/metadata/labels as JSON).

        The file is written under a temporary name beside ``path`` and moved into place
        (:func:`nsmb.outdir.atomic_path`): an error or interrupt never leaves a truncated file.
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: getattr(self, k) for k in ARRAYS if getattr(self, k) is not None}
        arrays.update({k: getattr(self, k) for k in OPTIONAL_ARRAYS
                       if getattr(self, k) is not None})
        arrays["events_json"] = np.array(json.dumps(self.events))
        arrays["metadata_json"] = np.array(json.dumps(self.metadata, default=_jsonable))
        arrays["contact_labels_json"] = np.array(json.dumps(list(self.contact_labels)))
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Read a file written by :meth:`save`."""
        with np.load(Path(path), allow_pickle=False) as z:
            kw = {k: z[k] for k in ARRAYS if not (k in UNMEASURED and k not in z.files)}
            kw.update({k: None for k in UNMEASURED if k not in z.files})
            kw.update({k: z[k] for k in OPTIONAL_ARRAYS if k in z.files})
            events = json.loads(str(z["events_json"]))
            meta = json.loads(str(z["metadata_json"]))
            labels = json.loads(str(z["contact_labels_json"]))
        return cls(**kw, events=events, metadata=meta, contact_labels=labels)

    def write_dir(self, out: str | Path) -> Path:
        """Write ``trajectory.npz``, ``events.json``, ``stats.json`` and ``visual.json`` into
        directory ``out``.

        ``visual.json`` is the replay geometry (:mod:`nsmb.viz.serialize`), made from the
        engine ``model`` or by the scene's ``visual`` builder, so ``nsmb replay`` needs
        nothing but the directory; a trajectory with neither writes none. Each file is
        written atomically; the JSON files are strict JSON (a non-finite value is ``null``,
        :func:`nsmb.outdir.strict_json`).
        """
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        self.save(out / "trajectory.npz")
        write_json(out / "events.json", self.events, default=_jsonable)
        write_json(out / "stats.json", self.stats())
        try:
            scene = self.visual_scene()
        except ValueError as exc:  # the data are written; only the replay geometry is not
            warnings.warn(f"no visual.json written: {exc}", stacklevel=2)
            scene = None
        if scene is not None:
            from nsmb.viz.serialize import scene_to_dict

            write_json(out / "visual.json", scene_to_dict(scene))
        return out

    def visual_scene(self):
        """The replay geometry (:class:`nsmb.viz.scene.VisualScene`) of this run, or None.

        From the scene's ``visual`` builder when it has one, else from the engine ``model``
        (:func:`nsmb.viz.from_model.run_visual`); None when there is neither.
        """
        if self.visual is not None:
            return self.visual(self)
        if self.model is not None and hasattr(self.model, "flatten"):
            from nsmb.viz.from_model import run_visual

            return run_visual(self)
        return None


def _measured(value: Any) -> float | None:
    """A timing from ``metadata`` as a float, ``None`` where the scene did not measure it."""
    return None if value is None else float(value)


def _jsonable(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return repr(o)


def from_spatial(res: SpatialResult, model: SpatialModel,
                 metadata: dict | None = None) -> Trajectory:
    """A :class:`nsmb.spatial.SpatialResult` as an engine :class:`Trajectory` (what
    ``nsmb run`` writes and ``nsmb replay`` reads), for a scene file whose ``run`` simulates
    a spatial model.

    Per contact (labelled by :attr:`PointContact.name`): ``lambda_n``, ``gap``, ``gamma_n``
    as recorded, ``lambda_t`` / ``gamma_t`` with the two tangents of each contact side by
    side (``(n, 2 n_c)``). The spatial step records no pre-step normal velocity, so
    ``gamma_n_pre`` is NaN and the event log has closings, openings and stick/slip
    transitions but no impacts. ``residual``, ``iterations``, ``method`` and ``status`` are
    the per-step solver records; ``metadata`` gains ``h``, the timing and the status.
    """
    from nsmb.events import detect_events

    n = res.steps
    nc = len(model.contacts)
    labels = [c.name for c in model.contacts]
    lt = np.asarray(res.lambda_t).reshape(n, 2 * nc)
    gt = np.asarray(res.gamma_t).reshape(n, 2 * nc)
    pre = np.full((n, nc), np.nan)
    ok = res.status == "ok"
    meta = {"h": float(res.t[1] - res.t[0]) if n else 0.0, "loop_wall_s": res.loop_wall_s,
            "us_per_step": res.us_per_step, "compile_s": res.meta.get("compile_s"),
            "sim_steps": n, "status": res.status, "stopped_early": None if ok else res.status,
            **(metadata or {})}
    events = detect_events(res.t, res.lambda_n, res.gamma_n, gt, np.zeros((n, nc)), labels)
    return Trajectory(
        t=res.t, q=res.q, u=res.u, lambda_n=res.lambda_n, lambda_t=lt, gap=res.gap,
        gamma_n=res.gamma_n, gamma_t=gt, gamma_n_pre=pre, lambda_b=res.lambda_b,
        kv_force=res.kv_force, residual=res.residual, iterations=res.iterations,
        method=res.method, status=res.step_status, n_active=res.n_active, events=events,
        metadata=meta, contact_labels=labels, lambda_f=res.lambda_f)
