"""General convex polygons (:class:`nsmb.model.Polygon`) as contact shapes, against analytic
answers.

- a uniform triangle resting on an edge: its two lower vertices carry the weight in the
  lever ratio of the centroid, to the solver's tolerance, and it does not move;
- a regular hexagon on a rough incline stays at rest below the tipping angle ``π/6`` and
  tips over its downhill vertex above it (the centroid passes over that vertex);
- a triangle on a box body on the ground: vertex–edge contacts carry the triangle's weight in
  the same ratio, the ground both bodies' weights;
- the lamina's mass properties against closed forms, the validation of the vertices, and the
  replay geometry (an extruded prism) through ``visual.json``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from nsmb.model import Box, Contact, HalfPlane, Model, Polygon, RigidBody, State
from nsmb.simulate import simulate

G = 9.81
H = 1e-3


def lamina(name: str, m: float, shape: Polygon) -> RigidBody:
    """A uniform lamina of ``shape`` (centred on its centroid)."""
    shape = shape.centered()
    return RigidBody(name, m, shape.mass_properties(m)[1], shape)


def cols(model: Model, prefix: str) -> list[int]:
    return [i for i, lab in enumerate(model.contact_labels) if lab.startswith(prefix)]


TRIANGLE = Polygon(((0.0, 0.0), (0.3, 0.0), (0.0, 0.2)))  # centroid (0.1, 0.2/3)


def test_mass_properties_match_the_closed_forms() -> None:
    """Rectangle ``m (w² + h²)/12``, regular n-gon ``m R² (1 + 2 cos² (π/n))/6``, right
    triangle about its centroid ``m (a² + b²)/18``, and the centroid of the triangle."""
    m = 2.0
    rect = Polygon(((-0.2, -0.1), (0.2, -0.1), (0.2, 0.1), (-0.2, 0.1)))
    assert rect.mass_properties(m)[1] == pytest.approx(m * (0.4**2 + 0.2**2) / 12, rel=1e-14)
    for n in (3, 5, 6, 12):
        R = 0.1
        I = Polygon.regular(n, R).mass_properties(m)[1]
        assert I == pytest.approx(m * R**2 * (1 + 2 * math.cos(math.pi / n) ** 2) / 6, rel=1e-12)
    (cx, cy), I = TRIANGLE.mass_properties(m)
    assert (cx, cy) == pytest.approx((0.1, 0.2 / 3), rel=1e-14)
    assert I == pytest.approx(m * (0.3**2 + 0.2**2) / 18, rel=1e-12)
    c = TRIANGLE.centered()
    assert np.allclose(c.mass_properties(m)[0], 0.0, atol=1e-15)


def test_vertices_are_validated_and_stored_counter_clockwise() -> None:
    cw = Polygon(((0.0, 0.0), (0.0, 0.2), (0.3, 0.0)))
    assert cw.vertices == ((0.3, 0.0), (0.0, 0.2), (0.0, 0.0))  # reversed: counter-clockwise
    for bad, word in ((((0, 0), (1, 0)), "at least 3"),
                      (((0, 0), (1, 0), (2, 0)), "strictly convex"),
                      (((0, 0), (2, 0), (1, 0.2), (1, 1)), "strictly convex"),
                      (((0, 0), (1, 0), (1, float("nan"))), "finite"),
                      (((0, 0), (1, 0), "x"), "pairs"),
                      # a pentagram: every turn to the same side, the edges wind twice
                      (tuple((math.cos(a), math.sin(a)) for a in 4 * math.pi / 5 * np.arange(5)),
                       "wind")):
        with pytest.raises(ValueError, match=word):
            Polygon(bad)
    with pytest.raises(ValueError, match="n must be"):
        Polygon.regular(2, 0.1)


def test_triangle_rests_on_an_edge_with_the_lever_loads() -> None:
    """The lower vertices at ``x = -0.1`` and ``0.2`` about the centroid carry ``2/3`` and
    ``1/3`` of ``m g h`` per step (moment balance about the centroid)."""
    tri = lamina("tri", 1.5, TRIANGLE)
    model = Model((tri,), (HalfPlane("ground"),), (Contact("tri", "ground", mu=0.5),))
    q0 = np.array([0.0, 0.2 / 3, 0.0])
    tr = simulate(model, State(0.0, q0, np.zeros(3)), h=H, t_final=0.3)
    LN = np.asarray(tr.lambda_n)
    verts = np.asarray(tri.shape.vertices)
    low = [i for i, v in enumerate(verts) if abs(v[1] + 0.2 / 3) < 1e-12]
    top = [i for i in range(3) if i not in low]
    w = 1.5 * G * H
    for i, j in (low, low[::-1]):
        share = abs(verts[j, 0]) / 0.3  # the other vertex's lever about the centroid
        # the solver's tolerance 1e-9 on impulses of 1.5e-2 N s
        np.testing.assert_allclose(LN[:, i], share * w, rtol=1e-7)
    assert np.all(LN[:, top] == 0.0)
    assert np.max(np.abs(np.asarray(tr.q) - q0)) < 1e-10
    assert np.all(np.asarray(tr.status) == 0)


def hexagon_on_incline(theta: float) -> tuple[Model, State]:
    """A 1 kg regular hexagon (circumradius 0.1 m) resting on a face on the plane through the
    origin with normal ``(sin θ, cos θ)`` (descending to +x), ``μ = 1 > tan θ``."""
    R = 0.1
    hexa = lamina("hex", 1.0, Polygon.regular(6, R))
    n = np.array([math.sin(theta), math.cos(theta)])
    model = Model((hexa,), (HalfPlane("slope", (0.0, 0.0), tuple(n)),),
                  (Contact("hex", "slope", mu=1.0),))
    c = R * math.cos(math.pi / 6) * n  # the apothem along the normal: the face on the plane
    return model, State(0.0, np.array([c[0], c[1], -theta]), np.zeros(3))


@pytest.mark.parametrize("deg", [29.0, 31.0])
def test_hexagon_tips_above_pi_over_6(deg: float) -> None:
    """Below 30° the weight's line passes inside the face and the hexagon stays at rest
    (friction holds: tan θ < μ); above it the line passes outside the downhill vertex and
    the hexagon turns over that vertex."""
    theta = math.radians(deg)
    model, s0 = hexagon_on_incline(theta)
    tr = simulate(model, s0, h=H, t_final=1.0)
    q, u = np.asarray(tr.q), np.asarray(tr.u)
    assert np.all(np.asarray(tr.status) == 0)
    if deg < 30.0:
        # the first (cold) step solves to the tolerance 1e-9 N s: through the hexagon's
        # inertia about a vertex (1.4e-2 kg m², lever 0.1 m) up to 1e-8 rad/s (1.3e-8
        # measured); the warm-started steps then hold it at rest to round-off
        assert np.max(np.abs(u)) < 1e-7 and np.max(np.abs(u[-1])) < 1e-12
        assert np.max(np.abs(q - s0.q)) < 1e-9
    else:
        # descending to +x is a clockwise turn: φ decreases past the next face (π/3)
        assert q[-1, 2] - s0.q[2] < -math.pi / 3
        # the centre moved downhill
        assert q[-1, 0] > s0.q[0] + 0.05


def test_triangle_on_a_box_carries_its_weight_through_vertex_edge_contacts() -> None:
    tri = lamina("tri", 1.0, TRIANGLE)
    box = RigidBody("box", 2.0, 2.0 * (0.6**2 + 0.2**2) / 12, Box(0.3, 0.1))
    model = Model((box, tri), (HalfPlane("ground"),),
                  (Contact("box", "ground", mu=0.5), Contact("tri", "box", mu=0.5)))
    q0 = np.array([0.0, 0.1, 0.0, 0.05, 0.2 + 0.2 / 3, 0.0])
    tr = simulate(model, State(0.0, q0, np.zeros(6)), h=H, t_final=0.3)
    LN = np.asarray(tr.lambda_n)
    on_box = LN[:, cols(model, "tri/box")]
    carried = np.sort(on_box[-1][on_box[-1] > 0])
    np.testing.assert_allclose(carried, np.array([1 / 3, 2 / 3]) * G * H, rtol=1e-7)
    np.testing.assert_allclose(LN[:, cols(model, "box/ground")].sum(axis=1), 3.0 * G * H,
                               rtol=1e-7)
    assert np.max(np.abs(np.asarray(tr.q) - q0)) < 1e-10


def test_replay_draws_the_polygon_as_a_prism(tmp_path) -> None:
    from nsmb.viz.from_model import visual_scene
    from nsmb.viz.serialize import load_scene, save_scene
    from nsmb.viz.shapes import Prism

    tri = lamina("tri", 1.0, TRIANGLE)
    model = Model((tri,), (HalfPlane("ground"),), (Contact("tri", "ground"),))
    scene = visual_scene(model)
    save_scene(scene, tmp_path / "visual.json")
    json.loads((tmp_path / "visual.json").read_text())
    back = load_scene(tmp_path / "visual.json")
    shp = next(b for b in back.bodies if b.name == "tri").visuals[0].shape
    assert isinstance(shp, Prism) and shp.vertices == tri.shape.vertices
    mesh = shp.mesh()
    assert len(mesh.vertices) == 6 and mesh.is_watertight
    assert mesh.volume == pytest.approx(0.5 * 0.3 * 0.2 * shp.depth, rel=1e-12)
