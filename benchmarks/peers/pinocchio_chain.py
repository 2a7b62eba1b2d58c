"""Pinocchio model of an nsmb :class:`~nsmb.robots.SerialChain` (``pip install pin``).

The model is built from the chain's DH and inertia *data* (its constructor inputs) with
Pinocchio's own model API (SE3 placements, ``JointModelRZ``, ``Inertia``), never from nsmb's
kinematics or dynamics outputs, so it is an independent reference: ``tests/robots`` checks M,
C qd, g and the Jacobians against it, ``benchmarks/bench_robots.py`` times Pinocchio's CRBA and
RNEA on it beside nsmb's kernels.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from nsmb.robots import SerialChain


def _rz(t):
    return pin.SE3(pin.utils.rotate("z", t), np.zeros(3))


def _rx(t):
    return pin.SE3(pin.utils.rotate("x", t), np.zeros(3))


def _tz(d):
    return pin.SE3(np.eye(3), np.array([0.0, 0.0, d]))


def _tx(a):
    return pin.SE3(np.eye(3), np.array([a, 0.0, 0.0]))


def build_pinocchio(ch: SerialChain) -> tuple[pin.Model, list[int], int]:
    """Pinocchio model of the chain from its DH table and link inertias.

    Returns (model, frame ids of each link's DH frame, frame id of the tool)."""
    model = pin.Model()
    model.gravity = pin.Motion(np.asarray(ch.gravity), np.zeros(3))
    base = pin.SE3(np.asarray(ch.base[:3, :3]), np.asarray(ch.base[:3, 3]))
    parent = 0
    link_frames = []
    after_joint = []  # DH frame i expressed in joint i's frame
    for i in range(ch.n):
        if ch.convention == "standard":
            # joint i turns about z_{i-1}; frame i = joint frame * Rz(off) Tz(d) Tx(a) Rx(alpha)
            if i == 0:
                placement = base
            else:
                placement = after_joint[i - 1]
            X = _rz(ch.offset[i]) * _tz(ch.d[i]) * _tx(ch.a[i]) * _rx(ch.alpha[i])
        else:
            # modified: frame i = frame_{i-1} Rx(alpha_{i-1}) Tx(a_{i-1}) | Rz(q + off) Tz(d)
            prev = base if i == 0 else after_joint[i - 1]
            placement = prev * _rx(ch.alpha[i]) * _tx(ch.a[i])
            X = _rz(ch.offset[i]) * _tz(ch.d[i])
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"j{i}")
        inertia = pin.Inertia(float(ch.masses[i]), np.asarray(ch.com[i]),
                              np.asarray(ch.inertia[i]))
        model.appendBodyToJoint(jid, inertia, X)
        fid = model.addFrame(pin.Frame(f"link{i}", jid, X, pin.FrameType.OP_FRAME))
        link_frames.append(fid)
        after_joint.append(X)
        parent = jid
    tool = pin.SE3(np.asarray(ch.tool[:3, :3]), np.asarray(ch.tool[:3, 3]))
    tid = model.addFrame(pin.Frame("tool", parent, after_joint[-1] * tool,
                                   pin.FrameType.OP_FRAME))
    model.armature = np.asarray(ch.armature).copy()
    return model, link_frames, tid
