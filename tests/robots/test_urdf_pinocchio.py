"""URDF robots: nsmb's loader and kernels against Pinocchio's own URDF parser and algorithms.

The Franka Panda and the UR5 of ``example-robot-data`` are read twice, by
:func:`nsmb.robots.load_urdf` (``yourdfpy``) and by ``pinocchio.buildModelFromUrdf``
(urdfdom). The Panda's two finger joints are locked at 0 in Pinocchio's reduced model, as
nsmb's loader holds off-path joints. At 20 seeded random ``(q, q̇, q̈)`` the mass matrix, the
bias forces ``C q̇ + g`` (RNEA at ``q̈ = 0``), the RNEA torques, the end-effector frame's
position and its linear Jacobian agree to 1e-9 relative to the magnitude of the Pinocchio
value (max-abs error / max-abs entry). The worst ratios are printed (``pytest -s``).
A seeded random URDF with prismatic joints, unaligned axes, rotated origins and full
inertia tensors is compared the same way (with the full 6-row Jacobian).
"""

from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from nsmb.robots import dynamics as D
from nsmb.robots.urdf import load_urdf

pin = pytest.importorskip("pinocchio")

RTOL = 1e-9
N_SAMPLES = 20

# robot: (file below example-robot-data's robots/, end-effector link)
ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
}


def _robots_dir() -> Path:
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
    return Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


def _pinocchio_arm(path: Path, joint_names: tuple[str, ...]):
    full = pin.buildModelFromUrdf(str(path))
    lock = [full.getJointId(nm) for nm in full.names[1:] if nm not in joint_names]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    assert tuple(model.names[1:]) == joint_names  # same joints, same order
    return model


def _rel(actual, expected):
    return np.max(np.abs(actual - expected)) / max(np.max(np.abs(expected)), 1e-12)


@pytest.mark.parametrize("robot", list(ROBOTS))
def test_urdf_robot_against_pinocchio(robot):
    rel_file, tip = ROBOTS[robot]
    path = _robots_dir() / rel_file
    ch = load_urdf(path, tip_link=tip)
    model = _pinocchio_arm(path, ch.joint_names)
    data = model.createData()
    fid = model.getFrameId(tip)
    np.testing.assert_allclose(ch.gravity, model.gravity.linear, rtol=0, atol=0)
    rng = np.random.default_rng(2026)
    worst = dict.fromkeys(("M", "bias", "rnea", "position", "J_linear"), 0.0)
    for _ in range(N_SAMPLES):
        q = rng.uniform(-np.pi, np.pi, ch.n)
        qd = rng.normal(0.0, 1.5, ch.n)
        qdd = rng.normal(0.0, 2.0, ch.n)
        M_pin = pin.crba(model, data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        b_pin = pin.rnea(model, data, q, qd, np.zeros(ch.n)).copy()
        tau_pin = pin.rnea(model, data, q, qd, qdd).copy()
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        p_pin = data.oMf[fid].translation.copy()
        J_pin = pin.computeFrameJacobian(model, data, q, fid,
                                         pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        M, b = D.mass_bias(ch, q, qd)
        errs = {"M": _rel(M, M_pin), "bias": _rel(b, b_pin),
                "rnea": _rel(D.rnea(ch, q, qd, qdd), tau_pin),
                "position": _rel(D.ee_pose(ch, q)[:3, 3], p_pin),
                "J_linear": _rel(D.jacobian(ch, q)[:3], J_pin)}
        assert _rel(D.crba(ch, q), M_pin) <= RTOL
        for k, e in errs.items():
            assert e <= RTOL, f"{robot} {k}: relative error {e:.3e} > {RTOL}"
            worst[k] = max(worst[k], e)
    print(f"\n{robot} ({ch.n} joints): worst relative error over {N_SAMPLES} samples: "
          + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))


def _random_urdf(path: Path, seed: int = 11) -> Path:
    """Six joints R P R P R R with random unit axes, origins (xyz, rpy) and inertias."""
    rng = np.random.default_rng(seed)
    types = ["revolute", "prismatic", "revolute", "prismatic", "revolute", "revolute"]
    parts = ['<?xml version="1.0"?>\n<robot name="random">\n<link name="base"/>\n']
    for i, jt in enumerate(types):
        p = rng.uniform(0.01, 0.1, 3)
        p[2] = rng.uniform(abs(p[0] - p[1]) + 1e-3, p[0] + p[1])
        off = rng.uniform(-0.05, 0.05, 3)  # products of inertia small enough to stay physical
        xyz, rpy = rng.normal(0, 0.1, 3), rng.uniform(-np.pi, np.pi, 3)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        parts.append(
            f'<link name="l{i}"><inertial><origin xyz="{" ".join(map(str, xyz))}" '
            f'rpy="{" ".join(map(str, rpy))}"/><mass value="{rng.uniform(0.3, 3.0)}"/>'
            f'<inertia ixx="{p[0]}" iyy="{p[1]}" izz="{p[2]}" ixy="{off[0] * p.min()}" '
            f'ixz="{off[1] * p.min()}" iyz="{off[2] * p.min()}"/></inertial></link>\n')
        o_xyz, o_rpy = rng.normal(0, 0.2, 3), rng.uniform(-np.pi, np.pi, 3)
        parts.append(
            f'<joint name="j{i}" type="{jt}"><parent link="{"base" if i == 0 else f"l{i - 1}"}"/>'
            f'<child link="l{i}"/><origin xyz="{" ".join(map(str, o_xyz))}" '
            f'rpy="{" ".join(map(str, o_rpy))}"/><axis xyz="{" ".join(map(str, axis))}"/>'
            f'<limit lower="-3" upper="3" effort="10" velocity="2"/></joint>\n')
    parts.append('<link name="tip"/><joint name="tip_joint" type="fixed"><parent link="l5"/>'
                 '<child link="tip"/><origin xyz="0.05 -0.1 0.2" rpy="0.3 -0.2 0.9"/></joint>\n'
                 '</robot>\n')
    path.write_text("".join(parts))
    return path


def test_random_prismatic_urdf_against_pinocchio(tmp_path):
    path = _random_urdf(tmp_path / "random.urdf")
    ch = load_urdf(path, tip_link="tip")
    assert ch.joint_types == ("revolute", "prismatic", "revolute", "prismatic", "revolute",
                              "revolute")
    model = _pinocchio_arm(path, ch.joint_names)
    data = model.createData()
    fid = model.getFrameId("tip")
    rng = np.random.default_rng(7)
    worst = dict.fromkeys(("M", "bias", "rnea", "pose", "J"), 0.0)
    for _ in range(N_SAMPLES):
        q = rng.uniform(-1.5, 1.5, ch.n)
        qd = rng.normal(0.0, 1.5, ch.n)
        qdd = rng.normal(0.0, 2.0, ch.n)
        M_pin = pin.crba(model, data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        b_pin = pin.rnea(model, data, q, qd, np.zeros(ch.n)).copy()
        tau_pin = pin.rnea(model, data, q, qd, qdd).copy()
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        T_pin = data.oMf[fid].homogeneous.copy()
        J_pin = pin.computeFrameJacobian(model, data, q, fid,
                                         pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        M, b = D.mass_bias(ch, q, qd)
        errs = {"M": _rel(M, M_pin), "bias": _rel(b, b_pin),
                "rnea": _rel(D.rnea(ch, q, qd, qdd), tau_pin),
                "pose": _rel(D.ee_pose(ch, q), T_pin), "J": _rel(D.jacobian(ch, q), J_pin)}
        for k, e in errs.items():
            assert e <= RTOL, f"random URDF {k}: relative error {e:.3e} > {RTOL}"
            worst[k] = max(worst[k], e)
    print(f"\nrandom R P R P R R URDF: worst relative error over {N_SAMPLES} samples: "
          + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
