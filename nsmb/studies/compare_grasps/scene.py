"""Scene ``compare-grasps``: fixed (welded) vs non-fixed (frictional contact) grasp of one disk.

The planar scene of the non-fixed grasp (two RR arms hanging from a ceiling hold a disk with
their fingertips, PD + gravity compensation (3.136), a step of ``step`` rad on link 2 of arm 1 at
``t_step``; ``nsmb.studies.nonfixed_grasp``) is run twice under the same controller, reference and
squeeze: once with each fingertip **welded** to the disk (engine bilateral constraints: the
fixed-grasp model of thesis §3.2.1 — forces *and* moments transmitted), once with **unilateral
Signorini–Coulomb contacts** (thesis §3.2.2). The commanded step — hence the commanded object
acceleration — is swept until the contact grasp slips or lets go.

Measured per step amplitude: object trajectory difference (centre, angle), slip distance
∫|γ_T| dt per fingertip, whether a contact opened (open in a step after the squeeze settled,
micro-releases merged: :mod:`nsmb.events`), squeeze (normal) force of each fingertip in both
models and the weld's moment, which a fingertip contact cannot carry.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nsmb.events import OPEN, RELEASE_MARGIN, contact_modes, slip_speed
from nsmb.model import Model, Pin, State, Weld
from nsmb.studies.nonfixed_grasp.control import grasp_arms, grasp_controller
from nsmb.studies.nonfixed_grasp.params import ARM_JOINTS, GraspParams, initial_state, s1_params

NAME = "compare-grasps"
#: Thresholds that decide "the rigid-grasp assumption no longer holds" (project choices [P]).
SLIP_TOL = 1e-4  # m of accumulated slip at either fingertip
DC_TOL = 1e-3  # m of object-centre difference between the two models
DPHI_TOL = 1e-2  # rad of object-angle difference

DEFAULTS: dict[str, Any] = {
    "steps": (0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.1, 0.2),
    "mu": 0.3,
    "delta_ref": 0.005,
    "t_step": 0.2,
    "fixed": "weld",
    "show": -1.0,
}


def build_model(p: GraspParams, grasp: str) -> Model:
    """The non-fixed grasp scene's engine model
    (:func:`nsmb.studies.nonfixed_grasp.scene.build_model`) with its fingertip contacts
    (``grasp="contact"``) or with each fingertip centre welded to the disk at its initial pose
    instead (``"weld"``: the fixed grasp, forces and moments; ``"pin"``:
    a bilateral point contact that lets the fingertip rotate)."""
    from nsmb.studies.nonfixed_grasp.scene import build_model as nonfixed_model

    if grasp not in ("contact", "weld", "pin"):
        raise ValueError(f"grasp must be 'contact', 'weld' or 'pin', got {grasp!r}")
    if p.contact != "rigid":
        raise ValueError(f"compare-grasps needs the rigid contact model, got contact={p.contact!r}")
    base = nonfixed_model(p)
    if grasp == "contact":
        return base
    arm1, arm3 = grasp_arms(p)
    q0, _ = initial_state(p)
    c, phi = q0[2:4], q0[4]
    Rt = np.array([[np.cos(phi), np.sin(phi)], [-np.sin(phi), np.cos(phi)]])  # R(φ)ᵀ
    cons = []
    for name, (i1, i2), chain in (("arm1", ARM_JOINTS[0], arm1), ("arm3", ARM_JOINTS[1], arm3)):
        tip = _tip(p, chain.base, q0[i1], q0[i2])
        b_pt = tuple(float(v) for v in Rt @ (tip - c))
        if grasp == "weld":
            cons.append(Weld(name, "disk", (p.l2, 0.0), b_pt, angle=float(q0[i1] + q0[i2] - phi)))
        else:
            cons.append(Pin(name, "disk", (p.l2, 0.0), b_pt))
    return Model(base.bodies, constraints=tuple(cons), gravity=base.gravity,
                 name=f"{NAME}/{grasp}")  # fmt: skip


def _tip(p: GraspParams, base, th1, th2) -> np.ndarray:
    base = np.asarray(base, dtype=float)
    th1, th12 = np.asarray(th1), np.asarray(th1) + np.asarray(th2)
    return np.stack(
        [base[0] + p.l1 * np.cos(th1) + p.l2 * np.cos(th12),
         base[1] + p.l1 * np.sin(th1) + p.l2 * np.sin(th12)], axis=-1,
    )  # fmt: skip


def grasp_forces(p: GraspParams, traj, grasp: str) -> tuple[np.ndarray, np.ndarray]:
    """Normal (squeeze) force of each fingertip on the disk (n_steps × 2, N, > 0 pushes) and the
    moment each weld applies to the disk (n_steps × 2, N m; zeros for contacts and pins).

    Contacts: Λ_N / h. Welds/pins: the engine's bilateral rows are (x, y) of p_arm − p_disk per
    constraint, then one angle row per weld; the impulse acts with + on the arm, − on the disk.
    """
    h = np.diff(traj.t)[:, None]
    n_steps = len(h)
    if grasp == "contact":
        return traj.lambda_n / h, np.zeros((n_steps, 2))
    qm = 0.5 * (traj.q[:-1] + traj.q[1:])
    fn = np.zeros((n_steps, 2))
    for i, ((i1, i2), base) in enumerate(zip(ARM_JOINTS, (p.base1, p.base3), strict=True)):
        n = qm[:, 2:4] - _tip(p, base, qm[:, i1], qm[:, i2])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        f_disk = -traj.lambda_b[:, 2 * i : 2 * i + 2] / h
        fn[:, i] = np.sum(f_disk * n, axis=1)
    mom = -traj.lambda_b[:, 4:6] / h if grasp == "weld" else np.zeros((n_steps, 2))
    return fn, mom


@dataclass
class PairResult:
    """One step amplitude: both trajectories and the comparison figures."""

    step: float
    fixed: Any
    contact: Any
    metrics: dict


def run_pair(p: GraspParams, t_final: float, *, fixed: str = "weld", solver: str = "prox",
             progress: bool = False) -> PairResult:  # fmt: skip
    """Simulate the fixed and the contact grasp under the same controller and reference."""
    from nsmb.simulate import simulate

    q0, u0 = initial_state(p)
    out = {}
    for g in (fixed, "contact"):
        out[g] = simulate(
            build_model(p, g), State(0.0, q0.copy(), u0.copy()), h=p.h, t_final=t_final,
            controller=grasp_controller(p), solver=solver, tol=p.tol, progress=progress,
            gap_tol=p.gap_tol,
        )  # fmt: skip
    return PairResult(
        p.step, out[fixed], out["contact"], pair_metrics(p, out[fixed], out["contact"], fixed)
    )


def pair_metrics(p: GraspParams, tf, tc, fixed: str = "weld") -> dict:
    """Comparison figures of one fixed/contact pair (see module docstring)."""
    d_c = np.linalg.norm(tf.q[:, 2:4] - tc.q[:, 2:4], axis=1)
    d_phi = np.abs(tf.q[:, 4] - tc.q[:, 4])
    h = np.diff(tc.t)[:, None]
    slip = np.sum(np.abs(tc.gamma_t) * h, axis=0)
    fn_c, _ = grasp_forces(p, tc, "contact")
    fn_f, mom_f = grasp_forces(p, tf, fixed)
    settle = tc.t[1:] > 0.05  # after the initial settling of the squeeze
    # opened: a contact open in a step after the settling, micro-releases merged (nsmb.events)
    modes = contact_modes(tc.lambda_n, slip_speed(tc.gamma_t, tc.lambda_n.shape[1]), tc.gap,
                          release_gap=p.gap_tol + RELEASE_MARGIN)
    opened = np.nonzero(settle & np.any(modes.mode == OPEN, axis=1))[0]
    slipping = np.cumsum(np.abs(tc.gamma_t) * h, axis=0).max(axis=1) > SLIP_TOL
    i_slip = np.nonzero(slipping)[0]
    # the squeeze before the step: after the settling of the squeeze (or the first half of
    # the pre-step window when the step comes earlier); None if the step is at t = 0
    pre = (tc.t[1:] > min(0.1, 0.5 * p.t_step)) & (tc.t[1:] < p.t_step)
    return {
        "step_rad": float(p.step),
        "max_dc_m": float(d_c.max()),
        "max_dphi_rad": float(d_phi.max()),
        "final_dc_m": float(d_c[-1]),
        "slip_m": [float(s) for s in slip],
        "slip_onset_t": float(tc.t[1 + i_slip[0]]) if len(i_slip) else None,
        "contact_opened": bool(len(opened)),
        "open_onset_t": float(tc.t[1 + opened[0]]) if len(opened) else None,
        "squeeze_before_step_contact_N": float(fn_c[pre].mean()) if pre.any() else None,
        "squeeze_before_step_fixed_N": float(fn_f[pre].mean()) if pre.any() else None,
        "min_fn_contact_N": float(fn_c[settle].min()),
        "max_fn_contact_N": float(fn_c[settle].max()),
        "min_fn_fixed_N": float(fn_f[settle].min()),
        "max_fn_fixed_N": float(fn_f[settle].max()),
        "max_weld_moment_Nm": float(np.abs(mom_f[settle]).max()),
        "rigid_assumption_holds": bool(
            slip.max() <= SLIP_TOL
            and not len(opened)
            and d_c.max() <= DC_TOL
            and d_phi.max() <= DPHI_TOL
        ),  # fmt: skip
        "unconverged_steps": int(tf.n_unconverged + tc.n_unconverged),
        "us_per_step": [
            float(tf.metadata.get("us_per_step", np.nan)),
            float(tc.metadata.get("us_per_step", np.nan)),
        ],  # fmt: skip
    }


def sweep(steps, *, t_final: float = 0.5, fixed: str = "weld", solver: str = "prox",
          **overrides: Any) -> list[PairResult]:  # fmt: skip
    """Run :func:`run_pair` for every step amplitude (rad) with the other parameters fixed."""
    if len(steps) == 0:
        raise ValueError("steps must contain at least one amplitude")
    t_step = float(overrides.get("t_step", s1_params().t_step))
    if not t_final > t_step:
        # the comparison measures what the grasps do after the step: a run that ends before
        # it has nothing to compare (and no settled window to take forces over)
        raise ValueError(f"t_final must exceed t_step = {t_step} s (the commanded step), "
                         f"got t_final={t_final}")
    return [run_pair(s1_params(step=float(s), **overrides), t_final, fixed=fixed, solver=solver)
            for s in steps]  # fmt: skip


def breakdown(results: list[PairResult]) -> dict:
    """The first swept amplitude at which each symptom appears (``None``: never)."""

    def first(pred):
        for r in results:
            if pred(r.metrics):
                return r.step
        return None

    return {
        "first_slip_step_rad": first(lambda m: max(m["slip_m"]) > SLIP_TOL),
        "first_open_step_rad": first(lambda m: m["contact_opened"]),
        "first_dc_step_rad": first(lambda m: m["max_dc_m"] > DC_TOL),
        "first_dphi_step_rad": first(lambda m: m["max_dphi_rad"] > DPHI_TOL),
        "rigid_assumption_fails_at_step_rad": first(lambda m: not m["rigid_assumption_holds"]),
    }


def _num(v: float | None) -> str:
    return "—" if v is None else f"{v:.2f}"


def table_markdown(results: list[PairResult]) -> str:
    """One row per step amplitude."""
    head = ("| step (rad) | max Δc (mm) | max Δφ (mrad) | slip 1 / 3 (mm) | contact opened (t) "
            "| squeeze pre-step contact / fixed (N) | normal force range contact (N) "
            "| normal force range fixed (N) | max weld moment (N m) | rigid OK |")  # fmt: skip
    rows = [head, "|" + "---|" * 10]
    for r in results:
        m = r.metrics
        op = f"yes ({m['open_onset_t']:.4f} s)" if m["contact_opened"] else "no"
        rows.append(
            f"| {m['step_rad']:.3f} | {1e3 * m['max_dc_m']:.3f} | {1e3 * m['max_dphi_rad']:.2f} "
            f"| {1e3 * m['slip_m'][0]:.3f} / {1e3 * m['slip_m'][1]:.3f} | {op} "
            f"| {_num(m['squeeze_before_step_contact_N'])} / "
            f"{_num(m['squeeze_before_step_fixed_N'])} "
            f"| {m['min_fn_contact_N']:.2f} … {m['max_fn_contact_N']:.2f} "
            f"| {m['min_fn_fixed_N']:.2f} … {m['max_fn_fixed_N']:.2f} "
            f"| {m['max_weld_moment_Nm']:.3f} | {'yes' if m['rigid_assumption_holds'] else 'no'} |"
        )
    return "\n".join(rows)


def write_outputs(results: list[PairResult], out: Path, params: dict) -> dict:
    """``compare_table.md``/``.csv``, ``compare_summary.json``, ``fig_compare_grasps.png`` and,
    per amplitude, both trajectories in ``pair_<k>_{fixed,contact}/`` (engine run files)."""
    from nsmb.studies.compare_grasps.figures import compare_figure

    out.mkdir(parents=True, exist_ok=True)
    (out / "compare_table.md").write_text(table_markdown(results) + "\n")
    keys = [k for k in results[0].metrics if not isinstance(results[0].metrics[k], list)]
    lines = [",".join(["slip1_m", "slip3_m", *keys])]
    for r in results:
        m = r.metrics
        lines.append(",".join([str(m["slip_m"][0]), str(m["slip_m"][1]),
                               *(str(m[k]) for k in keys)]))  # fmt: skip
    (out / "compare_table.csv").write_text("\n".join(lines) + "\n")
    summary = {"breakdown": breakdown(results), "thresholds": {"slip_m": SLIP_TOL, "dc_m": DC_TOL,
               "dphi_rad": DPHI_TOL}, "params": params,
               "pairs": [r.metrics for r in results]}  # fmt: skip
    (out / "compare_summary.json").write_text(json.dumps(summary, indent=1))
    compare_figure(results, _shown(results, params)).savefig(out / "fig_compare_grasps.png",
                                                             dpi=120)  # fmt: skip
    for k, r in enumerate(results):
        r.fixed.write_dir(out / f"pair_{k}_fixed")
        r.contact.write_dir(out / f"pair_{k}_contact")
    _write_replay_index(results, out, params)
    return summary


def _write_replay_index(results: list[PairResult], out: Path, params: dict) -> None:
    """``visual.json`` in every ``pair_*`` run (each replayable with ``nsmb replay``) and
    ``replay_group.json``: ``nsmb replay OUT`` lists the pairs and overlays the shown one."""
    from nsmb.viz.group import write_group
    from nsmb.viz.serialize import save_run_visual

    runs = []
    fixed = params.get("fixed", "weld")
    for k, r in enumerate(results):
        for tag, traj, label in (("fixed", r.fixed, f"{fixed} (fixed grasp)"),
                                 ("contact", r.contact, "frictional contacts")):
            d = f"pair_{k}_{tag}"
            save_run_visual(traj, out / d, name=f"{NAME} {d}")
            runs.append((d, f"step {r.step:g} rad, {label}"))
    k = _shown(results, params)
    write_group(out, f"{NAME}, step {results[k].step:g} rad", runs,
                [f"pair_{k}_contact", f"pair_{k}_fixed"], ["contact grasp", "fixed grasp"])


def _shown(results: list[PairResult], params: dict) -> int:
    """Index of the amplitude drawn in the time plots: ``show`` if set, else the first one at
    which the rigid-grasp assumption fails (else the largest)."""
    if params.get("show", -1.0) >= 0:
        return int(np.argmin([abs(r.step - params["show"]) for r in results]))
    b = breakdown(results)["rigid_assumption_fails_at_step_rad"]
    return len(results) - 1 if b is None else [r.step for r in results].index(b)


def _cli_run(params: dict, *, h: float, t_final: float, solver: str, progress: bool):
    """``nsmb run compare-grasps``: the sweep; returns the contact-grasp trajectory of the shown
    amplitude, whose ``write_dir`` also writes the table, the figure and every pair's runs.

    Its ``compile_s`` sums the kernel loads of every run of the sweep (the first run loads or
    compiles the engine's kernels, the later ones find them loaded); ``loop_wall_s`` is the
    shown run's loop, as ``steps``. Each ``pair_*`` run keeps its own figures."""
    steps = tuple(float(s) for s in params["steps"])
    over = {"mu": float(params["mu"]), "delta_ref": float(params["delta_ref"]),
            "t_step": float(params["t_step"]), "h": float(h)}  # fmt: skip
    results = sweep(steps, t_final=t_final, fixed=params["fixed"], solver=solver, **over)
    shown = results[_shown(results, params)].contact

    class _Run(type(shown)):  # the engine Trajectory, with the comparison files added
        def write_dir(self, out):  # type: ignore[override]
            out = super().write_dir(out)
            write_outputs(results, Path(out), {**params, "h": h, "t_final": t_final})
            return out

    run = _Run(**{f: getattr(shown, f) for f in shown.__dataclass_fields__})
    run.metadata["compare_breakdown"] = breakdown(results)
    # a copy: the shown pair's own run (pair_<k>_contact) keeps its own compile_s
    run.metadata = {**run.metadata, "compile_s": sum(
        t.metadata["compile_s"] for r in results for t in (r.fixed, r.contact))}
    return run


def _scene():
    from nsmb.studies.base import Scene

    return Scene(
        name=NAME,
        description="fixed (welded) vs non-fixed (frictional contact) planar disk grasp, "
        "swept over the commanded step until the contact grasp slips",
        defaults=DEFAULTS, h=4e-5, t_final=0.5, run=_cli_run,
        options=("h", "t_final", "solver"),
    )  # fmt: skip


SCENE = _scene()

