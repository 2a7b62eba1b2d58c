"""Cross-library validation: nsmb's serial-chain algorithms vs Pinocchio.

The Pinocchio models come from :func:`benchmarks.peers.pinocchio_chain.build_pinocchio`: the
same DH and inertia *data* (the model's constructor inputs) through Pinocchio's own model API —
never from nsmb's kinematics or dynamics outputs. At 100 seeded random
configurations and velocities M, C qd, g, J and J'qd agree to 1e-9, relative to the
magnitude of the Pinocchio value (max-abs error / max-abs entry).
"""

import numpy as np
import pytest

from nsmb.robots import SerialChain, coop_arm, puma560
from nsmb.robots import dynamics as D

pin = pytest.importorskip("pinocchio")

from benchmarks.peers.pinocchio_chain import build_pinocchio  # noqa: E402

RTOL = 1e-9
N_SAMPLES = 100


def random_modified_chain(seed=7):
    """A modified-DH 6R chain with offsets, full inertia tensors, a rotated base and a tool."""
    rng = np.random.default_rng(seed)
    n = 6
    inertia = []
    for _ in range(n):
        A = rng.normal(size=(3, 3))
        Q, _ = np.linalg.qr(A)
        p = rng.uniform(0.01, 0.1, 3)
        p[2] = rng.uniform(abs(p[0] - p[1]) + 1e-3, p[0] + p[1])  # triangle inequality
        inertia.append(Q @ np.diag(p) @ Q.T)
    Rb, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(Rb) < 0:
        Rb[:, 0] *= -1
    base = np.eye(4)
    base[:3, :3] = Rb
    base[:3, 3] = rng.normal(0, 0.3, 3)
    tool = np.eye(4)
    tool[:3, :3] = pin.utils.rotate("y", 0.4)
    tool[:3, 3] = [0.01, -0.02, 0.08]
    return SerialChain(a=rng.uniform(-0.3, 0.3, n), alpha=rng.uniform(-np.pi, np.pi, n),
                       d=rng.uniform(-0.2, 0.3, n), offset=rng.uniform(-1, 1, n),
                       masses=rng.uniform(0.2, 3.0, n), com=rng.normal(0, 0.1, (n, 3)),
                       inertia=np.array(inertia), convention="modified",
                       armature=rng.uniform(0, 0.5, n), base=base, tool=tool,
                       gravity=[0.3, -1.0, -9.7], name="random_modified")


MODELS = {
    "puma560": lambda: puma560(),
    "coop_arm_2": lambda: coop_arm(2),
    "random_modified": random_modified_chain,
}


def _close(actual, expected, what):
    scale = max(np.max(np.abs(expected)), 1e-12)
    err = np.max(np.abs(actual - expected)) / scale
    assert err <= RTOL, f"{what}: relative error {err:.3e} > {RTOL}"


@pytest.mark.parametrize("name", list(MODELS))
def test_against_pinocchio(name):
    ch = MODELS[name]()
    model, link_frames, tid = build_pinocchio(ch)
    data = model.createData()
    rng = np.random.default_rng(2024)
    # one extra point per link, at a random offset in that link's DH frame
    offsets = rng.normal(0, 0.1, (ch.n, 3))
    point_frames = [model.addFrame(pin.Frame(f"pt{k}", model.frames[link_frames[k]].parentJoint,
                                             model.frames[link_frames[k]].placement
                                             * pin.SE3(np.eye(3), offsets[k]),
                                             pin.FrameType.OP_FRAME))
                    for k in range(ch.n)]
    data = model.createData()
    zero = np.zeros(ch.n)
    for _ in range(N_SAMPLES):
        q = rng.uniform(-np.pi, np.pi, ch.n)
        qd = rng.normal(0.0, 2.0, ch.n)
        M_pin = pin.crba(model, data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        g_pin = pin.computeGeneralizedGravity(model, data, q).copy()
        Cqd_pin = pin.nonLinearEffects(model, data, q, qd).copy() - g_pin
        M, b = D.mass_bias(ch, q, qd)
        _close(D.crba(ch, q), M_pin, "M (crba)")
        _close(M, M_pin, "M (mass_bias)")
        _close(D.gravity_torque(ch, q), g_pin, "g")
        _close(D.coriolis(ch, q, qd), Cqd_pin, "C qd")
        _close(b, Cqd_pin + g_pin, "C qd + g")
        qdd = rng.normal(0, 1, ch.n)
        _close(D.rnea(ch, q, qd, qdd), pin.rnea(model, data, q, qd, qdd), "rnea")
        # Jacobian and J'qd of the tool point and of a point on a random link
        k = int(rng.integers(ch.n))
        pin.forwardKinematics(model, data, q, qd, zero)
        pin.updateFramePlacements(model, data)
        for fid, link, point in ((tid, None, None), (point_frames[k], k, offsets[k])):
            J_pin = pin.computeFrameJacobian(model, data, q, fid,
                                             pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            _close(D.jacobian(ch, q, link, point), J_pin, f"J (link {link})")
            pin.forwardKinematics(model, data, q, qd, zero)
            acc = pin.getFrameClassicalAcceleration(model, data, fid,
                                                    pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            _close(D.jdot_qdot(ch, q, qd, link, point),
                   np.concatenate([acc.linear, acc.angular]), f"J'qd (link {link})")
        pin.updateFramePlacements(model, data)
        T = D.ee_pose(ch, q)
        _close(T[:3, 3], data.oMf[tid].translation, "tool position")
        _close(T[:3, :3], data.oMf[tid].rotation, "tool rotation")
