"""Grasp geometry: the top-down grasp pose, and the sensor-to-axis direction sign."""
import math
import unittest

import numpy as np

from regrasp_actions import geometry as g
from tactile_regrasp_common import transforms as tf


def yaw_quaternion(yaw):
    return tf.rpy_to_quaternion(0.0, 0.0, yaw)


def rot_z(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class RotationAngleTest(unittest.TestCase):

    def test_angle_between_two_yaws(self):
        self.assertAlmostEqual(g.rotation_angle(rot_z(0.2), rot_z(-0.3)), 0.5)


class GraspPoseTest(unittest.TestCase):

    def test_top_down_grasp_across_the_axis(self):
        centre = np.array([0.5, 0.1, 0.015])
        yaw = 0.3
        pose = g.grasp_pose(centre, yaw_quaternion(yaw), 0.04, tcp_offset=0.2, tcp_height=0.01)
        axis = rot_z(yaw)[:, 0]
        np.testing.assert_allclose(pose[:3, 2], [0, 0, -1], atol=1e-12)               # pointing down
        self.assertAlmostEqual(float(np.dot(pose[:3, 1], axis)), 0.0)                   # closing across the axis
        np.testing.assert_allclose(pose[:3, :3].dot(pose[:3, :3].T), np.eye(3), atol=1e-12)
        self.assertAlmostEqual(np.linalg.det(pose[:3, :3]), 1.0)
        tcp = g.tcp_position(pose, 0.2)
        np.testing.assert_allclose(tcp, centre + 0.04 * axis + [0, 0, 0.01], atol=1e-12)
        np.testing.assert_allclose(pose[:3, 3], tcp + [0, 0, 0.2], atol=1e-12)           # tool0 above the TCP
        self.assertAlmostEqual(g.grasp_offset_of(pose, centre, yaw_quaternion(yaw), 0.2), 0.04)

    def test_closing_along_x(self):
        pose = g.grasp_pose([0.4, 0, 0], yaw_quaternion(0.0), 0.0, closing_axis='x')
        self.assertAlmostEqual(abs(pose[1, 0]), 1.0)                                   # tool x along base y
        np.testing.assert_allclose(pose[:3, 2], [0, 0, -1], atol=1e-12)
        with self.assertRaises(ValueError):
            g.grasp_pose([0.4, 0, 0], yaw_quaternion(0.0), 0.0, closing_axis='z')

    def test_yaw_nearest_the_current_tool(self):
        # The default UR pose of the sim: tool0 x = -y, y = -x, z down.
        current = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
        for yaw in np.linspace(-math.pi, math.pi, 37):
            pose = g.grasp_pose([0.5, 0.0, 0.02], yaw_quaternion(yaw), 0.0, current_rotation=current)
            # Of the two yaws half a turn apart, the chosen one is within a quarter turn of the current one.
            self.assertLessEqual(g.rotation_angle(pose[:3, :3], current), math.pi / 2 + 1e-9)
            other = pose[:3, :3].dot(np.diag([-1.0, -1.0, 1.0]))
            self.assertLessEqual(g.rotation_angle(pose[:3, :3], current), g.rotation_angle(other, current) + 1e-9)

    def test_tilted_object_axis_is_flattened_and_vertical_axis_refused(self):
        tilt = tf.matrix_to_quaternion(np.array([[math.cos(0.2), 0, -math.sin(0.2)], [0, 1, 0],
                                                [math.sin(0.2), 0, math.cos(0.2)]]))
        pose = g.grasp_pose([0.5, 0, 0.02], tilt, 0.0)
        np.testing.assert_allclose(pose[:3, 2], [0, 0, -1], atol=1e-12)
        self.assertAlmostEqual(float(np.dot(pose[:3, 1], [1, 0, 0])), 0.0)
        vertical = tf.matrix_to_quaternion(np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], dtype=float))
        with self.assertRaises(ValueError):
            g.grasp_pose([0.5, 0, 0.02], vertical, 0.0)

    def test_approach_pose_is_raised(self):
        pose = g.grasp_pose([0.5, 0.0, 0.02], yaw_quaternion(0.0), 0.0)
        up = g.approach_pose(pose, 0.1)
        np.testing.assert_allclose(up[:3, :3], pose[:3, :3])
        np.testing.assert_allclose(up[:3, 3] - pose[:3, 3], [0, 0, 0.1])


class DirectionSignTest(unittest.TestCase):
    """Hand-worked: axis +x, gravity -z, so axis x gravity = +y: the +x end going down turns the object about +y."""

    def test_sensor_facing_plus_y_sees_plus(self):
        self.assertEqual(g.direction_sign([1, 0, 0], [0, 1, 0]), 1)

    def test_sensor_facing_minus_y_sees_minus(self):
        # The gel on the other finger (z pointing along -y) sees the same turn clockwise the other way.
        self.assertEqual(g.direction_sign([1, 0, 0], [0, -1, 0]), -1)

    def test_reversed_axis_flips_the_sign(self):
        self.assertEqual(g.direction_sign([-1, 0, 0], [0, 1, 0]), -1)

    def test_object_along_y(self):
        # axis +y: (+y) x (-z) = -x; a sensor looking along +x sees the +y end dropping as negative.
        self.assertEqual(g.direction_sign([0, 1, 0], [1, 0, 0]), -1)
        self.assertEqual(g.direction_sign([0, 1, 0], [-1, 0, 0]), 1)

    def test_agrees_with_the_simulated_gelsight(self):
        # The sim's image: the object's +axis along image +x, gravity along image +y, so z = x cross y, and a
        # positive (+axis side down) turn is drawn as a positive angle: the sign must be +1.
        for yaw in np.linspace(-3.0, 3.0, 13):
            axis = rot_z(yaw)[:, 0]
            sensor_z = np.cross(axis, [0.0, 0.0, -1.0])
            self.assertEqual(g.direction_sign(axis, sensor_z), 1)

    def test_rotation_of_a_cog_plus_side_object_is_positive_about_the_sensor_z(self):
        # Numerically: turn the object about the grasp by the gravity torque, and read the angle about z_sensor.
        axis, gravity = np.array([np.cos(0.4), np.sin(0.4), 0.0]), np.array([0.0, 0.0, -1.0])
        torque = np.cross(0.05 * axis, 0.3 * 9.81 * gravity)          # centre of gravity 5 cm on the +axis side
        for sensor_z in (np.cross(axis, gravity), -np.cross(axis, gravity)):
            angle_seen = float(np.dot(torque, sensor_z))              # small rotation along the torque
            self.assertEqual(np.sign(angle_seen), g.direction_sign(axis, sensor_z))

    def test_a_sensor_not_facing_across_the_axis_is_refused(self):
        with self.assertRaises(ValueError):
            g.direction_sign([1, 0, 0], [0, 0, 1])       # looking down
        with self.assertRaises(ValueError):
            g.direction_sign([1, 0, 0], [1, 0, 0])       # looking along the axis
        with self.assertRaises(ValueError):
            g.direction_sign([0, 0, 1], [0, 1, 0])       # axis along gravity


if __name__ == '__main__':
    unittest.main()
