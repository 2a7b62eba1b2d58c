"""Spatial serial chains of revolute joints described by DH parameters (immutable models)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nsmb.robots._checks import as_array, as_vector, check_inertia_tensor
from nsmb.robots.friction import JointFriction

__all__ = ["SerialChain"]


def _check_transform(name: str, T: NDArray[np.float64]) -> None:
    R = T[:3, :3]
    if not (np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0):
        raise ValueError(f"{name} rotation part must be a proper rotation, got {R.tolist()}")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"{name} last row must be [0, 0, 0, 1], got {T[3].tolist()}")


@dataclass(frozen=True, eq=False)
class SerialChain:
    """A serial chain of ``n`` revolute joints (DH kinematics, rigid links), thesis (2.32).

    Parameters
    ----------
    a, alpha, d : array_like (n,)
        DH link length (m), twist (rad) and offset (m). For ``convention="modified"`` row
        ``i`` holds ``a_{i-1}``, ``alpha_{i-1}`` and ``d_i`` (Craig's table layout).
    masses : array_like (n,)
        Link masses (kg), ``>= 0``.
    com : array_like (n, 3)
        Centres of mass in the link frames (m).
    inertia : array_like (n, 3, 3) or (n, 3)
        Centroidal inertia tensors in the link frames (kg m²); an ``(n, 3)`` input is read as
        the diagonals ``(I_xx, I_yy, I_zz)``.
    offset : array_like (n,), optional
        Joint-angle offsets: ``theta_i = q_i + offset_i``.
    convention : {"standard", "modified"}
        DH convention (see :mod:`nsmb.robots.kernels`).
    armature : array_like (n,), optional
        Reflected rotor inertia ``J_m G^2`` per joint (kg m²), added to ``M``'s diagonal.
    friction : JointFriction, optional
        Joint friction map ``tau_f`` of (2.32); ``None`` = frictionless.
    base, tool : array_like (4, 4), optional
        World pose of frame 0; pose of the end-effector frame in frame ``n``.
    gravity : array_like (3,)
        Gravity acceleration in the world frame (m/s²), default ``(0, 0, -9.81)``.
    torque_limits : array_like (n,), optional
        Actuator saturation ``|tau_i| <= tau_max,i`` (N m); informational, enforced by controllers.
    configurations : dict[str, array_like], optional
        Named joint configurations (e.g. ``qz``, ``qr``, ``qn``).
    inertia_check : {"physical", "psd"}
        ``"physical"`` requires symmetric PSD tensors that satisfy the triangle inequality of
        principal moments; ``"psd"`` drops the triangle inequality (needed for lumped
        published data such as the Puma 560's).
    name : str
        Label.
    """

    a: NDArray[np.float64]
    alpha: NDArray[np.float64]
    d: NDArray[np.float64]
    masses: NDArray[np.float64]
    com: NDArray[np.float64]
    inertia: NDArray[np.float64]
    offset: NDArray[np.float64] | None = None
    convention: Literal["standard", "modified"] = "standard"
    armature: NDArray[np.float64] | None = None
    friction: JointFriction | None = None
    base: NDArray[np.float64] | None = None
    tool: NDArray[np.float64] | None = None
    gravity: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    torque_limits: NDArray[np.float64] | None = None
    configurations: dict = field(default_factory=dict, compare=False)
    inertia_check: Literal["physical", "psd"] = "physical"
    name: str = "serial"
    # packed kernel arrays (derived)
    dh: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    links: NDArray[np.float64] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a = as_vector("a", self.a)
        n = a.shape[0]
        if n < 1:
            raise ValueError("a must describe at least one link")
        s = object.__setattr__
        s(self, "a", a)
        s(self, "alpha", as_vector("alpha", self.alpha, n))
        s(self, "d", as_vector("d", self.d, n))
        s(self, "offset", as_vector("offset", np.zeros(n) if self.offset is None else
                                    self.offset, n))
        if self.convention not in ("standard", "modified"):
            raise ValueError(f"convention must be 'standard' or 'modified', got "
                             f"{self.convention!r}")
        if self.inertia_check not in ("physical", "psd"):
            raise ValueError(f"inertia_check must be 'physical' or 'psd', got "
                             f"{self.inertia_check!r}")
        s(self, "masses", as_vector("masses", self.masses, n, nonneg=True))
        s(self, "com", as_array("com", self.com, (n, 3)))
        inertia = np.array(self.inertia, dtype=np.float64)
        if inertia.shape == (n, 3):
            inertia = np.array([np.diag(row) for row in inertia])
        inertia = as_array("inertia", inertia, (n, 3, 3))
        for i in range(n):
            check_inertia_tensor(f"inertia[{i}]", inertia[i],
                                 triangle=self.inertia_check == "physical")
        s(self, "inertia", inertia)
        s(self, "armature", as_vector("armature", np.zeros(n) if self.armature is None else
                                      self.armature, n, nonneg=True))
        if self.friction is not None:
            if not isinstance(self.friction, JointFriction):
                raise ValueError(f"friction must be a JointFriction or None, got "
                                 f"{type(self.friction).__name__}")
            if self.friction.n != n:
                raise ValueError(f"friction has {self.friction.n} joints, chain has {n}")
        for nm in ("base", "tool"):
            val = getattr(self, nm)
            T = as_array(nm, np.eye(4) if val is None else val, (4, 4))
            _check_transform(nm, T)
            s(self, nm, T)
        s(self, "gravity", as_vector("gravity", self.gravity, 3))
        if self.torque_limits is not None:
            s(self, "torque_limits", as_vector("torque_limits", self.torque_limits, n,
                                               positive=True))
        confs = {}
        for key, val in dict(self.configurations).items():
            confs[str(key)] = as_vector(f"configurations[{key!r}]", val, n)
        s(self, "configurations", confs)
        dh = np.column_stack([self.a, self.alpha, self.d, self.offset])
        dh = np.ascontiguousarray(dh)
        dh.setflags(write=False)
        s(self, "dh", dh)
        links = np.column_stack([self.masses, self.com, self.inertia.reshape(n, 9)])
        links = np.ascontiguousarray(links)
        links.setflags(write=False)
        s(self, "links", links)

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.a.shape[0])

    @property
    def modified(self) -> bool:
        """``True`` for modified (Craig) DH."""
        return self.convention == "modified"

    def configuration(self, name: str) -> NDArray[np.float64]:
        """A copy of the named joint configuration."""
        if name not in self.configurations:
            raise ValueError(f"unknown configuration {name!r}; known: "
                             f"{sorted(self.configurations)}")
        return self.configurations[name].copy()

    def replace(self, **changes) -> SerialChain:
        """A copy with some constructor fields changed (e.g. ``friction=None``)."""
        kw = {k: getattr(self, k) for k in (
            "a", "alpha", "d", "masses", "com", "inertia", "offset", "convention", "armature",
            "friction", "base", "tool", "gravity", "torque_limits", "configurations",
            "inertia_check", "name")}
        kw.update(changes)
        return SerialChain(**kw)

    def saturate(self, tau: ArrayLike) -> NDArray[np.float64]:
        """Clip ``tau`` to ``torque_limits`` (unchanged copy if the chain has none)."""
        tau = np.array(tau, dtype=np.float64)
        if self.torque_limits is None:
            return tau
        return np.clip(tau, -self.torque_limits, self.torque_limits)
