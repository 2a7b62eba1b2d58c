"""One controller contract (docs/control.md): every nsmb controller has ``reset()`` and
``__call__(t, q, u, sensors)`` and no second entry point; the page's user-written controller
runs as printed and does what it says."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import numpy as np
import pytest

from nsmb.control.base import SampleClock, Sensors
from nsmb.control.cooperative import CascadeController
from nsmb.control.ft_impedance import HybridImpedanceController
from nsmb.control.pd import PDGravityController
from nsmb.teleop.arm import TeleopArmController
from nsmb.teleop.controllers import ImpactMaster, PerrSlave

DOC = Path(__file__).resolve().parents[1] / "docs" / "control.md"


def _example() -> str:
    text = DOC.read_text(encoding="utf-8")
    section = text.split("## Writing a controller", 1)[1]
    return re.findall(r"^```python\n(.*?)^```", section, flags=re.M | re.S)[0]


CONTROLLERS = (PDGravityController, HybridImpedanceController, CascadeController, ImpactMaster,
               PerrSlave, TeleopArmController)


@pytest.mark.parametrize("cls", CONTROLLERS, ids=lambda c: c.__name__)
def test_every_controller_has_the_one_contract(cls):
    assert callable(cls.reset)
    assert list(inspect.signature(cls.__call__).parameters)[:5] == ["self", "t", "q", "u",
                                                                     "sensors"]
    assert not hasattr(cls, "step")  # the former per-sample protocol step(k, meas, received)


def test_sample_clock():
    c = SampleClock(1e-3)
    assert list(c.due(0.0)) == [0] and list(c.due(0.5e-3)) == []
    assert list(c.due(3e-3)) == [1, 2, 3]  # k * T in floating point counts as sample k
    assert list(c.due(2e-3)) == []  # time going back runs nothing
    c.reset()
    assert list(c.due(0.9999e-3)) == [0]
    with pytest.raises(ValueError, match="period"):
        SampleClock(0.0)


def test_the_documented_sampled_pd_holds_its_output_and_reaches_the_reference():
    ns: dict = {}
    exec(compile(_example(), str(DOC), "exec"), ns)  # noqa: S102 - the documentation's code
    traj, ctrl = ns["traj"], ns["ctrl"]
    # PD + exact gravity compensation: the equilibrium is the reference (ω ≈ 7.7 rad/s,
    # ζ ≈ 0.5, so the error after 2 s is below 1e-2 rad)
    assert np.max(np.abs(traj.q[-1] - [0.6, -0.9])) < 1e-2
    # 1 kHz samples under a 0.1 ms step: 2000 samples (0 … 1999) over the 2 s run, and the
    # actuation held for 10 steps: the applied torque changes only every 10th step
    assert ctrl._clock.k == 1999
    ctrl.reset()
    taus = [ctrl(t, np.array([0.1, 0.2]) + t, np.zeros(2), Sensors(h=1e-4))
            for t in 0.5e-4 + 1e-4 * np.arange(25)]
    changed = [k for k in range(1, 25) if not np.array_equal(taus[k], taus[k - 1])]
    assert changed == [10, 20]
