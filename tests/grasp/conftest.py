"""Shared full runs of the non-fixed grasp on the engine (computed once per session).

Both scenarios run to 1.4 s: the scenarios' duration is 1.0 s (the prototype's regression
numbers are read at t = 1 s), and the slow final settling mode (‖u‖ decays ≈ e^{-25 t}) only meets
the
A8/A9 rest bound ‖u‖ < 1e-6 after ≈ 1.15 s (S1) and ≈ 1.35 s (S2).
"""

import pytest

from nsmb.studies.nonfixed_grasp.checks import step_data
from nsmb.studies.nonfixed_grasp.scene import scenario_params, simulate_grasp

T_RUN = 1.4


class Run:
    def __init__(self, scenario, **overrides):
        self.p = scenario_params(scenario, t_final=T_RUN, **overrides)
        self.traj = simulate_grasp(self.p)
        self.s = step_data(self.p, self.traj)

    def index(self, t):
        """Index of the state at time ``t`` on the step grid."""
        return int(round(t / self.p.h))


@pytest.fixture(scope="session")
def s1_run():
    return Run("S1")


@pytest.fixture(scope="session")
def s2_run():
    return Run("S2")
