"""Glue between the teleoperation studies and the engine's CLI (``nsmb run NAME --out DIR``).

The linear studies are not multibody simulations, but ``nsmb run`` expects a
:class:`nsmb.trajectory.Trajectory`. :class:`TeleopTrajectory` is one (``q = (q_m, q_s)``,
``u = (q̇_m, q̇_s)`` of the principal run, no contacts) that additionally writes the study's
thesis-style figures, ``summary.json`` and the per-sample signals of every run
(``teleop_runs.npz``) when the CLI calls :meth:`write_dir`. It sits with the teleoperation
scenes, not in :mod:`nsmb.teleop`: the teleoperation library knows nothing of the engine's
trajectory format.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from nsmb.overrides import parse_value
from nsmb.teleop.problem import write_outputs
from nsmb.trajectory import Trajectory


class TeleopTrajectory(Trajectory):
    """A :class:`Trajectory` that also carries figures, a summary and named signal arrays."""

    figures: dict
    summary: dict
    signals: dict

    def write_dir(self, out: str | Path) -> Path:
        out = super().write_dir(out)
        write_outputs(out, getattr(self, "figures", {}), getattr(self, "summary", {}))
        sig = getattr(self, "signals", {})
        if sig:
            np.savez_compressed(out / "teleop_runs.npz", **sig)
        return out


def make_trajectory(t, q, u, *, figures: dict, summary: dict, signals: dict,
                    metadata: dict | None = None, base: Trajectory | None = None
                    ) -> TeleopTrajectory:
    """Wrap sampled signals (``t`` (N), ``q``, ``u`` (N × n)) or an engine ``base`` trajectory.

    Sampled signals come from loops that solve no contact problem: the per-step solver
    record (``residual``, ``iterations``, ``method``, ``status``) is ``None``, and the loop
    timings are whatever ``metadata`` measured (absent otherwise)."""
    if base is not None:
        kw = {k: getattr(base, k) for k in base.__dataclass_fields__ if k != "model"}
        tr = TeleopTrajectory(**kw, model=base.model)
    else:
        t = np.asarray(t, float)
        n = max(len(t) - 1, 0)
        z = np.zeros((n, 0))
        tr = TeleopTrajectory(
            t=t, q=np.asarray(q, float), u=np.asarray(u, float), lambda_n=z, lambda_t=z.copy(),
            gap=z.copy(), gamma_n=z.copy(), gamma_t=z.copy(), gamma_n_pre=z.copy(),
            lambda_b=z.copy(), kv_force=z.copy(), residual=None, iterations=None,
            method=None, status=None, n_active=np.zeros(n, dtype=np.int64),
            metadata={"h": float(t[1] - t[0]) if len(t) > 1 else 0.0})
    tr.metadata.update(metadata or {})
    tr.metadata["teleop_summary"] = summary
    tr.figures, tr.summary, tr.signals = figures, summary, signals
    return tr


def normalize(params: dict[str, Any], defaults: dict[str, Any]) -> dict[str, Any]:
    """Parse CLI strings for parameters whose default is None (the engine leaves them text)."""
    out = dict(params)
    for k, v in params.items():
        if defaults.get(k) is None and isinstance(v, str):
            out[k] = parse_value(k, v, None)
    return out


def result_signals(runs: dict) -> dict[str, np.ndarray]:
    """Flatten ``{case: {mode: TeleopResult}}`` into ``case/mode/signal`` arrays."""
    sig = {}
    for case, modes in runs.items():
        for mode, r in modes.items():
            if isinstance(r, dict):
                for k, v in r.items():
                    sig[f"{case}/{mode}/{k}"] = np.asarray(v)
                continue
            for k in ("t", "qref", "qref_delayed", "qm", "qs", "v", "dhat", "mismatch", "tau_m",
                      "tau_s", "d"):
                sig[f"{case}/{mode}/{k}"] = getattr(r, k)
    return sig


def loop_record(runs: dict) -> dict[str, Any]:
    """Measured times of every time-domain run of a study and ``stopped_early``.

    ``loop_wall_s`` sums the sample loops (``us_per_step`` per sample, ``loop_samples``),
    ``compile_s`` the kernel loads before them (the first run loads or compiles the kernel,
    the later ones find it loaded). ``stopped_early`` names the runs whose loop stopped on a
    non-finite sample (``None`` if none). Without time-domain runs (a frequency-domain
    study) nothing is timed or compiled and only ``stopped_early`` is given."""
    wall, samples, stopped = 0.0, 0, {}
    compile_s: float | None = None
    for case, modes in runs.items():
        for mode, r in modes.items():
            if not hasattr(r, "wall_s"):  # recorded signals, not a simulated loop
                continue
            wall += r.wall_s
            samples += len(r.t)
            if r.compile_s is not None:
                compile_s = (compile_s or 0.0) + r.compile_s
            if r.status != "ok":
                stopped[f"{case}/{mode}"] = r.status
    out: dict[str, Any] = {"stopped_early": stopped or None}
    if samples:
        out.update(loop_wall_s=wall, us_per_step=1e6 * wall / samples, loop_samples=samples)
    if compile_s is not None:
        out["compile_s"] = compile_s
    return out


def study_trajectory(res: Any, principal: Any | None) -> TeleopTrajectory:
    """``nsmb run`` trajectory of a study result ``res`` (``figures``, ``summary``, ``runs``):
    ``q = (q_m, q_s)``, ``u = (q̇_m, q̇_s)`` of the ``principal`` run, or one zero sample."""
    if principal is not None:
        r = principal
        t, q, u = r.t, np.column_stack([r.qm, r.qs]), np.column_stack([r.vm, r.vs])
    else:
        t, q, u = np.zeros(1), np.zeros((1, 2)), np.zeros((1, 2))
    return make_trajectory(t, q, u, figures=res.figures, summary=res.summary,
                           signals=result_signals(res.runs), metadata=loop_record(res.runs))


def replay_run_info(key: str, result, device: str) -> dict:
    """``metadata["replay_run"]`` for a study whose principal run is ``result`` (a
    :class:`nsmb.teleop.simulate.TeleopResult`) stored under ``key`` in ``teleop_runs.npz``:
    what the replay's schematic (:mod:`nsmb.viz.teleop`) reads to draw the delayed signals."""
    from nsmb.teleop.channel import as_delay_model

    cfg = result.config
    return {"run": key, "device": device, "Ts": float(cfg.Ts),
            "T1": float(as_delay_model(cfg.T1).nominal),
            "T2": float(as_delay_model(cfg.T2).nominal), "mode": str(cfg.mode)}
