"""Rotations and poses: round trips, the rpy convention, slerp, bad input."""
import math
import unittest

import numpy as np

from tactile_regrasp_common import transforms as tf


def random_quaternions(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


class TransformsTest(unittest.TestCase):

    def test_quaternion_matrix_round_trip_with_w_non_negative(self):
        rng = np.random.default_rng(3)
        for q in random_quaternions(rng, 300):
            back = tf.matrix_to_quaternion(tf.quaternion_to_matrix(q))
            self.assertGreaterEqual(back[3], 0.0)
            np.testing.assert_allclose(back, q if q[3] >= 0 else -q, atol=1e-12)
            r = tf.quaternion_to_matrix(q)
            np.testing.assert_allclose(r.dot(r.T), np.eye(3), atol=1e-12)
            self.assertAlmostEqual(np.linalg.det(r), 1.0)

    def test_half_turns_take_every_branch(self):
        np.testing.assert_allclose(tf.quaternion_to_matrix([0, 0, 0, 1]), np.eye(3))
        for r in (np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])):
            np.testing.assert_allclose(tf.quaternion_to_matrix(tf.matrix_to_quaternion(r)), r, atol=1e-12)

    def test_rpy_is_z_then_y_then_x_about_fixed_axes(self):
        roll, pitch, yaw = 0.3, -0.7, 2.1

        def axis(a, angle):
            c, s = math.cos(angle), math.sin(angle)
            return {'x': np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
                    'y': np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
                    'z': np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[a]
        expected = axis('z', yaw).dot(axis('y', pitch)).dot(axis('x', roll))
        np.testing.assert_allclose(tf.rpy_to_matrix(roll, pitch, yaw), expected, atol=1e-12)
        np.testing.assert_allclose(tf.quaternion_to_matrix(tf.rpy_to_quaternion(roll, pitch, yaw)), expected,
                                   atol=1e-12)
        self.assertAlmostEqual(tf.yaw_of(tf.rpy_to_quaternion(0.0, 0.0, -2.5)), -2.5)

    def test_pose_round_trip_and_inverse(self):
        q = tf.rpy_to_quaternion(0.1, 0.2, 0.3)
        t = tf.pose_matrix([0.4, -0.2, 0.9], q)
        position, quaternion = tf.matrix_to_pose(t)
        np.testing.assert_allclose(position, [0.4, -0.2, 0.9])
        np.testing.assert_allclose(quaternion, q, atol=1e-12)
        np.testing.assert_allclose(tf.rigid_inverse(t).dot(t), np.eye(4), atol=1e-12)

    def test_slerp_ends_middle_and_shorter_arc(self):
        a = tf.rpy_to_quaternion(0.0, 0.0, 0.0)
        b = tf.rpy_to_quaternion(0.0, 0.0, 1.0)
        np.testing.assert_allclose(tf.quaternion_slerp(a, b, 0.0), a, atol=1e-12)
        np.testing.assert_allclose(tf.quaternion_slerp(a, b, 1.0), b, atol=1e-12)
        self.assertAlmostEqual(tf.yaw_of(tf.quaternion_slerp(a, b, 0.5)), 0.5)
        self.assertAlmostEqual(tf.yaw_of(tf.quaternion_slerp(a, -b, 0.5)), 0.5)   # -b is the same rotation

    def test_bad_input(self):
        for bad in ([0, 0, 0, 0], [float('nan'), 0, 0, 1], [0, 0, 1]):
            with self.assertRaises(ValueError):
                tf.quaternion_to_matrix(bad)
        with self.assertRaises(ValueError):
            tf.rpy_to_matrix(float('inf'), 0, 0)
        with self.assertRaises(ValueError):
            tf.pose_matrix([0, 0], [0, 0, 0, 1])


if __name__ == '__main__':
    unittest.main()
