"""ContactProblem: validation (bad input -> ValueError naming field and value), views, save/load."""

import pickle

import numpy as np
import pytest

from contact import ContactProblem

G2 = np.array([[2.0, 0.5], [0.5, 1.0]])


def test_planar_layout_and_views():
    G = np.diag([1.0, 2, 3, 4, 5])
    p = ContactProblem.planar(G, np.arange(5.0), [0.1, 0.2], n_bilateral=1)
    assert (p.size, p.n_contacts, p.n_bilateral, p.dim) == (5, 2, 1, 2)
    b, n, t = p.split(np.arange(5.0))
    assert b.tolist() == [0.0] and n.tolist() == [1.0, 2.0] and t.tolist() == [[3.0], [4.0]]
    np.testing.assert_array_equal(p.velocity(np.ones(5)), G @ np.ones(5) + np.arange(5.0))


def test_spatial_layout_and_scalar_mu():
    p = ContactProblem.spatial(np.eye(6), np.zeros(6), 0.4)
    assert p.n_contacts == 2 and p.dim == 3
    np.testing.assert_array_equal(p.mu, [0.4, 0.4])
    _, n, t = p.split(np.arange(6.0))
    assert n.tolist() == [0.0, 1.0] and t.tolist() == [[2.0, 3.0], [4.0, 5.0]]


def test_arrays_are_readonly_copies():
    G = G2.copy()
    p = ContactProblem.planar(G, [1.0, 2.0], [0.3])
    G[0, 0] = 99.0
    assert p.G[0, 0] == 2.0
    with pytest.raises(ValueError):
        p.c[0] = 5.0
    with pytest.raises(AttributeError):
        p.mu = np.zeros(1)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(G=np.ones((2, 3)), c=[0, 0], mu=[0.1]), r"G must be square; got shape \(2, 3\)"),
        (dict(G=np.ones(4), c=[0, 0], mu=[0.1]), r"G must be 2-dimensional"),
        (
            dict(G=[[1.0, 0.3], [0.0, 1.0]], c=[0, 0], mu=[0.1]),
            r"G must be symmetric; G\[0, 1\] = 0.3 but G\[1, 0\] = 0.0",
        ),
        (
            dict(G=[[1.0, 0.0], [0.0, -0.5]], c=[0, 0], mu=[0.1]),
            r"G must be positive semidefinite; its smallest eigenvalue is -0.5",
        ),
        (dict(G=G2, c=[0, 0, 0], mu=[0.1]), r"c must have length 2 .* got length 3"),
        (
            dict(G=G2, c=[0, 0], mu=[0.1, 0.2]),
            r"mu must have one entry per contact \(1\); got length 2",
        ),
        (dict(G=G2, c=[0, 0], mu=[-0.2]), r"mu must be >= 0; mu\[0\] = -0.2"),
        (dict(G=G2, c=[0, np.nan], mu=[0.1]), r"c must be finite; c\[1\] = nan"),
        (
            dict(G=[[np.inf, 0], [0, 1]], c=[0, 0], mu=[0.1]),
            r"G must be finite; G\[\(0, 0\)\] = inf",
        ),
        (dict(G=G2, c=[0, 0], mu=[np.inf]), r"mu must be finite; mu\[0\] = inf"),
        (
            dict(G=G2, c=[0, 0], mu=[0.1], n_bilateral=-1),
            r"n_bilateral must be in \[0, 2\]; got -1",
        ),
        (
            dict(G=G2, c=[0, 0], mu=[0.1], n_bilateral=1),
            r"remaining 1 are not a multiple of dim = 2",
        ),
        (
            dict(G=G2, c=[0, 0], mu=[0.1], n_bilateral=0.5),
            r"n_bilateral must be a non-negative integer; got 0.5",
        ),
        (
            dict(G=G2, c=[0, 0], mu=[0.1], dim=4),
            r"dim must be 2 \(planar\) or 3 \(spatial\); got 4",
        ),
        (dict(G=G2, c=["a", 0], mu=[0.1]), r"c must be a real array"),
    ],
)
def test_bad_input_names_field_and_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ContactProblem(**kwargs)


def test_psd_check_tolerates_roundoff_but_not_real_indefiniteness():
    rng = np.random.default_rng(0)
    W = rng.normal(size=(3, 6))  # rank 3 of 6: singular PSD with round-off
    G = W.T @ W
    ContactProblem.planar(0.5 * (G + G.T), np.zeros(6), np.zeros(3))
    with pytest.raises(ValueError, match="positive semidefinite"):
        ContactProblem.planar(G - 1e-3 * np.eye(6), np.zeros(6), np.zeros(3))


def test_save_load_bit_exact(tmp_path):
    rng = np.random.default_rng(1)
    W = rng.normal(size=(7, 5))
    G = W.T @ W
    G = 0.5 * (G + G.T)
    p = ContactProblem.planar(
        G, rng.normal(size=5) * 1e-7, [0.3, 1.1], n_bilateral=1, label="random step 17"
    )
    path = p.save(tmp_path / "sub" / "p")
    assert path.name == "p.npz"
    q = ContactProblem.load(path)
    assert q == p and q.label == "random step 17"
    for name in ("G", "c", "mu"):
        a, b = getattr(p, name), getattr(q, name)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
    s = ContactProblem.spatial(np.eye(3), [1.0, -2.0, 0.5], [0.7])
    assert ContactProblem.load(s.save(tmp_path / "s.npz")) == s


def test_load_rejects_foreign_npz(tmp_path):
    np.savez(tmp_path / "x.npz", a=np.zeros(2))
    with pytest.raises(ValueError, match="not a saved ContactProblem"):
        ContactProblem.load(tmp_path / "x.npz")


def test_pickle_round_trip():
    p = ContactProblem.planar(G2, [1.0, -1.0], [0.5])
    assert pickle.loads(pickle.dumps(p)) == p
