"""Own SE(2)/SE(3) helpers: round trips and agreement with closed forms."""

import numpy as np

from nsmb.viz import transforms as tf


def _random_rotation(rng):
    q = rng.normal(size=4)
    return tf.quat_to_matrix(q / np.linalg.norm(q))


def test_quaternion_round_trip_including_near_pi_rotations():
    rng = np.random.default_rng(7)
    rots = [_random_rotation(rng) for _ in range(200)]
    rots += [tf.rot_x(np.pi)[:3, :3], tf.rot_y(np.pi - 1e-9)[:3, :3], tf.rot_z(-np.pi)[:3, :3]]
    for R in rots:
        q = tf.quat_from_matrix(tf.from_rp(R, np.zeros(3)))
        assert q.dtype == np.float64 and q[0] >= 0
        assert abs(np.linalg.norm(q) - 1) < 1e-12
        np.testing.assert_allclose(tf.quat_to_matrix(q), R, atol=1e-12)


def test_quaternion_of_axis_rotation_matches_half_angle_formula():
    a = 0.7
    np.testing.assert_allclose(tf.quat_from_matrix(tf.rot_z(a)),
                               [np.cos(a / 2), 0, 0, np.sin(a / 2)], atol=1e-15)


def test_planar_pose_composes_like_se2():
    T1, T2 = tf.planar_pose(0.3, -0.2, 0.5), tf.planar_pose(-1.0, 0.4, -1.2)
    np.testing.assert_allclose(T1 @ T2, tf.se2_to_se3(tf.se2(0.3, -0.2, 0.5)
                                                      @ tf.se2(-1.0, 0.4, -1.2)), atol=1e-15)


def test_align_z_takes_z_to_direction_and_is_a_rotation():
    rng = np.random.default_rng(3)
    dirs = list(rng.normal(size=(50, 3))) + [np.array([0, 0, -2.0]), np.array([0, 0, 1.0])]
    for d in dirs:
        R = tf.align_z(d)
        np.testing.assert_allclose(R @ [0, 0, 1], d / np.linalg.norm(d), atol=1e-12)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) > 0.999
