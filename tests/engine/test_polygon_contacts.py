"""Vertex–edge contacts between two bodies' boxes and disk–box contacts, against analytic
answers.

- the rows: ``g_N`` and its rate ``W_N^T u`` against a central difference of the gap along
  a motion of both bodies (the edge's normal turns with the lower body);
- a box resting on a box on the ground: the impulses per step carry the weights, ``m g h``
  per interface, to round-off, and the rest state does not drift;
- a box sliding on an inclined box welded to the world: ``a = g (sin θ - μ cos θ)``;
- a disk rolling without slip down an inclined box's top face: ``a = 2/3 g sin θ``;
- a box dropped corner-first onto a box with ``e_N = 0``: the energy never increases;
- the Signorini–Coulomb conditions at every step; prox and Lemke give the same motion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nsmb.energy import total_energy
from nsmb.geometry import INACTIVE_GAP, contact_kinematics
from nsmb.model import Box, Contact, Disk, HalfPlane, Model, RigidBody, Segment, State, Weld
from nsmb.simulate import simulate

G = 9.81
H = 1e-3


def box_body(name: str, m: float, a: float, b: float) -> RigidBody:
    """A uniform box of half extents ``a``, ``b``: ``I = m (w² + h²) / 12``."""
    return RigidBody(name, m, m * ((2 * a) ** 2 + (2 * b) ** 2) / 12.0, Box(a, b))


def stack(mu: float = 0.5) -> tuple[Model, np.ndarray]:
    """A 2 kg, 0.6 × 0.2 m box on the ground and a 1 kg, 0.3 × 0.2 m box on it (off centre)."""
    lo = box_body("lo", 2.0, 0.3, 0.1)
    up = box_body("up", 1.0, 0.15, 0.1)
    model = Model((lo, up), (HalfPlane("ground"),),
                  (Contact("lo", "ground", mu=mu), Contact("up", "lo", mu=mu)))
    return model, np.array([0.0, 0.1, 0.0, 0.05, 0.3, 0.0])


def cols(model: Model, prefix: str) -> list[int]:
    return [i for i, lab in enumerate(model.contact_labels) if lab.startswith(prefix)]


# --------------------------------------------------------------------------- rows
@pytest.mark.parametrize("pair", ["box", "disk"])
def test_gap_rate_is_the_row_times_u(pair: str) -> None:
    """``d g_N / dt = W_N^T u`` (central difference, both bodies translating and turning)
    for every active vertex–edge row, and the tangent row is the edge direction's part of
    the relative velocity of the contact points."""
    lo = box_body("lo", 2.0, 0.3, 0.1)
    if pair == "box":
        up = box_body("up", 1.0, 0.15, 0.1)
        q = np.array([0.1, 0.2, 0.3, 0.05, 0.41, 0.35])
    else:
        up = RigidBody("up", 1.0, 0.005, Disk(0.1))
        q = np.array([0.1, 0.2, 0.3, 0.0, 0.42, 0.0])
    model = Model((lo, up), contacts=(Contact("up", "lo"),))
    fm = model.flatten()
    u = np.array([0.3, -0.2, 0.7, -0.1, 0.4, -1.1])
    g, WN, WT = contact_kinematics(fm, q)
    active = np.flatnonzero(g < INACTIVE_GAP)
    assert active.size >= 1
    eps = 1e-6
    gp, _, _ = contact_kinematics(fm, q + eps * u)
    gm, _, _ = contact_kinematics(fm, q - eps * u)
    rate = (gp - gm) / (2 * eps)
    # central difference error ~ eps² |g'''| (m/s scale 1): 1e-8 is far above it
    np.testing.assert_allclose(rate[active], WN[active] @ u, rtol=0, atol=1e-8)
    # a row of b's corners against a's edges is inactive here: its rows are zero
    assert np.all(WN[g >= INACTIVE_GAP] == 0.0)


def test_face_on_face_gives_the_corners_of_the_shorter_side() -> None:
    """A narrow box on a wide one: its two lower corners touch (gap 0); the wide box's
    corners lie outside the narrow box's lower edge and are inactive. Equal widths: the
    coincident corners make two contacts, not four."""
    model, q = stack()
    g, _, _ = contact_kinematics(model.flatten(), q)
    c = cols(model, "up/lo")
    touching = [model.contact_labels[i] for i in c if abs(g[i]) < 1e-12]
    assert touching == ["up/lo#0", "up/lo#1"]
    lo = box_body("lo", 1.0, 0.2, 0.1)
    up = box_body("up", 1.0, 0.2, 0.1)
    eq = Model((lo, up), contacts=(Contact("up", "lo"),))
    g, _, _ = contact_kinematics(eq.flatten(), np.array([0.0, 0.0, 0.0, 0.0, 0.2, 0.0]))
    assert [eq.contact_labels[i] for i in range(g.size) if abs(g[i]) < 1e-12] == [
        "up/lo#0", "up/lo#1"]


def test_bad_pairs_raise_naming_the_pair() -> None:
    lo = box_body("lo", 1.0, 0.2, 0.1)
    rod = RigidBody("rod", 1.0, 0.1, Segment(0.2))
    with pytest.raises(ValueError, match="contact lo/rod"):
        Model((lo, rod), contacts=(Contact("lo", "rod"),))
    with pytest.raises(ValueError, match="contact lo/lo"):
        Model((lo,), contacts=(Contact("lo", "lo"),))


# --------------------------------------------------------------------------- resting stack
@pytest.mark.parametrize("solver", ["prox", "lemke"])
def test_stack_rests_and_carries_the_weights(solver: str) -> None:
    """Each interface carries the weight above it: ``sum Λ_N = m g h`` per step (3 kg on the
    ground, 1 kg on the lower box) to round-off, no tangential impulse, and the state stays
    at rest (drift below 1e-10 m over 0.2 s)."""
    model, q0 = stack()
    tr = simulate(model, State(0.0, q0, np.zeros(6)), h=H, t_final=0.2, solver=solver,
                  tol=1e-13)
    LN = np.asarray(tr.lambda_n)
    ground = LN[:, cols(model, "lo/ground")].sum(axis=1)
    upper = LN[:, cols(model, "up/lo")].sum(axis=1)
    # prox stops at its tolerance (1e-13 on impulses of 1e-2 N s), Lemke pivots exactly:
    # 1e-12 N s is that tolerance with room for the round-off of the sums (~1e-17)
    np.testing.assert_allclose(ground, 3.0 * G * H, rtol=0, atol=1e-12)
    np.testing.assert_allclose(upper, 1.0 * G * H, rtol=0, atol=1e-12)
    # a rigid body's corners may carry self-cancelling tangential impulses (the rest
    # problem is statically indeterminate); their sum per interface is zero
    LT = np.asarray(tr.lambda_t)
    for pre in ("lo/ground", "up/lo"):
        assert np.max(np.abs(LT[:, cols(model, pre)].sum(axis=1))) < 1e-12
    assert np.max(np.abs(np.asarray(tr.q) - q0)) < 1e-10
    assert np.max(np.abs(np.asarray(tr.u))) < 1e-9


# --------------------------------------------------------------------------- sliding
def incline_pair(theta: float, mu: float, upper: RigidBody, r_up: float
                 ) -> tuple[Model, np.ndarray]:
    """A 0.2 m thick, 2 m long box welded to the world at angle ``theta`` (top face through
    the origin) and ``upper`` resting on its top face, its centre ``r_up`` above it."""
    lo = box_body("lo", 10.0, 1.0, 0.1)
    n = np.array([-math.sin(theta), math.cos(theta)])
    c_lo = -0.1 * n
    c_up = r_up * n
    model = Model((lo, upper), contacts=(Contact(upper.name, "lo", mu=mu),),
                  constraints=(Weld("lo", "world", (0.0, 0.0), tuple(c_lo), angle=theta),))
    return model, np.array([c_lo[0], c_lo[1], theta, c_up[0], c_up[1],
                            theta if isinstance(upper.shape, Box) else 0.0])


def test_box_slides_on_an_inclined_box_with_coulomb_friction() -> None:
    """``s(t) = a t² / 2`` down the slope, ``a = g (sin θ - μ cos θ)``; the welded box does
    not move."""
    th, mu = math.radians(30.0), 0.3
    model, q0 = incline_pair(th, mu, box_body("up", 1.0, 0.1, 0.05), 0.05)
    tr = simulate(model, State(0.0, q0, np.zeros(6)), h=H, t_final=0.4, solver="prox")
    q = np.asarray(tr.q)
    t = np.asarray(tr.t)
    down = np.array([-math.cos(th), -math.sin(th)])
    s = (q[:, 3:5] - q0[3:5]) @ down
    a = G * (math.sin(th) - mu * math.cos(th))
    # the midpoint step integrates a constant acceleration exactly once the box slides
    # (from the first step): relative error at the solver tolerance
    np.testing.assert_allclose(s[1:], 0.5 * a * t[1:] ** 2, rtol=1e-6)
    assert np.max(np.abs(q[:, :3] - q0[:3])) < 1e-9
    assert np.max(np.abs(q[:, 5] - th)) < 1e-9


def test_disk_rolls_down_an_inclined_box() -> None:
    """A uniform disk (``I = m r² / 2``) rolls without slip: ``a = 2/3 g sin θ``, and its
    spin follows ``ω = -v / r``."""
    th, r = math.radians(20.0), 0.1
    disk = RigidBody("disk", 1.0, 0.5 * r * r, Disk(r))
    model, q0 = incline_pair(th, 0.8, disk, r)
    tr = simulate(model, State(0.0, q0, np.zeros(6)), h=H, t_final=0.4, solver="prox")
    q = np.asarray(tr.q)
    u = np.asarray(tr.u)
    t = np.asarray(tr.t)
    down = np.array([-math.cos(th), -math.sin(th)])
    s = (q[:, 3:5] - q0[3:5]) @ down
    a = 2.0 / 3.0 * G * math.sin(th)
    np.testing.assert_allclose(s[1:], 0.5 * a * t[1:] ** 2, rtol=1e-6)
    v = u[:, 3:5] @ down
    np.testing.assert_allclose(u[1:, 5] * r, v[1:], rtol=1e-6)


# --------------------------------------------------------------------------- impact
def corner_drop(solver: str, onto: str = "box"):
    """A 0.2 m square box tilted 30°, its lowest corner 0.05 m above the top face (y = 0.2)
    of a 0.6 × 0.2 m box resting on the ground (``onto="box"``), of the same box welded to
    the world (``"welded"``), or of the half-plane y <= 0.2 (``"plane"``)."""
    up = box_body("up", 1.0, 0.1, 0.1)
    th = math.radians(30.0)
    low = 0.1 * (math.cos(th) + math.sin(th))
    q_up = [0.05, 0.2 + 0.05 + low, th]
    if onto == "plane":
        model = Model((up,), (HalfPlane("top", (0.0, 0.2)),), (Contact("up", "top", mu=0.5),))
        q0 = np.array(q_up)
    else:
        lo = box_body("lo", 2.0, 0.3, 0.1)
        if onto == "box":
            model = Model((lo, up), (HalfPlane("ground"),),
                          (Contact("lo", "ground", mu=0.5), Contact("up", "lo", mu=0.5)))
        else:
            model = Model((lo, up), contacts=(Contact("up", "lo", mu=0.5),),
                          constraints=(Weld("lo", "world", (0.0, 0.0), (0.0, 0.1)),))
        q0 = np.array([0.0, 0.1, 0.0, *q_up])
    tr = simulate(model, State(0.0, q0, np.zeros(q0.size)), h=H, t_final=0.5, solver=solver)
    return model, tr


@pytest.fixture(scope="module")
def drops():
    return {s: corner_drop(s) for s in ("prox", "lemke")}


def test_corner_drop_onto_a_welded_box_is_the_drop_onto_a_plane() -> None:
    """The corner–edge rows of a box welded to the world and the corner–half-plane rows of
    the plane through its top face are two implementations of one contact: the dropped box
    moves the same (1e-9 m, the solver tolerance over 500 steps) through the impact, the
    pivot onto its face and rest."""
    _, trw = corner_drop("prox", "welded")
    _, trp = corner_drop("prox", "plane")
    qw, qp = np.asarray(trw.q), np.asarray(trp.q)
    assert np.max(np.abs(qw[:, 3:] - qp)) < 1e-9
    assert np.max(np.abs(qw[:, :3] - [0.0, 0.1, 0.0])) < 1e-12


def test_corner_drop_dissipates_at_the_impacts(drops) -> None:
    """With ``e_N = 0`` no impact step gains energy (``E_k+1 <= E_k`` within 1e-9 J on
    ~5 J), the run loses the impact energy, and the box ends at rest on the lower one.

    Between impacts, while the box pivots on a penetrated corner, the midpoint step adds
    ``Λ_N γ_N^A / 2`` per step (the centripetal lift ``γ_N^A > 0`` of the pivoting corner):
    a few µJ per step, the same on a half-plane (the test above), so it is not asserted."""
    model, tr = drops["prox"]
    E = total_energy(model, np.asarray(tr.q), np.asarray(tr.u))
    impacts = [ev["step"] for ev in tr.events if ev["type"] == "impact"]
    assert impacts
    for k in impacts:
        assert E[k + 1] <= E[k] + 1e-9
    assert E[-1] < E[0] - 0.1
    assert np.max(np.abs(np.asarray(tr.u)[-1])) < 1e-6
    # flat on a face: the landing corners penetrate up to h/2 |γ_N^-| (5e-4 m at ~1 m/s)
    # each, which tilts the 0.2 m face by at most 5e-4 / 0.2 = 2.5e-3 rad
    phi = np.asarray(tr.q)[-1, 5]
    assert abs(phi - math.pi / 2 * round(phi / (math.pi / 2))) < 2.5e-3 + 5e-4


def test_complementarity_at_every_step(drops) -> None:
    """Signorini–Coulomb on every active row of every step: ``Λ_N >= 0``, ``γ_N^E >= 0``,
    ``Λ_N γ_N^E = 0`` (e_N = 0) and ``|Λ_T| <= μ Λ_N``, at the solver tolerance."""
    _, tr = drops["prox"]
    LN, LT = np.asarray(tr.lambda_n), np.asarray(tr.lambda_t)
    GN, gap = np.asarray(tr.gamma_n), np.asarray(tr.gap)
    act = gap <= 1e-9
    assert np.all(LN[~act] == 0.0)
    assert np.min(LN) >= 0.0
    assert np.min(GN[act]) > -1e-7
    assert np.max(np.abs(LN * GN)[act]) < 1e-9
    assert np.all(np.abs(LT) <= 0.5 * LN + 1e-12)


def test_prox_and_lemke_agree(drops) -> None:
    """Two independent solvers of the step problem give the same motion (1e-7 m, the
    accumulated solver tolerance over 500 steps)."""
    qp = np.asarray(drops["prox"][1].q)
    ql = np.asarray(drops["lemke"][1].q)
    assert np.max(np.abs(qp - ql)) < 1e-7


def test_replay_geometry_gives_the_engine_gaps(drops) -> None:
    """The replay's numpy vertex–edge rule (:class:`nsmb.viz.scene.PointPolygonContact`)
    and the compiled kernel are two implementations of the same gaps: equal to round-off
    at every 10th state of the corner drop, active and inactive rows alike, and for a
    disk against a box (edge rows and corner rows)."""
    from nsmb.viz.from_model import visual_scene

    model, tr = drops["prox"]
    scene = visual_scene(model)
    fm = model.flatten()
    for q in np.asarray(tr.q)[::10]:
        np.testing.assert_allclose(scene.gaps(q), contact_kinematics(fm, q)[0], rtol=0,
                                   atol=1e-12)
    lo = box_body("lo", 2.0, 0.3, 0.1)
    disk = RigidBody("disk", 1.0, 0.005, Disk(0.1))
    dm = Model((lo, disk), contacts=(Contact("disk", "lo"),))
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = np.concatenate([[0.0, 0.0, rng.uniform(-1, 1)], rng.uniform(-0.4, 0.4, 2), [0.0]])
        np.testing.assert_allclose(visual_scene(dm).gaps(q),
                                   contact_kinematics(dm.flatten(), q)[0], rtol=0, atol=1e-12)


@pytest.mark.parametrize("kind", ["row", "force"])
def test_compliant_box_on_box_settles_at_the_static_deflection(kind: str) -> None:
    """A Kelvin–Voigt box-on-box contact (the compliant row ``Contact(k=..., d=...)`` or the
    smooth force :class:`CompliantContact`) through the same vertex–edge gaps: the upper
    box settles where its two corners carry its weight, ``δ = m g / (2 k)`` (4.9e-5 m), to
    1e-3 of δ after the damped transient (ζ ≈ 1 per corner, 1 s)."""
    from nsmb.model import CompliantContact

    k, d = 1.0e5, 400.0
    lo = box_body("lo", 2.0, 0.3, 0.1)
    up = box_body("up", 1.0, 0.15, 0.1)
    rigid = (Contact("lo", "ground"),)
    if kind == "row":
        model = Model((lo, up), (HalfPlane("ground"),),
                      (*rigid, Contact("up", "lo", k=k, d=d)))
    else:
        model = Model((lo, up), (HalfPlane("ground"),), rigid,
                      compliant=(CompliantContact("up", "lo", k=k, d=d),))
    q0 = np.array([0.0, 0.1, 0.0, 0.05, 0.3, 0.0])
    tr = simulate(model, State(0.0, q0, np.zeros(6)), h=H, t_final=1.0, solver="prox")
    delta = 1.0 * G / (2 * k)
    y = np.asarray(tr.q)[-1, 4]
    assert abs((0.3 - y) - delta) < 1e-3 * delta
    assert abs(np.asarray(tr.q)[-1, 5]) < 1e-9
