"""The non-fixed grasp's controller: (3.136) on both arms with the §8.6 step reference."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from nsmb.control.pd import PDGravityController, StepReference
from nsmb.scenes.nonfixed_grasp_kinematics import arm_gravity
from nsmb.scenes.nonfixed_grasp_params import ARM_JOINTS, GraspParams, reference_joints

#: Actuated joints in ``q`` (manipulator 1, then manipulator 3).
JOINTS: tuple[int, int, int, int] = (*ARM_JOINTS[0], *ARM_JOINTS[1])


def grasp_reference(p: GraspParams) -> StepReference:
    """Joint reference of §8.6: squeeze targets, plus ``step`` on ``step_joint`` at ``t_step``."""
    steps = ()
    if p.step != 0.0:
        steps = ((p.t_step, JOINTS.index(p.step_joint), p.step),)
    return StepReference(tuple(reference_joints(p)), steps)


def grasp_controller(p: GraspParams) -> PDGravityController:
    """PD + gravity compensation (3.136) with ``K_p = Kp·I₂``, ``K_d = Kd·I₂`` on each arm."""
    i1, i3 = list(ARM_JOINTS[0]), list(ARM_JOINTS[1])

    def gravity(q: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.concatenate([arm_gravity(p, q[i1]), arm_gravity(p, q[i3])])

    return PDGravityController(7, JOINTS, p.Kp, p.Kd, grasp_reference(p), gravity)
