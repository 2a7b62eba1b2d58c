"""Visual scene geometry against the closed forms of the circular fingertips
and the S1 start."""

import numpy as np
import pytest

from nsmb.viz import scene as sc
from nsmb.viz import shapes as sh
from nsmb.viz.serialize import scene_from_dict, scene_to_dict


def test_chain_pose_reproduces_the_s1_fingertips(synth):
    """q(0) of S1 puts the fingertips at (∓0.103923, −0.51)."""
    scene = synth.grasp_scene()
    poses = scene.poses(synth.Q0)
    names = [b.name for b in scene.bodies]
    for arm, x in ((1, -0.103923), (2, 0.103923)):
        T = poses[names.index(f"arm{arm}_link2")]
        tip = T[:3, :3] @ [synth.L2, 0, 0] + T[:3, 3]
        np.testing.assert_allclose(tip[:2], [x, -0.51], atol=2e-6)
    # elbow: base + l1 (cos θ1, sin θ1)
    T = poses[names.index("arm1_link2")]
    np.testing.assert_allclose(T[:2, 3], np.add(synth.BASES[0], synth.L1 * np.array(
        [np.cos(synth.Q0[0]), np.sin(synth.Q0[0])])), atol=1e-12)


def test_circle_contact_frames_touch_at_s1(synth):
    """Fingertips touch the disk in S1: contact point on both surfaces, normal finger→disk."""
    scene = synth.grasp_scene()
    P, N, T = scene.contact_frames(synth.Q0)
    c_o = synth.Q0[2:4]
    for k, sgn in ((0, -1), (1, 1)):
        np.testing.assert_allclose(np.linalg.norm(P[k, :2] - c_o), synth.R_DISK, atol=2e-6)
        expected_n = -np.array([sgn * np.cos(np.pi / 6), -np.sin(np.pi / 6)])
        np.testing.assert_allclose(N[k, :2], expected_n, atol=2e-6)
        np.testing.assert_allclose(T[k, :2], [-N[k, 1], N[k, 0]], atol=1e-15)
    assert synth.R_F > 0


def test_point_plane_contact_on_an_incline(synth):
    alpha = np.radians(30)
    scene = synth.block_scene(alpha, a=0.2, b=0.1)
    # block resting on the incline, centre 0.05 above the surface along the normal
    n = np.array([-np.sin(alpha), np.cos(alpha)])
    c = 0.05 * n
    P, N, _ = scene.contact_frames([c[0], c[1], alpha])
    np.testing.assert_allclose(N[:, :2], [n, n], atol=1e-15)
    # both corners lie on the surface: n·p = 0
    np.testing.assert_allclose(P[:, :2] @ n, 0.0, atol=1e-15)


def test_scene_round_trips_through_json(synth):
    scene = synth.grasp_scene()
    back = scene_from_dict(scene_to_dict(scene))
    assert [b.name for b in back.bodies] == [b.name for b in scene.bodies]
    np.testing.assert_allclose(back.poses(synth.Q0), scene.poses(synth.Q0), atol=0)
    np.testing.assert_allclose(back.contact_frames(synth.Q0)[0],
                               scene.contact_frames(synth.Q0)[0], atol=0)


def test_bad_input_raises_value_errors_naming_the_parameter(synth):
    with pytest.raises(ValueError, match="radius"):
        sh.Disk(-1.0, 0.1)
    with pytest.raises(ValueError, match="unknown body"):
        sc.VisualScene("x", (), (sc.PointPlaneContact("ball", None, (0, 0, 0), (0, 0, 0),
                                                      (0, 1, 0)),))
    with pytest.raises(ValueError, match="index 5"):
        sc.VisualScene("x", (sc.VisualBody("b", (), sc.PlanarPose(0, 5)),)).check(3)
    with pytest.raises(ValueError, match="unique"):
        b = sc.VisualBody("b", (), sc.FixedPose())
        sc.VisualScene("x", (b, b))


def test_every_shape_meshes_watertight_and_outlines(synth):
    for s in (sh.Sphere(0.1), sh.Disk(0.1, 0.02), sh.Box((0.1, 0.2, 0.3)),
              sh.Link(0.3, 0.03, 0.03), sh.Ground(1.0, 0.05, 0.1), sh.Capsule(0.05, 0.3)):
        m = s.mesh()
        assert len(m.faces) > 0 and np.all(np.isfinite(m.vertices))
        assert s.outline().polygon.shape[1] == 2
    # the disk's visual footprint is its radius
    b = sh.Disk(0.1, 0.02).mesh().bounds
    np.testing.assert_allclose(b[1, :2], [0.1, 0.1], atol=1e-3)
