"""Result records say what was measured: unmeasured solver figures are absent (``None`` /
``null``), never zeros; loops stop on non-finite values with a flagged status; timings are
measured."""

import dataclasses
import json

import numpy as np

from nsmb.studies.teleop.trajectory import study_trajectory
from nsmb.teleop.cases import TABLE41_NOMINAL
from nsmb.teleop.simulate import TeleopConfig, simulate_teleop
from nsmb.trajectory import UNMEASURED, Trajectory

TS = 1e-3


def _teleop_cfg():
    P = TABLE41_NOMINAL
    return TeleopConfig(P, P, P, P, eps=0.25, Ts=TS, T1=0.25, T2=0.25, L=0.25, mode="impact",
                        A0=(8.5, 1.0), n=3, T0=2.0)


class _Study:
    """The three attributes :func:`study_trajectory` reads from a study result."""

    def __init__(self, runs):
        self.runs, self.figures, self.summary = runs, {}, {}


def test_teleop_record_absent_solver_and_measured_timing(tmp_path):
    """teleop-delay / teleop-robots: no per-step solver record (None, not zeros), the loop
    time measured."""
    r = simulate_teleop(_teleop_cfg(), np.ones(2001))
    assert r.ok and r.wall_s > 0.0
    tr = study_trajectory(_Study({"case": {"impact": r}}), r)
    for k in UNMEASURED:
        assert getattr(tr, k) is None
    st = tr.stats()
    for k in ("unconverged_steps", "max_iterations", "mean_iterations", "max_residual",
              "steps_with_contact_problem", "lemke_steps"):
        assert st[k] is None, k
    assert st["loop_wall_s"] == r.wall_s and st["us_per_step"] == 1e6 * r.wall_s / 2001
    # the kernel load before the loop, timed apart from it
    assert r.compile_s is not None and r.compile_s >= 0.0
    assert st["compile_s"] == r.compile_s
    assert tr.metadata["stopped_early"] is None
    # the file leaves them out, stats.json says null, and a reload gives None back
    out = tr.write_dir(tmp_path)
    with np.load(out / "trajectory.npz") as z:
        assert not set(UNMEASURED) & set(z.files)
    js = json.loads((out / "stats.json").read_text())
    assert js["max_residual"] is None and js["unconverged_steps"] is None
    back = Trajectory.load(out / "trajectory.npz")
    assert all(getattr(back, k) is None for k in UNMEASURED)
    np.testing.assert_array_equal(back.q, tr.q)


def test_teleop_study_times_kernel_loads_of_every_loop_and_none_without_loops():
    """A study sums the kernel loads of its sample loops into ``compile_s``, as it sums the
    loops into ``loop_wall_s``; a frequency-domain study runs no loop: both are null."""
    a = simulate_teleop(_teleop_cfg(), np.ones(501))
    b = simulate_teleop(_teleop_cfg().with_(mode="smith"), np.ones(501))
    st = study_trajectory(_Study({"case": {"impact": a, "smith": b}}), a).stats()
    assert st["compile_s"] == a.compile_s + b.compile_s
    assert st["loop_wall_s"] == a.wall_s + b.wall_s
    st = study_trajectory(_Study({}), None).stats()
    assert st["compile_s"] is None and st["loop_wall_s"] is None


def test_teleop_cold_compile_is_in_compile_s_not_in_the_loop(tmp_path):
    """With an empty numba cache the sample loop's kernel compiles before the timed loop: in a
    fresh process, ``compile_s`` (a cold compile of the loop and its filter kernels, seconds)
    exceeds the 2001-sample loop (about 0.5 ms) many times over. The factor 20 leaves room
    for a loaded machine, which slows both."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = ("import json, numpy as np\n"
            "from tests.reliability.test_result_records import _teleop_cfg\n"
            "from nsmb.teleop.simulate import simulate_teleop\n"
            "r = simulate_teleop(_teleop_cfg(), np.ones(2001))\n"
            "print(json.dumps([r.compile_s, r.wall_s]))\n")
    root = Path(__file__).resolve().parents[2]
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"),
           "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    compile_s, wall_s = json.loads(out.stdout.strip().splitlines()[-1])
    assert compile_s > 20.0 * wall_s, (compile_s, wall_s)


def test_teleop_loop_stops_on_non_finite():
    """A disturbance of 1e308 overflows the slave's control: the loop stops there, flags
    it, and leaves the unsimulated samples NaN (not zeros)."""
    d = np.zeros(3001)
    d[1000:] = 1e308
    r = simulate_teleop(_teleop_cfg(), np.ones(3001), d)
    assert not r.ok and r.status.startswith("non-finite at t=")
    k = int(r.status.split("sample ")[1].split()[0])
    assert 1000 <= k < 3000
    assert np.all(np.isfinite(r.qm[:k])) and np.all(np.isnan(r.qm[k + 1:]))
    tr = study_trajectory(_Study({"case": {"impact": r}}), r)
    assert tr.metadata["stopped_early"] == {"case/impact": r.status}


def test_ft_record_absent_solver_and_friction_count_in_stats():
    """ft-impedance: no contact-solver record (None, not zeros); its friction solver's
    unconverged steps are in stats.json."""
    from nsmb.studies.ft_impedance.scene import to_trajectory
    from nsmb.studies.ft_impedance.study import FTImpedanceConfig, run

    cfg = FTImpedanceConfig(study="setpoint", t_final=0.01, loop="spatial",
                            uncertainty=0.5, controller="linear")
    res = run(cfg)
    tr = to_trajectory(res, cfg)
    assert all(getattr(tr, k) is None for k in UNMEASURED)
    st = tr.stats()
    assert st["max_residual"] is None and st["max_iterations"] is None
    assert st["friction_unconverged_steps"] == res.friction_unconverged
    assert st["unconverged_steps"] == res.friction_unconverged
    # the count is the run's, carried through (not a constant)
    tr3 = to_trajectory(dataclasses.replace(res, friction_unconverged=3), cfg)
    assert tr3.stats()["unconverged_steps"] == 3 and tr3.n_unconverged == 3
    assert st["loop_wall_s"] == res.wall_s > 0
    assert st["compile_s"] == res.meta["compile_s"] >= 0  # the engine loop's load


def test_ft_task_space_loop_stops_on_non_finite():
    """The decoupled FT task-space loop (N1) stops when its state overflows, and rejects a
    non-finite initial state by name."""
    import pytest

    from nsmb.control.ft_impedance import ImpedanceGains
    from tests.ft.oracle_taskspace import simulate_taskspace

    g = ImpedanceGains.linear()
    with pytest.raises(FloatingPointError, match="diverged at step 1 "):
        simulate_taskspace(g, omega0=(1e200, 0.0, 0.0), t_final=0.01, h=1e-5, every=10)
    with pytest.raises(ValueError, match="omega0 must be finite"):
        simulate_taskspace(g, omega0=(np.nan, 0.0, 0.0), t_final=0.01)


def test_teleop_contact_kernel_load_leaves_the_run_unchanged():
    """teleop-contact times its controller's kernel load apart from the engine's loop
    (``controller_compile_s``, part of ``compile_s``); the controller is reset after that
    call, so the run is the one a fresh controller gives, bit for bit."""
    from nsmb.simulate import simulate
    from nsmb.studies.teleop import contact

    h, t_final = 5e-4, 0.6  # past t_start = 0.5 s, where the stroke begins
    tr = contact.run({}, h=h, t_final=t_final)
    c = tr.metadata["controller_compile_s"]
    assert c is not None and c >= 0.0
    assert tr.metadata["compile_s"] >= c
    p = dict(contact.DEFAULTS)
    setup = contact.build(p)
    ref = simulate(setup.model, setup.state0, h=h, t_final=t_final,
                   controller=setup.controller)
    np.testing.assert_array_equal(tr.q, ref.q)
    np.testing.assert_array_equal(tr.u, ref.u)
    assert tr.q.shape[0] == round(t_final / h) + 1
