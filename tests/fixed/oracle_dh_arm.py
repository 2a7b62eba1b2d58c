"""Oracle: a plain standard-DH revolute arm: kinematics, J̇q̇ and dynamics by Newton–Euler.

A small, independent implementation of what the fixed grasp needs from an arm (thesis (3.1)–(3.5)),
used to cross-check the robot models of ``nsmb.robots`` and as their stand-in where those are not
available. ``M`` is assembled from composite link Jacobians, ``b = C q̇ + g`` and ``J̇ q̇`` by a
recursive Newton–Euler pass in world coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from nsmb.grasp.arm import ArmEval

Array = NDArray[np.float64]


@dataclass(frozen=True)
class DHArm:
    """Revolute arm from standard DH rows ``(a, α, d, θ_offset)`` with link inertial data.

    Attributes
    ----------
    dh : ndarray (n×4)
    masses : ndarray (n,)
    coms : ndarray (n×3)
        Link centres of mass in their own DH frame.
    inertias : ndarray (n×3×3)
        Inertia tensors about the CoM in the link's DH frame.
    base : ndarray (3,)
        Base position (base axes = world axes).
    gravity : ndarray (3,)
    """

    dh: Array
    masses: Array
    coms: Array
    inertias: Array
    base: Array
    gravity: Array

    @property
    def n_joints(self) -> int:
        return len(self.masses)

    def frames(self, q: Array) -> tuple[Array, Array]:
        """Origins (n+1×3) and rotations (n+1×3×3) of frames 0…n in world coordinates."""
        n = self.n_joints
        o = np.zeros((n + 1, 3))
        R = np.zeros((n + 1, 3, 3))
        o[0], R[0] = self.base, np.eye(3)
        for k in range(n):
            a, al, d, off = self.dh[k]
            th = q[k] + off
            ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
            Rk = np.array([[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0.0, sa, ca]])
            pk = np.array([a * ct, a * st, d])
            o[k + 1] = o[k] + R[k] @ pk
            R[k + 1] = R[k] @ Rk
        return o, R

    def evaluate(self, q: Array, u: Array) -> ArmEval:
        """Grasp-frame pose, J, J̇q̇, M and b = C q̇ + g at (q, q̇) (numba kernel)."""
        n = self.n_joints
        q = np.ascontiguousarray(q, dtype=np.float64)
        u = np.ascontiguousarray(u, dtype=np.float64)
        if q.shape != (n,) or u.shape != (n,):
            raise ValueError(f"q and u must have shape ({n},), got {q.shape}, {u.shape}")
        chi, R = np.empty(3), np.empty((3, 3))
        J, Jdqd = np.empty((6, n)), np.empty(6)
        M, b = np.empty((n, n)), np.empty(n)
        _dh_eval(
            self.dh,
            self.masses,
            self.coms,
            self.inertias,
            self.base,
            self.gravity,
            q,
            u,
            chi,
            R,
            J,
            Jdqd,
            M,
            b,
        )
        return ArmEval(chi=chi, R=R, J=J, Jdqd=Jdqd, M=M, b=b)


@njit(cache=True)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _dh_eval(dh, masses, coms, inertias, base, gravity, q, u, chi, Rn, J, Jdqd, M, b):
    n = q.shape[0]
    o = np.zeros((n + 1, 3))
    R = np.zeros((n + 1, 3, 3))
    o[0] = base
    R[0] = np.eye(3)
    for k in range(n):
        a, al, d, off = dh[k, 0], dh[k, 1], dh[k, 2], dh[k, 3]
        th = q[k] + off
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        Rk = np.array([[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0.0, sa, ca]])
        pk = np.array([a * ct, a * st, d])
        o[k + 1] = o[k] + R[k] @ pk
        R[k + 1] = R[k] @ Rk
    z = np.zeros((n, 3))
    c = np.zeros((n, 3))
    Iw = np.zeros((n, 3, 3))
    for k in range(n):
        z[k] = R[k][:, 2]
        c[k] = o[k + 1] + R[k + 1] @ coms[k]
        Iw[k] = R[k + 1] @ inertias[k] @ R[k + 1].T
    tmp = np.zeros(3)
    for k in range(n):
        _cross(z[k], o[n] - o[k], tmp)
        J[:3, k] = tmp
        J[3:, k] = z[k]
    M[:, :] = 0.0
    Jv = np.zeros((3, n))
    Jw = np.zeros((3, n))
    for k in range(n):
        Jv[:, :] = 0.0
        Jw[:, :] = 0.0
        for j in range(k + 1):
            _cross(z[j], c[k] - o[j], tmp)
            Jv[:, j] = tmp
            Jw[:, j] = z[j]
        M += masses[k] * (Jv.T @ Jv) + Jw.T @ Iw[k] @ Jw
    for i in range(n):
        for j in range(i):
            s = 0.5 * (M[i, j] + M[j, i])
            M[i, j] = s
            M[j, i] = s
    chi[:] = o[n]
    Rn[:, :] = R[n]
    _rnea(o, z, c, Iw, masses, u, -gravity, b, Jdqd, True)
    tau0 = np.zeros(n)
    _rnea(o, z, c, Iw, masses, u, np.zeros(3), tau0, Jdqd, False)


@njit(cache=True)
def _rnea(o, z, c, Iw, masses, u, a_base, tau, acc_out, torques_only):
    """Newton–Euler with q̈ = 0: τ = C q̇ + g (base acceleration −g) and the tip J̇q̇."""
    n = u.shape[0]
    w = np.zeros(3)
    wd = np.zeros(3)
    a_o = a_base.copy()
    ac = np.zeros((n, 3))
    ws = np.zeros((n, 3))
    wds = np.zeros((n, 3))
    t1 = np.zeros(3)
    t2 = np.zeros(3)
    for k in range(n):
        w_prev = w.copy()
        w = w + z[k] * u[k]
        _cross(w_prev, z[k] * u[k], t1)
        wd = wd + t1
        r = o[k + 1] - o[k]
        _cross(wd, r, t1)
        _cross(w, r, t2)
        a_o = a_o + t1
        _cross(w, t2, t1)
        a_o = a_o + t1
        rc = c[k] - o[k + 1]
        _cross(wd, rc, t1)
        _cross(w, rc, t2)
        ac[k] = a_o + t1
        _cross(w, t2, t1)
        ac[k] += t1
        ws[k] = w
        wds[k] = wd
    if not torques_only:
        acc_out[:3] = a_o
        acc_out[3:] = wd
        return
    f_next = np.zeros(3)
    n_next = np.zeros(3)
    nk = np.zeros(3)
    for k in range(n - 1, -1, -1):
        f = f_next + masses[k] * ac[k]
        _cross(c[k] - o[k], f, t1)
        _cross(c[k] - o[k + 1], f_next, t2)
        nk = n_next + t1 - t2 + Iw[k] @ wds[k]
        _cross(ws[k], Iw[k] @ ws[k], t1)
        nk = nk + t1
        tau[k] = nk @ z[k]
        f_next = f
        n_next = nk


def cooperative_arm(base: Array, gravity: Array | None = None) -> DHArm:
    """The anthropomorphic 6R arm with spherical wrist (this project's choice; the thesis
    gives no arm data) (Puma-like dimensions)."""
    dh = np.array(
        [
            [0.0, np.pi / 2, 0.0, 0.0],
            [0.30, 0.0, 0.0, 0.0],
            [0.0, np.pi / 2, 0.0, 0.0],
            [0.0, -np.pi / 2, 0.28, 0.0],
            [0.0, np.pi / 2, 0.0, 0.0],
            [0.0, 0.0, 0.10, 0.0],
        ]
    )
    masses = np.array([1.0, 2.0, 0.5, 1.5, 0.3, 0.5])
    coms = np.array(
        [[0, 0, 0], [-0.15, 0, 0], [0, 0, 0], [0, 0.14, 0], [0, 0, 0], [0, 0, -0.05]], dtype=float
    )
    inertias = np.array(
        [
            np.diag(d)
            for d in (
                (0.002, 0.002, 0.002),
                (0.001, 0.015, 0.015),
                (0.001, 0.001, 0.001),
                (0.0098, 0.0005, 0.0098),
                (5e-4, 5e-4, 5e-4),
                (6e-4, 6e-4, 3e-4),
            )
        ]
    )
    g = np.array([0.0, 0.0, -9.81]) if gravity is None else np.asarray(gravity, dtype=float)
    return DHArm(dh, masses, coms, inertias, np.asarray(base, dtype=float), g)


def dh_arm_pair() -> tuple[DHArm, DHArm]:
    """The fixed grasp's two arms (bases :data:`nsmb.studies.fixed_grasp.setup.BASES`) as plain
    DH models, the independent twin of :func:`nsmb.studies.fixed_grasp.arm_adapters.
    robots_arm_pair`."""
    from nsmb.studies.fixed_grasp.setup import BASES

    return cooperative_arm(BASES[0]), cooperative_arm(BASES[1])
