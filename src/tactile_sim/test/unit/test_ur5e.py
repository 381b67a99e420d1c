"""Unit tests of tactile_sim.ur5e (no ROS): kinematics, trajectory validation, trajectory sampling."""
import math
import unittest

import numpy as np

from tactile_regrasp_common import transforms
from tactile_sim import ur5e

D1, A2, A3, D4, D5, D6 = 0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996
HALF_PI = math.pi / 2


def _rotation_about(axis, angle):
    """Rodrigues: rotation matrix about a unit axis."""
    axis = np.asarray(axis, dtype=float)
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * k.dot(k)


def _screw_motion(axis, point, angle):
    """4x4 rigid motion: rotation by angle about the line through point along axis."""
    t = np.eye(4)
    r = _rotation_about(axis, angle)
    t[:3, :3] = r
    t[:3, 3] = np.asarray(point) - r.dot(point)
    return t


def product_of_exponentials(q):
    """tool0 in `base` from the joint axes of the zero configuration (derived by hand, not from DH).

    At q = 0 the arm lies along -x of `base`: shoulder_pan turns about +z through the origin; shoulder_lift,
    elbow and wrist_1 about -y through (0, 0, d1), (a2, 0, d1), (a2+a3, 0, d1); wrist_2 about -z through
    (a2+a3, -d4, d1); wrist_3 about -y through (a2+a3, -d4, d1-d5). tool0 sits at (a2+a3, -d4-d6, d1-d5)
    with x along +x, y along +z, z along -y of `base`.
    """
    axes = [(0, 0, 1), (0, -1, 0), (0, -1, 0), (0, -1, 0), (0, 0, -1), (0, -1, 0)]
    points = [(0, 0, 0), (0, 0, D1), (A2, 0, D1), (A2 + A3, 0, D1), (A2 + A3, -D4, D1), (A2 + A3, -D4, D1 - D5)]
    home = np.eye(4)
    home[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    home[:3, 3] = (A2 + A3, -D4 - D6, D1 - D5)
    t = np.eye(4)
    for axis, point, angle in zip(axes, points, q):
        t = t.dot(_screw_motion(axis, point, angle))
    return t.dot(home)


class KinematicsTest(unittest.TestCase):

    def setUp(self):
        self.kin = ur5e.UR5eKinematics()

    def test_zero_pose_in_base(self):
        t = self.kin.forward([0.0] * 6)
        np.testing.assert_allclose(t[:3, 3], [-0.8172, -0.2329, 0.0628], atol=1e-9)
        np.testing.assert_allclose(t[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)

    def test_zero_pose_in_base_link(self):
        t = self.kin.forward_base_link([0.0] * 6)
        np.testing.assert_allclose(t[:3, 3], [0.8172, 0.2329, 0.0628], atol=1e-9)

    def test_straight_up(self):
        t = self.kin.forward([0.0, -HALF_PI, 0.0, -HALF_PI, 0.0, 0.0])
        # upper arm, forearm and wrist_1 stacked on the shoulder; the wrist offsets d4, d6 along -y
        np.testing.assert_allclose(t[:3, 3], [0.0, -(D4 + D6), D1 - A2 - A3 + D5], atol=1e-9)
        np.testing.assert_allclose(t[:3, 2], [0.0, -1.0, 0.0], atol=1e-12)  # tool z horizontal, along -y

    def test_shoulder_pan_rotates_about_z(self):
        t = self.kin.forward([HALF_PI, 0.0, 0.0, 0.0, 0.0, 0.0])
        np.testing.assert_allclose(t[:3, 3], [0.2329, -0.8172, 0.0628], atol=1e-9)

    def test_wrist_3_turns_tool_about_its_z(self):
        t0 = self.kin.forward([0.0] * 6)
        t = self.kin.forward([0.0, 0.0, 0.0, 0.0, 0.0, 0.7])
        np.testing.assert_allclose(t[:3, 3], t0[:3, 3], atol=1e-12)
        np.testing.assert_allclose(t[:3, 2], t0[:3, 2], atol=1e-12)
        self.assertAlmostEqual(float(t[:3, 0].dot(t0[:3, 0])), math.cos(0.7), places=12)

    def test_matches_product_of_exponentials(self):
        rng = np.random.RandomState(7)
        poses = [[0.0, -1.571, 1.571, -1.571, -1.571, 0.0], [0.3, -0.9, 1.2, -2.0, 0.4, 2.5]]
        poses += [rng.uniform(-math.pi, math.pi, 6) for _ in range(20)]
        for q in poses:
            np.testing.assert_allclose(self.kin.forward(q), product_of_exponentials(q), atol=1e-12,
                                       err_msg='q = %s' % list(q))

    def test_default_pose_is_tool_down_in_front(self):
        t = self.kin.forward_base_link([0.0, -1.571, 1.571, -1.571, -1.571, 0.0])
        np.testing.assert_allclose(t[:3, 3], [0.4918, 0.1333, 0.4879], atol=1e-3)
        np.testing.assert_allclose(t[:3, 2], [0.0, 0.0, -1.0], atol=1e-3)

    def test_base_link_is_base_turned_half_about_z(self):
        q = [0.2, -1.0, 1.3, -0.5, 0.8, -0.3]
        in_base = self.kin.forward(q)
        in_base_link = self.kin.forward_base_link(q)
        np.testing.assert_allclose(in_base_link[:2, :], -in_base[:2, :], atol=1e-12)
        np.testing.assert_allclose(in_base_link[2:, :], in_base[2:, :], atol=1e-12)

    def test_overrides(self):
        kin = ur5e.UR5eKinematics({'d': [0.2, 0, 0, 0.1333, 0.0997, 0.0996], 'hash': 'calib_123'})
        np.testing.assert_allclose(kin.forward([0.0] * 6)[:3, 3], [-0.8172, -0.2329, 0.2 - 0.0997], atol=1e-9)
        offsets = ur5e.UR5eKinematics({'theta': [HALF_PI, 0, 0, 0, 0, 0]})
        np.testing.assert_allclose(offsets.forward([0.0] * 6), self.kin.forward([HALF_PI, 0, 0, 0, 0, 0]),
                                   atol=1e-12)
        with self.assertRaises(ValueError):
            ur5e.UR5eKinematics({'d': [0.1, 0.2]})
        with self.assertRaises(ValueError):
            ur5e.UR5eKinematics({'dd': [0.0] * 6})

    def test_quaternion(self):
        np.testing.assert_allclose(transforms.matrix_to_quaternion(ur5e.T_BASE_LINK_BASE), [0, 0, 1, 0], atol=1e-12)
        rng = np.random.RandomState(3)
        for _ in range(50):
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            angle = rng.uniform(-math.pi, math.pi)
            q = transforms.matrix_to_quaternion(_rotation_about(axis, angle))
            expected = np.append(axis * math.sin(angle / 2), math.cos(angle / 2))
            if expected[3] < 0:
                expected = -expected
            np.testing.assert_allclose(q, expected, atol=1e-9)

    def test_joint_orders(self):
        self.assertEqual(ur5e.JOINT_NAMES, ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
                                            'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint'))
        self.assertEqual(ur5e.JOINT_STATES_ORDER, ('elbow_joint', 'shoulder_lift_joint', 'shoulder_pan_joint',
                                                   'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint'))


NAMES = list(ur5e.JOINT_NAMES)
P6 = [0.0] * 6


class ValidationTest(unittest.TestCase):

    def check(self, names, points, code, words=()):
        result, text = ur5e.validate_trajectory(names, points)
        self.assertEqual(result, code, text)
        for word in words:
            self.assertIn(word, text)

    def test_valid(self):
        self.check(NAMES, [(P6, [], 1.0), (P6, None, 2.0)], ur5e.SUCCESSFUL)
        self.check(list(reversed(NAMES)), [(P6, P6, 0.0), (P6, P6, 0.5, P6)], ur5e.SUCCESSFUL)

    def test_wrong_name(self):
        self.check(NAMES[:5] + ['wrist_4_joint'], [(P6, [], 1.0)], ur5e.INVALID_JOINTS, ['wrist_4_joint'])

    def test_missing_name(self):
        self.check(NAMES[:5], [(P6[:5], [], 1.0)], ur5e.INVALID_JOINTS, ['wrist_3_joint'])

    def test_extra_name(self):
        self.check(NAMES + ['gripper'], [(P6 + [0.0], [], 1.0)], ur5e.INVALID_JOINTS, ['gripper'])

    def test_duplicate_name(self):
        self.check(NAMES[:5] + ['elbow_joint'], [(P6, [], 1.0)], ur5e.INVALID_JOINTS, ['duplicate', 'elbow_joint'])

    def test_no_names(self):
        self.check([], [(P6, [], 1.0)], ur5e.INVALID_JOINTS)

    def test_no_points(self):
        self.check(NAMES, [], ur5e.INVALID_GOAL, ['no points'])

    def test_wrong_position_count(self):
        self.check(NAMES, [(P6, [], 1.0), ([0.0] * 5, [], 2.0)], ur5e.INVALID_GOAL, ['point 1', '5 positions'])

    def test_wrong_velocity_count(self):
        self.check(NAMES, [(P6, [0.0] * 3, 1.0)], ur5e.INVALID_GOAL, ['velocities'])

    def test_wrong_acceleration_count(self):
        self.check(NAMES, [(P6, [], 1.0, [0.0])], ur5e.INVALID_GOAL, ['accelerations'])

    def test_non_finite(self):
        self.check(NAMES, [([float('nan')] + P6[1:], [], 1.0)], ur5e.INVALID_GOAL, ['non-finite'])

    def test_equal_times(self):
        self.check(NAMES, [(P6, [], 1.0), (P6, [], 1.0)], ur5e.INVALID_GOAL, ['strictly increasing'])

    def test_decreasing_times(self):
        self.check(NAMES, [(P6, [], 2.0), (P6, [], 1.0)], ur5e.INVALID_GOAL, ['strictly increasing'])

    def test_negative_time(self):
        self.check(NAMES, [(P6, [], -0.5)], ur5e.INVALID_GOAL, ['negative'])

    def test_reorder(self):
        names = list(reversed(NAMES))
        raw = [([6, 5, 4, 3, 2, 1], [], 1.0), ([1] * 6, [0.1 * i for i in range(6)], 2.0)]
        points = ur5e.reorder_points(names, raw)
        np.testing.assert_allclose(points[0][0], [1, 2, 3, 4, 5, 6])
        self.assertIsNone(points[0][1])
        np.testing.assert_allclose(points[1][1], [0.5, 0.4, 0.3, 0.2, 0.1, 0.0])
        self.assertEqual([p[2] for p in points], [1.0, 2.0])


class SamplerTest(unittest.TestCase):

    START = np.zeros(6)
    A = np.full(6, 1.0)
    B = np.full(6, 3.0)

    def linear(self, scaling=1.0):
        return ur5e.TrajectorySampler(self.START, [(self.A, None, 1.0), (self.B, None, 2.0)], scaling)

    def test_linear_positions(self):
        s = self.linear()
        self.assertAlmostEqual(s.duration, 2.0)
        np.testing.assert_allclose(s.sample(0.0)[0], self.START)
        np.testing.assert_allclose(s.sample(0.5)[0], 0.5 * self.A)
        np.testing.assert_allclose(s.sample(1.0)[0], self.A)
        np.testing.assert_allclose(s.sample(1.5)[0], 0.5 * (self.A + self.B))
        np.testing.assert_allclose(s.sample(1.5)[1], self.B - self.A)  # 2 rad in 1 s
        np.testing.assert_allclose(s.sample(2.0)[0], self.B)

    def test_holds_after_end(self):
        s = self.linear()
        for t in (2.0, 2.001, 5.0, 100.0):
            positions, velocities = s.sample(t)
            np.testing.assert_allclose(positions, self.B)
            np.testing.assert_allclose(velocities, np.zeros(6))
        np.testing.assert_allclose(s.final_positions, self.B)

    def test_speed_scaling_doubles_duration(self):
        full, half = self.linear(1.0), self.linear(0.5)
        self.assertAlmostEqual(half.duration, 2 * full.duration)
        self.assertAlmostEqual(half.nominal_duration, full.duration)
        for t in (0.3, 0.9, 1.4, 1.99):
            np.testing.assert_allclose(half.sample(2 * t)[0], full.sample(t)[0])
            np.testing.assert_allclose(half.sample(2 * t)[1], 0.5 * full.sample(t)[1])
        np.testing.assert_allclose(half.sample(3.0)[0], 0.5 * (self.A + self.B))
        self.assertFalse(np.allclose(half.sample(3.9)[0], self.B))
        np.testing.assert_allclose(half.sample(4.0)[0], self.B)
        with self.assertRaises(ValueError):
            self.linear(0.0)
        with self.assertRaises(ValueError):
            self.linear(1.5)

    def test_hermite_with_velocities(self):
        zero = np.zeros(6)
        s = ur5e.TrajectorySampler(self.START, [(self.A, zero, 2.0)])
        positions, velocities = s.sample(1.0)
        np.testing.assert_allclose(positions, 0.5 * self.A)  # symmetric cubic: half way at half time
        np.testing.assert_allclose(velocities, 1.5 * self.A / 2.0)  # peak of a rest-to-rest cubic
        np.testing.assert_allclose(s.sample(0.0)[1], zero)
        np.testing.assert_allclose(s.sample(1.999999)[1], zero, atol=1e-5)
        # a cubic starts slower than the linear ramp
        self.assertTrue(np.all(s.sample(0.2)[0] < 0.1 * self.A))

    def test_hermite_passes_through_velocity(self):
        v = np.full(6, 2.0)
        s = ur5e.TrajectorySampler(self.START, [(self.A, v, 1.0), (self.B, np.zeros(6), 2.0)])
        positions, velocities = s.sample(1.0)
        np.testing.assert_allclose(positions, self.A)
        np.testing.assert_allclose(velocities, v)
        np.testing.assert_allclose(s.sample(2.0)[0], self.B)

    def test_velocity_matches_position_derivative(self):
        s = ur5e.TrajectorySampler(self.START, [(self.A, np.full(6, 0.7), 1.0), (self.B, np.zeros(6), 2.5)], 0.8)
        for t in (0.2, 0.9, 1.6, 2.7):
            h = 1e-6
            numeric = (s.sample(t + h)[0] - s.sample(t - h)[0]) / (2 * h)
            np.testing.assert_allclose(s.sample(t)[1], numeric, rtol=1e-5, atol=1e-6)

    def test_start_velocity_used(self):
        v0 = np.full(6, 1.0)
        s = ur5e.TrajectorySampler(self.START, [(self.A, np.zeros(6), 1.0)], start_velocities=v0)
        np.testing.assert_allclose(s.sample(0.0)[1], v0)

    def test_first_point_at_zero(self):
        s = ur5e.TrajectorySampler(self.START, [(self.A, None, 0.0), (self.B, None, 1.0)])
        np.testing.assert_allclose(s.sample(0.0)[0], self.A)
        np.testing.assert_allclose(s.sample(0.5)[0], 0.5 * (self.A + self.B))


class VelocityLimitTest(unittest.TestCase):

    def test_stated_and_implied_velocities_against_the_limits(self):
        start = np.zeros(6)
        step = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.5])
        ok = ur5e.check_velocity_limits(start, [(step, None, 0.5 / math.pi * 1.0001)])
        self.assertEqual(ok, (ur5e.SUCCESSFUL, ''))
        code, text = ur5e.check_velocity_limits(start, [(step, None, 0.5 / math.pi * 0.999)])
        self.assertEqual(code, ur5e.INVALID_GOAL)
        self.assertIn('wrist_3_joint', text)
        # Implied between two later points, not from the start.
        code, text = ur5e.check_velocity_limits(start, [(step, None, 1.0), (2 * step, None, 1.1)])
        self.assertIn('to point 1', text)
        code, text = ur5e.check_velocity_limits(start, [(step, np.array([0, 0, 0, 0, -3.2, 0.0]), 1.0)])
        self.assertEqual(code, ur5e.INVALID_GOAL)
        self.assertIn('wrist_2_joint velocity -3.200', text)
        code, _ = ur5e.check_velocity_limits(start, [(step, np.array([0, 0, 0, 0, -3.2, 0.0]), 1.0)],
                                             limits=[4.0] * 6)
        self.assertEqual(code, ur5e.SUCCESSFUL)


if __name__ == '__main__':
    unittest.main()
