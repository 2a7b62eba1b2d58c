"""The FT-HIC scenes behind the engine's registry (``nsmb run ft-impedance-...``).

:func:`scene` builds a :class:`nsmb.studies.base.Scene` whose ``run`` simulates the Puma + wall
loop (:mod:`nsmb.studies.ft_impedance.study`) and returns an :class:`FTTrajectory`: an engine
:class:`~nsmb.trajectory.Trajectory` with the wall as one compliant contact (``gap``,
``kv_force``, impulses ``Λ_N = h × kv_force``, from the engine's per-step records), whose
``write_dir`` also writes the thesis-style figures, the Table 2.1 metrics (CSV, Markdown),
``config.json`` and the controller-side arrays (``ft_impedance.npz``). The wall is a force law,
not a contact problem: the per-step contact-solver record (``residual``, ``iterations``,
``method``, ``status``) is ``None``; what the step does solve, the set-valued joint friction
rows, is counted in ``stats.json`` (``unconverged_steps`` = ``friction_unconverged_steps``:
steps whose problem missed its tolerance).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from nsmb.events import detect_events
from nsmb.studies.base import Scene
from nsmb.studies.ft_impedance.result import ArmRun
from nsmb.studies.ft_impedance.study import FTImpedanceConfig, run
from nsmb.studies.ft_impedance.visual import ft_impedance_visual
from nsmb.trajectory import Trajectory

__all__ = ["FTTrajectory", "scene", "to_trajectory"]


@dataclass
class FTTrajectory(Trajectory):
    """Engine trajectory plus the FT-HIC run it came from (``arm``) and its ``config``."""

    arm: ArmRun | None = field(default=None, repr=False, compare=False)
    config: FTImpedanceConfig | None = field(default=None, repr=False, compare=False)

    @property
    def n_unconverged(self) -> int | None:
        """Steps whose joint-friction solve missed its tolerance (the loop's only solver)."""
        if "friction_unconverged" not in self.metadata:
            return None
        return int(self.metadata["friction_unconverged"])

    def stats(self) -> dict[str, Any]:
        """The engine's ``stats.json`` plus ``friction_unconverged_steps`` and
        ``guard_count`` (controller guard activations)."""
        st = super().stats()
        st["friction_unconverged_steps"] = self.n_unconverged
        st["guard_count"] = self.metadata.get("guard_count")
        return st

    def write_dir(self, out: str | Path) -> Path:
        """The engine's files, then figures, metrics, ``ft_impedance.npz`` and the
        robustness quantities of Sec. 2.6 (``robustness.json``/``.npz``)."""
        from nsmb.studies.ft_impedance.report import metrics, save_figures, write_metrics
        from nsmb.studies.ft_impedance.study import robustness_outputs

        out = super().write_dir(out)
        if self.arm is not None and self.config is not None:
            self.arm.save(str(out / "ft_impedance.npz"))
            (out / "config.json").write_text(json.dumps(asdict(self.config), indent=2))
            write_metrics({self.config.controller: metrics(self.arm)}, out / "metrics")
            robustness_outputs(self.arm, self.config, out)
            save_figures(self.arm, out, title=f"{self.config.study}, {self.config.controller}, "
                                                f"uncertainty {self.config.uncertainty:g}")
        return out


def to_trajectory(res: ArmRun, cfg: FTImpedanceConfig) -> FTTrajectory:
    """Map an engine run (``every = 1``) onto the engine's trajectory layout: the states at
    the step boundaries, the wall's gap at ``q_M``, its force and normal velocity per step."""
    from nsmb.studies.ft_impedance.report import metrics

    if cfg.every != 1:
        raise ValueError(f"every must be 1 for an engine trajectory, got {cfg.every}")
    h = cfg.h
    q, u = res.meta["q_steps"], res.meta["u_steps"]
    n = len(q) - 1
    gap = np.asarray(res.meta["gap"], dtype=float)[:, None]   # n·p(q_M) + a4 of the wall
    f = np.asarray(res.meta["kv_force"], dtype=float)[:, None]  # the engine's wall force
    gamma_n = np.asarray(res.meta["gamma_n"])[:, None]        # n·J(q_M) u_E
    gamma_pre = np.vstack(([[0.0]], gamma_n[:-1]))
    lam = f * h
    zeros = np.zeros((n, 1))
    meta: dict[str, Any] = {
        "h": h, "loop_wall_s": res.wall_s, "us_per_step": 1e6 * res.wall_s / max(n, 1),
        "compile_s": res.meta.get("compile_s"), "integrator": res.meta.get("integrator"),
        "loop": cfg.loop, "guard_count": res.guard_count,
        "friction_unconverged": res.friction_unconverged, "table_2_1": metrics(res),
    }
    return FTTrajectory(
        t=h * np.arange(n + 1), q=q, u=u, lambda_n=lam, lambda_t=zeros.copy(), gap=gap,
        gamma_n=gamma_n, gamma_t=zeros.copy(), gamma_n_pre=gamma_pre,
        lambda_b=np.zeros((n, 0)), kv_force=f, residual=None, iterations=None,
        method=None, status=None, n_active=(f[:, 0] > 0).astype(np.int64),
        # contact closing/opening only: a compliant wall has no impacts
        # (no Zeno behaviour, Sec. 2.7)
        events=detect_events(h * np.arange(n + 1), lam, gamma_n, zeros,
                             np.zeros_like(gamma_pre), ["wall"]),
        metadata=meta, contact_labels=["wall"], arm=res, config=cfg,
        lambda_f=res.meta.get("lambda_f"))


_SKIP = {"study", "h", "t_final"}


def scene(study: str) -> Scene:
    """The registry entry for ``study`` (``"setpoint"`` or ``"tracking"``)."""
    base = FTImpedanceConfig(study=study)
    defaults = {f.name: getattr(base, f.name) for f in fields(FTImpedanceConfig)
                if f.name not in _SKIP}

    def run_fn(params: dict, *, h: float, t_final: float, solver: str = "prox",
               progress: bool = False) -> FTTrajectory:
        cfg = FTImpedanceConfig(study=study, h=h, t_final=t_final, **params)
        return to_trajectory(run(cfg), cfg)

    desc = {"setpoint": "Puma 560 FT-HIC vs linear HIC: approach, contact, -10 N set-point "
                        "(thesis §2.7 study 1, App. B.1)",
            "tracking": "Puma 560 FT-HIC vs linear HIC: tracking in contact, sinusoidal force "
                        "(thesis §2.7 study 2, Table 2.1)"}[study]
    return Scene(name=f"ft-impedance-{study}", description=desc, defaults=defaults,
                 run=run_fn, h=base.h, t_final=base.duration,
                 options=("h", "t_final"), visual=ft_impedance_visual)
