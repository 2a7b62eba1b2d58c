"""A URDF file's collision primitives as the contacts of the spatial step
(:func:`nsmb.spatial.collision_shapes`, :func:`nsmb.spatial.chain_plane_contacts`).

A slider (one prismatic joint along z) whose link carries a box and a sphere falls freely
onto the floor, lands on the box's four lower corners and rests, the floor carrying its
weight; every shape's points sit where the URDF puts them at any configuration of a
three-joint arm (box, sphere, cylinder and mesh primitives, checked against the chain's
forward kinematics).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nsmb.robots import load_urdf
from nsmb.robots.dynamics import fk
from nsmb.spatial import (
    ConvexHull,
    Frame,
    SpatialModel,
    Sphere,
    chain_plane_contacts,
    collision_shapes,
    simulate,
)

G = 9.81
SLIDER = """<?xml version="1.0"?>
<robot name="slider">
  <link name="world"/>
  <link name="carriage">
    <inertial><origin xyz="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.2 0.1 0.04"/></geometry>
    </collision>
    <collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="lift" type="prismatic">
    <parent link="world"/><child link="carriage"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="100" velocity="10"/>
  </joint>
</robot>
"""

ARM = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0.15 0 0"/><mass value="1.0"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0076" iyz="0" izz="0.0076"/></inertial>
    <collision><origin xyz="0.15 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.3"/></geometry></collision>
  </link>
  <link name="fore">
    <inertial><origin xyz="0.15 0 0"/><mass value="1.0"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0076" iyz="0" izz="0.0076"/></inertial>
    <collision><origin xyz="0.15 0 0" rpy="0.3 0 0"/><geometry><box size="0.3 0.04 0.04"/>
      </geometry></collision>
    <collision><origin xyz="0.3 0 0"/><geometry><mesh filename="package://arm/meshes/tip.stl"
      scale="0.5 0.5 0.5"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="40" velocity="4"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="40" velocity="4"/>
  </joint>
</robot>
"""


def test_a_slider_with_a_box_collision_falls_lands_on_four_corners_and_rests(tmp_path):
    path = tmp_path / "slider.urdf"
    path.write_text(SLIDER)
    chain = load_urdf(path)
    contacts = chain_plane_contacts(chain, 0, (0, 0, 0), (0, 0, 1), mu=0.5)
    assert len(contacts) == 8 + 1  # the box's corners and the sphere
    assert contacts[0].name.startswith("slider/carriage#0")
    model = SpatialModel(chains=(chain,), contacts=contacts, gravity=(0, 0, -G))
    z0 = 0.05  # the box's lower face 3 cm above the floor
    h = 1e-3
    r = simulate(model, model.state(chain_q=[[z0]]), h=h, t_final=1.0, tol=1e-9)
    assert r.status == "ok" and r.unconverged_steps == 0
    air = r.n_active[: -1] == 0
    k = int(np.argmax(~air))  # the first step with a contact
    np.testing.assert_allclose(r.q[: k + 1, 0], z0 - 0.5 * G * r.t[: k + 1] ** 2, atol=1e-12)
    assert np.all(r.n_active[k:] == 4) and np.all(r.lambda_n[k:, 8] == 0)  # sphere above
    # at rest on the corners, within one step's approach (h · √(2 g · 0.03) = 0.8 mm)
    assert abs(r.q[-1, 0] - 0.02) < h * math.sqrt(2 * G * 0.03)
    rest = slice(k + 50, None)
    np.testing.assert_allclose(r.lambda_n[rest, :8].sum(axis=1), 2.0 * G * h, rtol=0, atol=1e-9)


def test_collision_points_follow_the_links_at_any_configuration(tmp_path):
    import trimesh

    (tmp_path / "meshes").mkdir()
    tip = trimesh.creation.icosphere(subdivisions=1, radius=0.04)
    tip.export(tmp_path / "meshes" / "tip.stl")
    path = tmp_path / "arm.urdf"
    path.write_text(ARM)
    chain = load_urdf(path)
    shapes = collision_shapes(chain, 0, mesh_dir=tmp_path, cylinder_sections=12)
    kinds = [type(s).__name__ for s in shapes]
    assert kinds == ["ConvexHull", "Box", "ConvexHull"]
    assert len(shapes[0].vertices) == 24  # the cylinder's two 12-point rims
    assert isinstance(shapes[2], ConvexHull) and len(shapes[2].vertices) == len(tip.vertices)
    rng = np.random.default_rng(3)
    for q in rng.uniform(-2, 2, size=(5, 2)):
        T = fk(chain, q)
        for shape, prim in zip(shapes, [c for frame in chain.collision for c in frame],
                               strict=True):
            k = shape.frame.link + 1
            pose = T[k] @ prim.pose  # where the URDF puts the primitive
            local = np.array([f.position for f, _ in shape.spheres()])
            world = local @ T[k][:3, :3].T + T[k][:3, 3]
            # every point, moved back into the primitive's frame, is a point of it
            inside = (world - pose[:3, 3]) @ pose[:3, :3]
            if prim.kind == "box":
                np.testing.assert_allclose(
                    np.abs(inside), np.broadcast_to(0.5 * np.asarray(prim.size), inside.shape),
                    rtol=0, atol=1e-12)
            elif prim.kind == "cylinder":
                rad = np.hypot(inside[:, 0], inside[:, 1])
                np.testing.assert_allclose(rad, prim.size[0], rtol=0, atol=1e-12)
                np.testing.assert_allclose(np.abs(inside[:, 2]), 0.5 * prim.size[1],
                                           atol=1e-12)
            else:  # the mesh, scaled by 0.5: its vertices on a sphere of 0.02 m
                np.testing.assert_allclose(np.linalg.norm(inside, axis=1), 0.02, atol=1e-12)


def test_bad_collision_input_is_refused(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(ARM)
    chain = load_urdf(path)
    with pytest.raises(ValueError, match="collision mesh 'package://arm/meshes/tip.stl'"):
        collision_shapes(chain, 0, mesh_dir=tmp_path)
    with pytest.raises(ValueError, match="cylinder_sections"):
        collision_shapes(chain, 0, cylinder_sections=2)
    with pytest.raises(ValueError, match="no collision"):
        collision_shapes(chain.replace(collision=()), 0)
    with pytest.raises(ValueError, match="radius"):
        Sphere(Frame.body(0), -1.0)


def test_example_robot_data_arms_give_contacts_from_their_collision_meshes():
    """Panda and UR5 (``example-robot-data``): every collision mesh resolves from the
    package's ``robots`` directory and becomes one convex hull per primitive."""
    from tests.robots.test_urdf_pinocchio import ROBOTS, _robots_dir

    root = _robots_dir()
    for rel, tip in ROBOTS.values():
        chain = load_urdf(root / rel, tip_link=tip)
        prims = [c for frame in chain.collision for c in frame]
        shapes = collision_shapes(chain, 0, mesh_dir=root)
        assert len(shapes) == len(prims) > 0
        contacts = chain_plane_contacts(chain, 0, (0, 0, -1.0), (0, 0, 1), mesh_dir=root)
        assert len(contacts) == sum(len(s.spheres()) for s in shapes)
        SpatialModel(chains=(chain,), contacts=contacts)  # a valid model
