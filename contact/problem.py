"""The per-step contact problem as plain, validated, savable data.

One Moreau midpoint step (thesis (3.39)–(3.41), (D.28)–(D.34))
reduces to: find the impulse ``Λ`` with velocity ``ξ = G Λ + c`` such that

* bilateral rows: ``ξ_B = 0`` (``Λ_B`` free);
* Signorini on impulse level (D.15)–(D.17): ``0 <= Λ_N ⊥ ξ_N >= 0``;
* Coulomb on impulse level (D.18): ``-Λ_T ∈ μ Λ_N Sign(ξ_T)`` (planar) or
  ``-Λ_T ∈ ∂Ψ*_{C_T(Λ_N)}(ξ_T)`` with the disk ``|Λ_T| <= μ Λ_N`` (spatial, (D.13));
* box rows with constant bounds ``b >= 0`` (joint Coulomb friction, thesis §2.8, on impulse
  level): ``-Λ_F ∈ b Sign(ξ_F)``, i.e. ``|Λ_F| <= b``, ``ξ_F = 0`` when ``|Λ_F| < b`` and
  ``Λ_F = -b sign(ξ_F)`` when ``ξ_F != 0`` (the relay law; ``b = h τ_c`` for a joint whose
  Coulomb friction torque is ``τ_c``, ``ξ_F`` the joint velocity at the step's end).

``G = W^T M^{-1} W`` is the Delassus matrix (symmetric positive semidefinite) and ``c``
the free velocity term. Unknowns are ordered ``[bilateral..., normals (n_c)...,
tangents..., box rows (n_box)...]``; in the spatial case (``dim = 3``) the two tangent
components of contact ``k`` are at ``n_bilateral + n_c + 2k`` and ``+ 1``; box row ``j`` is
at ``m - n_box + j``. A problem without box rows (the default) is the plain
Signorini–Coulomb problem, stored and solved exactly as before the block existed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["ContactProblem"]

_FORMAT = "contact.ContactProblem/1"
# tolerances of the symmetry and semidefiniteness checks relative to max|G| (round-off of
# W^T M^-1 W): the same G in any units passes or fails alike
_SYM_RTOL = 1e-9
_PSD_RTOL = 1e-9


def _as_float_array(name: str, value: ArrayLike, ndim: int) -> NDArray[np.float64]:
    try:
        a = np.array(value, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real array; got {value!r}") from exc
    if a.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional; got shape {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        idx_s = idx[0] if ndim == 1 else idx
        raise ValueError(f"{name} must be finite; {name}[{idx_s}] = {a[idx]}")
    a.setflags(write=False)
    return a


def _check_psd(G: NDArray[np.float64]) -> None:
    """Symmetry ``|G - Gᵀ| <= 1e-9 max|G|`` and ``λ_min(G) >= -1e-9 m max|G|``."""
    m = G.shape[0]
    if m == 0:
        return
    scale = float(np.max(np.abs(G)))
    if scale == 0.0:  # G = 0: symmetric and semidefinite
        return
    asym = np.abs(G - G.T)
    if asym.max() > _SYM_RTOL * scale:
        i, j = np.unravel_index(int(np.argmax(asym)), asym.shape)
        raise ValueError(
            f"G must be symmetric; G[{i}, {j}] = {float(G[i, j])!r} "
            f"but G[{j}, {i}] = {float(G[j, i])!r}"
        )
    # cheap test first (Cholesky of a slightly shifted G), eigenvalues only to report
    shift = _PSD_RTOL * scale * m
    try:
        np.linalg.cholesky(G + shift * np.eye(m))
        return
    except np.linalg.LinAlgError:
        pass
    lam_min = float(np.linalg.eigvalsh(0.5 * (G + G.T))[0])
    if lam_min < -shift:
        raise ValueError(
            f"G must be positive semidefinite; its smallest eigenvalue is {lam_min!r} "
            f"(max|G| = {scale!r})"
        )


def _broadcast_mu(
    G: ArrayLike, mu: ArrayLike, n_bilateral: object, dim: int, box_bound: ArrayLike = ()
) -> ArrayLike:
    """A scalar ``mu`` applies to every contact; anything else is validated as given."""
    if np.ndim(mu) != 0 or np.ndim(G) != 2 or not isinstance(n_bilateral, int | np.integer):
        return mu
    n_box = int(np.size(box_bound))
    n_c = max(0, (np.shape(G)[0] - int(n_bilateral) - n_box) // dim)
    return np.full(n_c, mu, dtype=np.float64)


_NO_BOX = np.zeros(0)
_NO_BOX.setflags(write=False)


@dataclass(frozen=True, eq=False)
class ContactProblem:
    """Velocity-level contact problem ``ξ = G Λ + c`` of one time step.

    Validated on construction; the arrays are stored as read-only float64 copies.

    Attributes
    ----------
    G : (m, m) ndarray
        Delassus matrix ``W^T M^{-1} W`` at the midpoint, symmetric positive semidefinite.
    c : (m,) ndarray
        Free term ``W^T u_free + E W^T u_A``.
    mu : (n_c,) ndarray
        Friction coefficient of each contact, ``>= 0``.
    n_bilateral : int
        Number of bilateral (equality, free-multiplier) rows, placed first.
    dim : int
        Contact dimension: 2 (planar: 1 normal + 1 tangent) or 3 (spatial: 1 + 2).
    label : str
        Free-form description (scene, step, time); saved with the problem.
    box_bound : (n_box,) ndarray
        Bounds ``b >= 0`` (N·s) of the box rows, the last ``n_box`` unknowns: the relay law
        ``-Λ_F ∈ b Sign(ξ_F)`` (joint Coulomb friction at impulse level, ``b = h τ_c``).
        Empty by default (no box rows).

    Raises
    ------
    ValueError
        Naming the field and the offending value, for a non-square, non-symmetric or
        non-PSD ``G`` (both judged relative to ``max|G|``, so the verdict does not depend on
        units), mismatched lengths, ``mu < 0``, ``box_bound < 0``, non-finite entries, a bad
        ``dim`` or ``n_bilateral``.
    """

    G: NDArray[np.float64]
    c: NDArray[np.float64]
    mu: NDArray[np.float64]
    n_bilateral: int = 0
    dim: int = 2
    label: str = ""
    box_bound: NDArray[np.float64] = field(default_factory=lambda: _NO_BOX)

    def __post_init__(self) -> None:
        G = _as_float_array("G", self.G, 2)
        if G.shape[0] != G.shape[1]:
            raise ValueError(f"G must be square; got shape {G.shape}")
        m = G.shape[0]
        c = _as_float_array("c", self.c, 1)
        if c.shape[0] != m:
            raise ValueError(f"c must have length {m} (the size of G); got length {c.shape[0]}")
        mu = _as_float_array("mu", self.mu, 1)
        if isinstance(self.dim, bool) or not isinstance(self.dim, int | np.integer):
            raise ValueError(f"dim must be 2 or 3; got {self.dim!r}")
        dim = int(self.dim)
        if dim not in (2, 3):
            raise ValueError(f"dim must be 2 (planar) or 3 (spatial); got {dim}")
        nb = self.n_bilateral
        if isinstance(nb, bool) or not isinstance(nb, int | np.integer):
            raise ValueError(f"n_bilateral must be a non-negative integer; got {nb!r}")
        nb = int(nb)
        if nb < 0 or nb > m:
            raise ValueError(f"n_bilateral must be in [0, {m}]; got {nb}")
        box = _as_float_array("box_bound", self.box_bound, 1)
        nx = box.shape[0]
        if nb + nx > m:
            raise ValueError(
                f"box_bound has {nx} entries but G has only {m - nb} rows after the "
                f"{nb} bilateral ones"
            )
        if (box < 0).any():
            k = int(np.argmax(box < 0))
            raise ValueError(f"box_bound must be >= 0; box_bound[{k}] = {box[k]}")
        if (m - nb - nx) % dim:
            raise ValueError(
                f"G has {m} rows, {nb} bilateral, {nx} box: the remaining {m - nb - nx} are "
                f"not a multiple of dim = {dim}"
            )
        n_c = (m - nb - nx) // dim
        if mu.shape[0] != n_c:
            raise ValueError(
                f"mu must have one entry per contact ({n_c}); got length {mu.shape[0]}"
            )
        if (mu < 0).any():
            k = int(np.argmax(mu < 0))
            raise ValueError(f"mu must be >= 0; mu[{k}] = {mu[k]}")
        if not isinstance(self.label, str):
            raise ValueError(f"label must be a str; got {self.label!r}")
        _check_psd(G)
        object.__setattr__(self, "G", G)
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "n_bilateral", nb)
        object.__setattr__(self, "dim", dim)
        object.__setattr__(self, "box_bound", box if nx else _NO_BOX)

    # -- constructors -----------------------------------------------------------------
    @classmethod
    def planar(
        cls,
        G: ArrayLike,
        c: ArrayLike,
        mu: ArrayLike,
        n_bilateral: int = 0,
        label: str = "",
        box_bound: ArrayLike = _NO_BOX,
    ) -> ContactProblem:
        """Planar problem, unknowns ``[bilateral..., normals (n_c)..., tangents (n_c)...,
        box rows...]``.

        ``mu`` may be a scalar (same coefficient for every contact).
        """
        return cls(
            G, c, _broadcast_mu(G, mu, n_bilateral, 2, box_bound), n_bilateral=n_bilateral,
            dim=2, label=label, box_bound=box_bound,
        )  # fmt: skip

    @classmethod
    def spatial(
        cls,
        G: ArrayLike,
        c: ArrayLike,
        mu: ArrayLike,
        n_bilateral: int = 0,
        label: str = "",
        box_bound: ArrayLike = _NO_BOX,
    ) -> ContactProblem:
        """Spatial problem, ``[bilateral..., normals (n_c)..., (t1, t2) per contact...,
        box rows...]``."""
        return cls(
            G, c, _broadcast_mu(G, mu, n_bilateral, 3, box_bound), n_bilateral=n_bilateral,
            dim=3, label=label, box_bound=box_bound,
        )  # fmt: skip

    @classmethod
    def _trusted(
        cls, G, c, mu, n_bilateral: int, dim: int, label: str = "", copy: bool = True,
        box_bound=_NO_BOX,
    ) -> ContactProblem:
        """Internal: wrap arrays already known valid (e.g. a rescaled copy), no checks;
        ``copy=False`` takes float64 arrays the caller owns as they are (made read-only)."""
        obj = object.__new__(cls)
        d = obj.__dict__  # frozen dataclass: fill the fields without __setattr__
        for name, value in (("G", G), ("c", c), ("mu", mu), ("box_bound", box_bound)):
            a = np.array(value, dtype=np.float64) if copy else value
            a.setflags(write=False)
            d[name] = a
        d["n_bilateral"], d["dim"], d["label"] = int(n_bilateral), int(dim), label
        return obj

    # -- sizes and views --------------------------------------------------------------
    @property
    def size(self) -> int:
        """Number of unknowns ``m``."""
        return int(self.G.shape[0])

    @property
    def n_box(self) -> int:
        """Number of box rows (joint friction), the last unknowns."""
        return int(self.box_bound.shape[0])

    @property
    def n_contacts(self) -> int:
        """Number of unilateral frictional contacts ``n_c``."""
        return (self.size - self.n_bilateral - self.n_box) // self.dim

    @property
    def bilateral_slice(self) -> slice:
        return slice(0, self.n_bilateral)

    @property
    def normal_slice(self) -> slice:
        return slice(self.n_bilateral, self.n_bilateral + self.n_contacts)

    @property
    def tangent_slice(self) -> slice:
        return slice(self.n_bilateral + self.n_contacts, self.size - self.n_box)

    @property
    def box_slice(self) -> slice:
        """The box rows (joint friction): the last ``n_box`` unknowns."""
        return slice(self.size - self.n_box, self.size)

    def split(self, x: ArrayLike) -> tuple[NDArray, NDArray, NDArray]:
        """Split a vector of length ``m`` into ``(x_B, x_N, x_T)``; ``x_T`` is (n_c, dim-1).
        The box rows are ``x[problem.box_slice]``."""
        x = np.asarray(x)
        if x.shape != (self.size,):
            raise ValueError(f"x must have shape ({self.size},); got {x.shape}")
        return (
            x[self.bilateral_slice],
            x[self.normal_slice],
            x[self.tangent_slice].reshape(self.n_contacts, self.dim - 1),
        )

    def velocity(self, impulse: ArrayLike) -> NDArray[np.float64]:
        """``ξ = G Λ + c``."""
        return self.G @ np.asarray(impulse, dtype=np.float64) + self.c

    # -- persistence ------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the problem to ``path`` (.npz, lossless: float64 arrays stored bit-exact)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        header = json.dumps(
            {
                "format": _FORMAT,
                "n_bilateral": self.n_bilateral,
                "dim": self.dim,
                "label": self.label,
            }
        )
        arrays = dict(G=np.asarray(self.G), c=np.asarray(self.c), mu=np.asarray(self.mu))
        if self.n_box:  # a problem without box rows is written as it always was
            arrays["box_bound"] = np.asarray(self.box_bound)
        np.savez(path, **arrays, header=np.array(header))
        return path

    @classmethod
    def load(cls, path: str | Path) -> ContactProblem:
        """Read a problem written by :meth:`save` (validated again)."""
        with np.load(Path(path), allow_pickle=False) as data:
            try:
                header = json.loads(str(data["header"]))
                G, c, mu = data["G"], data["c"], data["mu"]
                box = data["box_bound"] if "box_bound" in data.files else _NO_BOX
            except KeyError as exc:
                raise ValueError(f"path {str(path)!r} is not a saved ContactProblem") from exc
        if header.get("format") != _FORMAT:
            raise ValueError(f"path {str(path)!r}: unknown format {header.get('format')!r}")
        return cls(
            G,
            c,
            mu,
            n_bilateral=int(header["n_bilateral"]),
            dim=int(header["dim"]),
            label=str(header.get("label", "")),
            box_bound=box,
        )

    # -- comparison -------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ContactProblem):
            return NotImplemented
        return (
            self.n_bilateral == other.n_bilateral
            and self.dim == other.dim
            and self.label == other.label
            and np.array_equal(self.G, other.G)
            and np.array_equal(self.c, other.c)
            and np.array_equal(self.mu, other.mu)
            and np.array_equal(self.box_bound, other.box_bound)
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"ContactProblem(n_contacts={self.n_contacts}, n_bilateral={self.n_bilateral}, "
            f"dim={self.dim}, "
            + (f"n_box={self.n_box}, " if self.n_box else "")
            + f"label={self.label!r})"
        )
