"""Grasp geometry: quaternions, the top-down grasp pose, and the sensor-to-axis direction sign."""
import math
import unittest

import numpy as np

from regrasp_actions import geometry as g


def yaw_quaternion(yaw):
    return np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)])


def rot_z(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class QuaternionTest(unittest.TestCase):

    def test_round_trip_over_random_rotations(self):
        rng = np.random.default_rng(0)
        for _ in range(500):
            q = rng.normal(size=4)
            q /= np.linalg.norm(q)
            r = g.quaternion_to_matrix(q)
            np.testing.assert_allclose(r.dot(r.T), np.eye(3), atol=1e-12)
            self.assertAlmostEqual(np.linalg.det(r), 1.0)
            back = g.matrix_to_quaternion(r)
            np.testing.assert_allclose(back, q if q[3] >= 0 else -q, atol=1e-12)

    def test_half_turns_and_known_values(self):
        np.testing.assert_allclose(g.quaternion_to_matrix([0, 0, 0, 1]), np.eye(3))
        np.testing.assert_allclose(g.quaternion_to_matrix(yaw_quaternion(math.pi / 2)), rot_z(math.pi / 2), atol=1e-15)
        for r in (np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])):
            np.testing.assert_allclose(g.quaternion_to_matrix(g.matrix_to_quaternion(r)), r, atol=1e-12)
        with self.assertRaises(ValueError):
            g.quaternion_to_matrix([0, 0, 0, 0])

    def test_slerp_halfway(self):
        q = g.quaternion_slerp(yaw_quaternion(0.0), yaw_quaternion(1.0), 0.5)
        np.testing.assert_allclose(q, yaw_quaternion(0.5), atol=1e-12)
        # The shorter way round: -q1 is the same rotation.
        q = g.quaternion_slerp(yaw_quaternion(0.0), -yaw_quaternion(1.0), 0.25)
        np.testing.assert_allclose(q, yaw_quaternion(0.25), atol=1e-12)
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
        tilt = g.matrix_to_quaternion(np.array([[math.cos(0.2), 0, -math.sin(0.2)], [0, 1, 0],
                                                [math.sin(0.2), 0, math.cos(0.2)]]))
        pose = g.grasp_pose([0.5, 0, 0.02], tilt, 0.0)
        np.testing.assert_allclose(pose[:3, 2], [0, 0, -1], atol=1e-12)
        self.assertAlmostEqual(float(np.dot(pose[:3, 1], [1, 0, 0])), 0.0)
        vertical = g.matrix_to_quaternion(np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], dtype=float))
        with self.assertRaises(ValueError):
            g.grasp_pose([0.5, 0, 0.02], vertical, 0.0)

    def test_approach_pose_is_raised(self):
        pose = g.grasp_pose([0.5, 0.0, 0.02], yaw_quaternion(0.0), 0.0)
        up = g.approach_pose(pose, 0.1)
        np.testing.assert_allclose(up[:3, :3], pose[:3, :3])
        np.testing.assert_allclose(up[:3, 3] - pose[:3, 3], [0, 0, 0.1])

    def test_pose_matrix_round_trip(self):
        q = g.matrix_to_quaternion(rot_z(0.7))
        p, back = g.matrix_to_pose(g.pose_matrix([1, 2, 3], q))
        np.testing.assert_allclose(p, [1, 2, 3])
        np.testing.assert_allclose(back, q)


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
