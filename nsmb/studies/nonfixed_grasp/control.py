"""The non-fixed grasp's controller: (3.136) on both arms with the §8.6 step reference."""

from __future__ import annotations

from nsmb.control.pd import PDGravityController, StepReference
from nsmb.robots.planar import PlanarChain, planar_rr
from nsmb.studies.nonfixed_grasp.params import ARM_JOINTS, GraspParams, reference_joints

#: Actuated joints in ``q`` (manipulator 1, then manipulator 3).
JOINTS: tuple[int, int, int, int] = (*ARM_JOINTS[0], *ARM_JOINTS[1])


def grasp_arms(p: GraspParams) -> tuple[PlanarChain, PlanarChain]:
    """Manipulators 1 and 3 as :func:`nsmb.robots.planar.planar_rr` chains (§8.3, §8.5)."""
    kw = dict(lc1=p.lc1, lc2=p.lc2, I1=p.I1, I2=p.I2, gravity=p.g)
    return (planar_rr(p.l1, p.l2, p.m1, p.m2, base=p.base1, name="manipulator 1", **kw),
            planar_rr(p.l1, p.l2, p.m1, p.m2, base=p.base3, name="manipulator 3", **kw))


def grasp_reference(p: GraspParams) -> StepReference:
    """Joint reference of §8.6: squeeze targets, plus ``step`` on ``step_joint`` at ``t_step``."""
    steps = ()
    if p.step != 0.0:
        steps = ((p.t_step, JOINTS.index(p.step_joint), p.step),)
    return StepReference(tuple(reference_joints(p)), steps)


def grasp_controller(p: GraspParams) -> PDGravityController:
    """PD + gravity compensation (3.136), ``K_p = Kp·I₂``, ``K_d = Kd·I₂`` on each arm.

    ``g_i`` is each arm's own gravity torque (the disk's weight is not compensated).
    """
    arm1, arm3 = grasp_arms(p)
    chains = ((ARM_JOINTS[0][0], arm1), (ARM_JOINTS[1][0], arm3))
    return PDGravityController(7, JOINTS, p.Kp, p.Kd, grasp_reference(p), planar_chains=chains)
