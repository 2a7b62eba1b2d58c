"""The numba kernels agree with their plain-numpy twins (controller step, closed-chain solve)."""

import numpy as np

from nsmb.control.cooperative import CascadeController
from nsmb.studies.fixed_grasp.object import KelvinVoigtPlane, SphereObject
from nsmb.studies.fixed_grasp.setup import CHI_O0, R_O0, initial_joints
from nsmb.studies.fixed_grasp.system import FixedGraspSystem
from nsmb.studies.fixed_grasp.task import FixedGraspTask
from tests.fixed.oracle_accel import simulate_joint_space


def _run(arm_pair, use_kernel, t_final=0.01):
    env = KelvinVoigtPlane()
    task = FixedGraspTask(x_env_z=env.x_env_z)
    q0 = initial_joints()
    system = FixedGraspSystem(tuple(arm_pair), SphereObject(), env, q0, CHI_O0, R_O0)
    ctrl = CascadeController(
        arm_pair, q0, CHI_O0, R_O0, task.commanded, task.squeeze, use_kernel=use_kernel
    )
    return simulate_joint_space(
        system, ctrl, h=1e-4, t_final=t_final, record_every=5, use_kernel=use_kernel
    )


def test_kernel_and_numpy_paths_agree(arm_pair):
    a, b = _run(arm_pair, True), _run(arm_pair, False)
    assert a.status == b.status == "ok"
    for key in ("q", "u", "chi_o", "nu_o", "h", "h_s", "h_I", "x_od"):
        np.testing.assert_allclose(getattr(a, key), getattr(b, key), rtol=1e-9, atol=1e-11)
