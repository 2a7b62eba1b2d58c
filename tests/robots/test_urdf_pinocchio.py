"""URDF robots: nsmb's loader and kernels against Pinocchio's own URDF parser and algorithms.

The Franka Panda and the UR5 of ``example-robot-data`` are read twice, by
:func:`nsmb.robots.load_urdf` (``yourdfpy``) and by ``pinocchio.buildModelFromUrdf``
(urdfdom). The Panda's two finger joints are locked at 0 in Pinocchio's reduced model, as
nsmb's loader holds off-path joints. At 20 seeded random ``(q, q̇, q̈)`` the mass matrix, the
bias forces ``C q̇ + g`` (RNEA at ``q̈ = 0``), the RNEA torques, the end-effector frame's
position and its linear Jacobian agree to 1e-9 relative to the magnitude of the Pinocchio
value (max-abs error / max-abs entry). The worst ratios are printed (``pytest -s``).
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
