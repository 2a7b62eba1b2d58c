"""Thesis §3.4.1 (Figs. 3.6–3.7) under the weld stabilisation gain β: what each β changes.

The weld rows impose ``W_Bᵀ u_E = −(2β/h) g_B(q_M)``; the midpoint error propagates as
``g_B(q_M') = (1 − 2β) g_B(q_M) + O(h²)`` (:mod:`nsmb.spatial.step`). For each β:

* ``grasp``: the fixed-grasp scene (thesis §3.4.1) at each ``h`` (records every 1 ms): the
  summary figures the docs compare with figs. 3.6–3.7 (motion errors, transient, contact force,
  internal wrench errors at the end), closure drift, prox sweeps, µs/step;
* ``pendulum``: the welded pendulum of ``tests/fixed`` (0.5 rad, ball welded 5 cm off centre),
  free for ``t_pend`` s at h = 1e-3, 5e-4, 2.5e-4: period, max drift at ``q_E``, max and
  alternating part of the midpoint error (:func:`nsmb.spatial.diagnostics.midpoint_weld_errors`);
  then dropped onto a rigid frictionless floor (2 s, h = 1e-3): final speed, fraction of steps
  with Λ_N = 0 after 0.5 s, final gap and weld error;
* ``planar``: the planar engine's welded RR arm falling onto a rigid floor (μ = 0.3, 2 s,
  h = 1e-3): max speed after 1 s, final weld error.

Usage::

    python problems/fixed_grasp_beta.py --out results/fixed-grasp-beta \
        [--set beta=1,0.5,0 h=1e-4,5e-5,2.5e-5 t_final=1.0 t_pend=5.0 grasp=1 pendulum=1 planar=1]

Writes ``fixed_grasp_beta.json`` (one row per case) and prints each row as it is measured.
"""

from __future__ import annotations

import json
from pathlib import Path

try:  # imported as problems.NAME (tests) or run as a script (problems/ on sys.path)
    from problems import _cli
except ModuleNotFoundError:
    import _cli

import numpy as np  # noqa: E402

GRASP_KEYS = ("motion_max_dchi", "motion_max_dphi", "contact_max_df_I", "contact_max_dmu_I",
              "contact_force_1pct_settled_t", "end_h_ext_z", "end_dchi", "end_dphi",
              "end_df_I", "end_dmu_I", "us_per_step")


def grasp_rows(betas, hs, t_final: float) -> list[dict]:
    """The fixed-grasp scene for every (β, h)."""
    from nsmb.studies.fixed_grasp.scene import simulate, summarize

    rows = []
    for beta in betas:
        for h in hs:
            # prox: the table shows how β and the prox tolerance interact
            res, p = simulate(h=h, t_final=t_final, bilateral_beta=beta, solver="prox",
                              record_every=max(1, round(1e-3 / h)))
            s = summarize(res, f_contact=p["f_contact"], b_env=p["b_env"])
            e = s["engine"]
            rows.append({"case": "grasp", "beta": beta, "h": h, "status": s["status"],
                         **{k: s.get(k) for k in GRASP_KEYS},
                         "max_drift_p": e["max_drift_p"], "max_drift_R": e["max_drift_R"],
                         "mean_sweeps": e["mean_iterations"]})
    return rows


def _pendulum(off: float, q0: float):
    # the test suite's fixture (tests/fixed/test_spatial_step.py), so that the figures are
    # those of the tests' pendulum
    from tests.fixed.test_spatial_step import _welded_pendulum

    m, s0, _ = _welded_pendulum(q0=q0, off=off)
    return m, s0, m.chains[0]


def _period(t, x):
    """Twice the mean time between zero crossings (linear interpolation); None with fewer
    than two half-periods in the run."""
    i = np.nonzero(np.diff(np.sign(x)))[0]
    if len(i) < 3:
        return None
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return float(2 * np.mean(np.diff(tc)))


def pendulum_rows(betas, t_pend: float) -> list[dict]:
    """The welded pendulum, free and on a rigid floor, for every β."""
    from nsmb.robots import ee_pose
    from nsmb.spatial import Frame, PointContact, SpatialModel, simulate
    from nsmb.spatial.diagnostics import alternating_part, midpoint_weld_errors

    rows = []
    m, s0, _ = _pendulum(0.05, -np.pi / 2 + 0.5)
    for beta in betas:
        for h in (1e-3, 5e-4, 2.5e-4):
            r = simulate(m, s0, h=h, t_final=t_pend, beta=beta)
            gM = midpoint_weld_errors(m, r.q, r.u, h)
            rows.append({"case": "pendulum-free", "beta": beta, "h": h, "status": r.status,
                         "period_s": _period(r.t, r.q[:, 0] + np.pi / 2),
                         "max_drift_E_m": float(r.drift[:, 0].max()),
                         "max_midpoint_error": float(np.abs(gM).max()),
                         "midpoint_alternating": float(alternating_part(gM[10:]).max()),
                         "us_per_step": r.us_per_step})
    mf0, sf, ch = _pendulum(0.0, -np.pi / 2 + 0.5)
    z_floor = ee_pose(ch, [-np.pi / 2 + 0.3])[2, 3] - 0.05
    floor = PointContact(Frame.body(0), 0.05, (0, 0, z_floor), (0, 0, 1))
    mf = SpatialModel(chains=mf0.chains, bodies=mf0.bodies, welds=mf0.welds, contacts=(floor,))
    for beta in betas:
        h = 1e-3
        r = simulate(mf, sf, h=h, t_final=2.0, beta=beta)
        rest = r.t[1:] > 0.5
        rows.append({"case": "pendulum-floor", "beta": beta, "h": h, "status": r.status,
                     "u_end": float(np.abs(r.u[-1]).max()),
                     "zero_lambda_n_fraction": float(np.mean(r.lambda_n[rest, 0] == 0.0)),
                     "gap_end_m": float(r.gap[-1, 0]), "weld_end_m": float(r.drift[-1, 0])})
    return rows


def planar_rows(betas) -> list[dict]:
    """The planar welded arm on a rigid frictional floor, for every β."""
    from nsmb.model import ChainBody, Contact, Disk, HalfPlane, Model, RigidBody, State, Weld
    from nsmb.robots.planar import planar_rr
    from nsmb.simulate import simulate

    chain = planar_rr(base=(0.0, 0.5))
    q_arm = np.array([-1.3, 0.5])
    tip = chain.point(q_arm)
    model = Model(bodies=(ChainBody("arm", chain), RigidBody("disk", 0.5, 0.0025, Disk(0.1))),
                  obstacles=(HalfPlane("ground", (0.0, tip[1] - 0.1 - 1e-3)),),
                  contacts=(Contact("disk", "ground", mu=0.3),),
                  constraints=(Weld("arm", "disk", (0.3, 0.0), (0.0, 0.0),
                                    float(q_arm.sum())),))
    rows = []
    for beta in betas:
        tr = simulate(model, State(0.0, [*q_arm, *tip, 0.0], np.zeros(5)), h=1e-3, t_final=2.0,
                      bilateral_beta=beta)
        weld = np.linalg.norm(chain.point(tr.q[-1, :2]) - tr.q[-1, 2:4])
        rows.append({"case": "planar-floor", "beta": beta, "h": 1e-3,
                     "unsolved": int(tr.n_unconverged),
                     "u_max_after_1s": float(np.abs(tr.u[tr.t > 1.0]).max()),
                     "weld_end_m": float(weld)})
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run every case of the ``--set`` lists; write and print the results."""
    a = _cli.parser(__doc__, "results/fixed-grasp-beta").parse_args(argv)
    path, v = a.out, _cli.number_lists(a.set, {"beta": "1,0.5,0", "h": "1e-4,5e-5,2.5e-5",
                                        "t_final": "1.0", "t_pend": "5.0", "grasp": "1",
                                        "pendulum": "1", "planar": "1"})
    betas = v["beta"]
    for b in betas:
        if not 0.0 <= b <= 1.0:
            raise SystemExit(f"beta must be in [0, 1], got {b}")
    rows: list[dict] = []
    parts = (("grasp", lambda: grasp_rows(betas, v["h"], v["t_final"][0])),
             ("pendulum", lambda: pendulum_rows(betas, v["t_pend"][0])),
             ("planar", lambda: planar_rows(betas)))
    for name, run in parts:
        if v[name][0]:
            for row in run():
                print(json.dumps(row), flush=True)
                rows.append(row)
    out = Path(path)
    out.mkdir(parents=True, exist_ok=True)
    (out / "fixed_grasp_beta.json").write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
