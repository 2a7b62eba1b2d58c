"""PD control with gravity compensation, thesis (3.136).

    τ_i = K_p,i (q_ref,i − q_i) + K_d,i (q̇_ref,i − q̇_i) + g_i(q_i),   i ∈ {1, 3}

applied to every actuated joint of a model whose generalized coordinates also contain
unactuated ones (the disk of the non-fixed grasp). ``g_i`` is the gravity torque of
manipulator ``i`` alone, supplied by the caller (robot model or closed form), so the
arm's own weight is cancelled and the contact forces are what the PD law balances.

The reference is piecewise constant in time: a base value plus steps that switch on at
given times (the "step reference on the second link of the first manipulator" of §3.4.2).
The engine calls the controller once per step at the midpoint ``t_M`` (zero-order hold),
so a step at ``t_s`` acts from the first step with ``t_M ≥ t_s``.

Hot path: with a :class:`StepReference` and gravity given as planar chains, a call is one
numba kernel (:func:`pd_gravity_kernel`) on preallocated arrays — a few µs from Python,
and callable from compiled code through :meth:`PDGravityController.kernel_args`. The engine
evaluates it inside its compiled loop (:mod:`nsmb.actuation`, law ``LAW_PD_GRAVITY_STEP`` of
:mod:`nsmb.control.laws`) through :meth:`PDGravityController.compiled_law`, with no Python
call per step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from nsmb.control.base import Sensors
from nsmb.control.laws import LAW_PD_GRAVITY_STEP, ControlLaw
from nsmb.robots.planar import planar_gravity

_Arr = NDArray[np.float64]


@dataclass(frozen=True)
class StepReference:
    """Piecewise-constant joint reference ``q_ref(t) = q0 + Σ_{t ≥ t_s} Δ``, ``q̇_ref = 0``.

    Parameters
    ----------
    q0 : array_like, shape (n_j,)
        Reference before any step (rad).
    steps : sequence of (t_s, j, delta)
        At ``t ≥ t_s`` the reference of actuated joint number ``j`` (position in ``q0``)
        is shifted by ``delta`` (rad).
    """

    q0: tuple[float, ...]
    steps: tuple[tuple[float, int, float], ...] = ()

    def __post_init__(self) -> None:
        q0 = tuple(float(x) for x in np.asarray(self.q0, dtype=float).ravel())
        if not all(np.isfinite(q0)):
            raise ValueError(f"StepReference.q0 must be finite, got {q0!r}")
        steps = []
        for item in self.steps:
            t_s, j, delta = item
            if not (0 <= int(j) < len(q0)):
                raise ValueError(f"StepReference step joint {j!r} is outside 0..{len(q0) - 1}")
            if not (np.isfinite(t_s) and np.isfinite(delta)):
                raise ValueError(f"StepReference step {item!r} must be finite")
            steps.append((float(t_s), int(j), float(delta)))
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "steps", tuple(steps))

    def __call__(self, t: float) -> tuple[_Arr, _Arr]:
        """``(q_ref(t), q̇_ref(t))``."""
        q = np.array(self.q0)
        for t_s, j, delta in self.steps:
            if t >= t_s:
                q[j] += delta
        return q, np.zeros_like(q)

    def sample(self, t: ArrayLike) -> _Arr:
        """``q_ref`` at many times, shape ``(len(t), n_j)`` (for figures)."""
        t = np.asarray(t, dtype=float)
        out = np.tile(np.array(self.q0), (t.size, 1))
        for t_s, j, delta in self.steps:
            out[t >= t_s, j] += delta
        return out


def _gain_matrix(name: str, K: ArrayLike, n: int) -> _Arr:
    K = np.asarray(K, dtype=float)
    if K.ndim == 0:
        K = K * np.eye(n)
    elif K.ndim == 1:
        if K.shape != (n,):
            raise ValueError(f"{name} diagonal must have length {n}, got shape {K.shape}")
        K = np.diag(K)
    if K.shape != (n, n):
        raise ValueError(
            f"{name} must be a scalar, a length-{n} diagonal or {n}x{n}, got {K.shape}"
        )
    if not np.all(np.isfinite(K)):
        raise ValueError(f"{name} must be finite")
    if np.min(np.linalg.eigvalsh(0.5 * (K + K.T))) < 0.0:
        raise ValueError(f"{name} must be positive semidefinite")
    return K


@njit(cache=True)
def _chain_gravity(lengths, com, masses, g, q, o, n, xs, out, off):
    """Gravity torques of a planar chain (joints ``q[o:o+n]``) added to ``out[off:off+n]``.

    ``g_j = Σ_{k≥j} m_k g (x_c,k − x_j)`` with ``x_c,k`` the x of link k's centre of mass and
    ``x_j`` that of joint j (y up, gravity −y); ``xs`` is scratch (2n). Allocation-free twin
    of :func:`nsmb.robots.planar.planar_gravity` (the tests hold them equal).
    """
    phi = 0.0
    x = 0.0
    for k in range(n):
        phi += q[o + k]
        c = np.cos(phi)
        xs[k] = x                     # joint k
        xs[n + k] = x + com[k] * c    # centre of mass of link k
        x += lengths[k] * c
    for j in range(n):
        acc = 0.0
        for k in range(j, n):
            acc += masses[k] * g * (xs[n + k] - xs[j])
        out[off + j] += acc


@njit(cache=True)
def pd_gravity_kernel(t, q, u, fp, ip, out):
    """(3.136) with a step reference and planar-chain gravity, written into ``out``.

    All data sit in two flat arrays (few arguments keep numba's dispatch cheap, ~0.5 µs):

    - ``ip = [n_j, n_s, n_ch, n_max, joints (n_j), step_j (n_s), ch_off (n_ch), ch_n (n_ch)]``
      — actuated coordinates, the position in ``joints`` each step applies to, the first
      coordinate and joint count of each gravity-compensated planar chain;
    - ``fp = [g, Kp (n_j²), Kd (n_j²), q_ref0 (n_j), step_t (n_s), step_d (n_s),
      lengths, com, masses (n_ch·n_max each), scratch (n_j + 2 n_max)]``.

    ``q_ref(t) = q_ref0 + Σ_{t ≥ step_t} step_d`` on ``joints[step_j]``, ``q̇_ref = 0``;
    ``out`` (n_u) receives ``τ``, zero on unactuated coordinates.
    """
    nj, ns, nch, nmax = ip[0], ip[1], ip[2], ip[3]
    i_j = 4
    i_sj = i_j + nj
    i_co = i_sj + ns
    i_cn = i_co + nch
    f_kp = 1
    f_kd = f_kp + nj * nj
    f_q0 = f_kd + nj * nj
    f_st = f_q0 + nj
    f_sd = f_st + ns
    f_len = f_sd + ns
    f_com = f_len + nch * nmax
    f_mass = f_com + nch * nmax
    f_w = f_mass + nch * nmax
    g = fp[0]
    for i in range(out.shape[0]):
        out[i] = 0.0
    for a in range(nj):
        fp[f_w + a] = fp[f_q0 + a]
    for s in range(ns):
        if t >= fp[f_st + s]:
            fp[f_w + ip[i_sj + s]] += fp[f_sd + s]
    for a in range(nj):
        acc = 0.0
        for b in range(nj):
            jb = ip[i_j + b]
            acc += (fp[f_kp + a * nj + b] * (fp[f_w + b] - q[jb])
                    - fp[f_kd + a * nj + b] * u[jb])
        out[ip[i_j + a]] = acc
    for c in range(nch):
        o = ip[i_co + c]
        n = ip[i_cn + c]
        r = c * nmax
        _chain_gravity(fp[f_len + r:f_len + r + n], fp[f_com + r:f_com + r + n],
                       fp[f_mass + r:f_mass + r + n], g, q, o, n,
                       fp[f_w + nj:f_w + nj + 2 * n], out, o)


class PDGravityController:
    """PD + gravity compensation (3.136) on the actuated joints of a larger model.

    Parameters
    ----------
    n_u : int
        Number of generalized velocities of the driven model (length of ``τ``).
    joints : sequence of int
        Indices in ``q``/``u`` of the actuated joints, in the order of the reference.
    Kp, Kd : float, (n_j,) or (n_j, n_j)
        Proportional and derivative gains (N m/rad, N m s/rad); block-diagonal per arm for
        (3.136), but any PSD matrix is accepted.
    reference : callable ``t -> (q_ref, q̇_ref)``
        Joint reference over ``joints``, e.g. a :class:`StepReference`.
    gravity : callable ``q -> g`` or None
        Gravity torques over ``joints`` for the full coordinate vector ``q`` (generic,
        Python path).
    planar_chains : sequence of (offset, PlanarChain) or None
        Gravity compensation ``g_i(q_i)`` of each planar chain whose joints start at
        ``q[offset]`` (:func:`nsmb.robots.planar.planar_gravity`; compiled path). With
        neither ``gravity`` nor ``planar_chains`` the law is plain PD.

    Notes
    -----
    ``sensors`` is not used: (3.136) feeds back joint positions and velocities only.
    For a compiled caller, ``kernel(t, q, u, *kernel_args())`` is the same law as
    ``__call__`` without Python in the loop (:func:`pd_gravity_kernel`).
    """

    kernel = staticmethod(pd_gravity_kernel)

    def __init__(
        self,
        n_u: int,
        joints: Sequence[int],
        Kp: ArrayLike,
        Kd: ArrayLike,
        reference: Callable[[float], tuple[_Arr, _Arr]],
        gravity: Callable[[_Arr], _Arr] | None = None,
        planar_chains: Sequence[tuple[int, object]] | None = None,
    ) -> None:
        self.n_u = int(n_u)
        self.joints = np.asarray(joints, dtype=np.int64)
        if self.joints.ndim != 1 or self.joints.size == 0:
            raise ValueError(f"joints must be a non-empty 1-D index list, got {joints!r}")
        if np.any(self.joints < 0) or np.any(self.joints >= self.n_u):
            raise ValueError(f"joints {joints!r} out of range for n_u={self.n_u}")
        if np.unique(self.joints).size != self.joints.size:
            raise ValueError(f"joints {joints!r} contain duplicates")
        n = self.joints.size
        self.Kp = _gain_matrix("Kp", Kp, n)
        self.Kd = _gain_matrix("Kd", Kd, n)
        self.reference = reference
        if gravity is not None and planar_chains is not None:
            raise ValueError("give gravity either as a callable or as planar_chains, not both")
        self.gravity = gravity
        q_ref, dq_ref = reference(0.0)
        if np.shape(q_ref) != (n,) or np.shape(dq_ref) != (n,):
            raise ValueError(
                f"reference must return two arrays of length {n}, got "
                f"{np.shape(q_ref)} and {np.shape(dq_ref)}"
            )
        self._chains = self._chain_arrays(planar_chains or ())
        self._fast = isinstance(reference, StepReference) and gravity is None
        self._out = np.zeros(self.n_u)
        if self._fast:
            self._fp, self._ip = self._pack(reference)

    def _pack(self, ref: StepReference) -> tuple[_Arr, NDArray[np.int64]]:
        ch_off, ch_n, L, C, Mk, g = self._chains
        nj, ns, nch = self.joints.size, len(ref.steps), ch_off.size
        nmax = L.shape[1]
        ip = np.concatenate([[nj, ns, nch, nmax], self.joints,
                             [s[1] for s in ref.steps], ch_off, ch_n]).astype(np.int64)
        fp = np.concatenate([[g], self.Kp.ravel(), self.Kd.ravel(), ref.q0,
                             [s[0] for s in ref.steps], [s[2] for s in ref.steps],
                             L.ravel(), C.ravel(), Mk.ravel(), np.zeros(nj + 2 * nmax)])
        return fp.astype(np.float64), ip

    def _chain_arrays(self, chains: Sequence[tuple[int, object]]) -> tuple:
        offs, ns = [], []
        for off, ch in chains:
            nlk = int(np.asarray(ch.lengths).size)
            if not (0 <= int(off) and int(off) + nlk <= self.n_u):
                raise ValueError(f"planar chain at offset {off!r} does not fit n_u={self.n_u}")
            idx = set(range(int(off), int(off) + nlk))
            if not idx <= set(self.joints.tolist()):
                raise ValueError(f"planar chain at offset {off!r} has joints outside `joints`")
            offs.append(int(off))
            ns.append(nlk)
        nmax = max(ns, default=1)
        L = np.zeros((len(ns), nmax))
        C = np.zeros_like(L)
        Mk = np.zeros_like(L)
        grav = 0.0
        for r, (_, ch) in enumerate(chains):
            L[r, :ns[r]] = ch.lengths
            C[r, :ns[r]] = ch.com
            Mk[r, :ns[r]] = ch.masses
            gr = float(getattr(ch, "gravity", 9.81))
            if r and gr != grav:
                raise ValueError("planar_chains must share one gravity magnitude")
            grav = gr
        return (np.array(offs, dtype=np.int64), np.array(ns, dtype=np.int64), L, C, Mk, grav)

    def kernel_args(self) -> tuple[_Arr, NDArray[np.int64], _Arr]:
        """``(fp, ip, out)`` for :func:`pd_gravity_kernel` ``(t, q, u, fp, ip, out)``.

        Only for the compiled path (a :class:`StepReference` and gravity as
        ``planar_chains`` or none); raises ``ValueError`` otherwise.
        """
        if not self._fast:
            raise ValueError("kernel_args needs a StepReference and gravity as planar_chains")
        return self._fp, self._ip, self._out

    def compiled_law(self):
        """The law as plain data for the engine's compiled loop (:mod:`nsmb.actuation`):
        a ``ControlLaw`` of kind ``LAW_PD_GRAVITY_STEP`` on copies of the kernel arrays, or
        ``None`` when the law is not the compiled one (a general reference or a gravity
        callable), in which case :func:`nsmb.simulate.simulate` calls ``__call__``."""
        if not self._fast:
            return None
        return ControlLaw(LAW_PD_GRAVITY_STEP, self.n_u, self._fp.copy(), self._ip.copy())

    def reset(self) -> None:
        """Stateless controller: nothing to clear."""

    def __call__(self, t: float, q: _Arr, u: _Arr, sensors: Sensors | None = None) -> _Arr:
        """Generalized actuation ``τ`` (length ``n_u``, zero on unactuated coordinates)."""
        if self._fast:
            out = np.empty(self.n_u)
            pd_gravity_kernel(float(t), q, u, self._fp, self._ip, out)
            return out
        q_ref, dq_ref = self.reference(t)
        qj = q[self.joints]
        uj = u[self.joints]
        tau_j = self.Kp @ (q_ref - qj) + self.Kd @ (dq_ref - uj)
        if self.gravity is not None:
            tau_j = tau_j + self.gravity(q)
        tau = np.zeros(self.n_u)
        tau[self.joints] = tau_j
        ch_off, ch_n, L, C, Mk, g = self._chains
        for r in range(ch_off.size):
            o, nlk = int(ch_off[r]), int(ch_n[r])
            gv = np.empty(nlk)
            planar_gravity(L[r, :nlk], C[r, :nlk], Mk[r, :nlk], g,
                           np.ascontiguousarray(q[o:o + nlk], dtype=float), gv)
            tau[o:o + nlk] += gv
        return tau
