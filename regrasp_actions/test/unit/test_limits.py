"""The arm's limits (trajectory.limit_timing): lines near a singularity, long fast lines, each limit at its
edge, the joint-space fallback, and the arm adapter refusing before it sends anything."""
import math
import unittest
from unittest import mock

import numpy as np
import rospy

from regrasp_actions import trajectory as tr
from regrasp_actions.episode import ArmError
from regrasp_actions.ur5e_kinematics import JOINT_NAMES, Ur5eKinematics

KIN = Ur5eKinematics()
HOME = np.array([0.0, -1.571, 1.571, -1.571, -1.571, 0.0])


def near_singular_line(wrist_2=0.08, dy=0.1):
    """Joint path of a straight line along y from a pose with wrist 2 near 0 (wrist singularity)."""
    q0 = HOME.copy()
    q0[4] = wrist_2
    goal = KIN.forward(q0)
    goal[:3, 3] += [0.0, dy, 0.0]
    return KIN.cartesian_line(q0, goal, step=0.002, max_joint_step=0.1)


def tcp(path, offset=0.15):
    out = []
    for q in path:
        t = KIN.forward(q)
        out.append([t[:3, 3], t[:3, 3] + offset * t[:3, 2]])
    return np.array(out)


def one_joint_path(joint=5, span=1.0, n=50):
    path = np.zeros((n + 1, 6))
    path[:, joint] = np.linspace(0.0, span, n + 1)
    return path


class Checks(unittest.TestCase):

    def assert_valid(self, path, timing, limits, points=None):
        t, v = timing.times, timing.velocities
        self.assertEqual(t[0], 0.0)
        self.assertTrue(np.all(np.diff(t) > 0), 'times not strictly increasing')
        np.testing.assert_allclose(v[0], 0.0)
        np.testing.assert_allclose(v[-1], 0.0)
        np.testing.assert_allclose(v, tr.velocities_from_times(path, t), rtol=1e-12, atol=1e-12)
        self.assertEqual(tr.violations(path, t, v, limits, points), [])


class SplinePeaksTest(unittest.TestCase):

    def test_peaks_match_a_dense_sampling_of_the_cubic(self):
        rng = np.random.RandomState(3)
        q = np.cumsum(rng.uniform(-0.05, 0.05, (12, 6)), axis=0)
        t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.02, 0.1, 11))])
        v = rng.uniform(-1.0, 1.0, (12, 6))
        peak_v, peak_a = tr.spline_peaks(q, t, v)
        for k in range(11):
            h = t[k + 1] - t[k]
            s = np.linspace(0.0, 1.0, 2001)[:, None]
            v0, v1 = v[k], v[k + 1]
            pos = ((2 * s ** 3 - 3 * s ** 2 + 1) * q[k] + (s ** 3 - 2 * s ** 2 + s) * h * v0
                   + (-2 * s ** 3 + 3 * s ** 2) * q[k + 1] + (s ** 3 - s ** 2) * h * v1)
            vel = np.gradient(pos, s[:, 0] * h, axis=0, edge_order=2)
            acc = np.gradient(vel, s[:, 0] * h, axis=0, edge_order=2)
            np.testing.assert_allclose(peak_v[k], np.max(np.abs(vel), axis=0), rtol=2e-3, atol=1e-6)
            np.testing.assert_allclose(peak_a[k], np.max(np.abs(acc), axis=0), rtol=2e-2, atol=1e-3)


class SingularityTest(Checks):

    def test_line_near_the_wrist_singularity_is_slowed_within_every_limit(self):
        path = near_singular_line()
        times, _ = tr.line_timing(path, 0.1, 0.1, 0.25)
        limits = tr.JointLimits()
        points = tcp(path)
        self.assertTrue(tr.violations(path, times, tr.velocities_from_times(path, times), limits, points))
        timing = tr.limit_timing(path, times, limits, points)
        self.assertTrue(timing.scaled)
        self.assertIn('wrist_1_joint', timing.reason)
        self.assert_valid(path, timing, limits, points)
        self.assertGreater(timing.duration, times[-1])
        self.assertLessEqual(timing.peak_after[1], math.pi)
        # Never faster than the nominal timing anywhere.
        self.assertTrue(np.all(np.diff(timing.times) >= np.diff(times) * (1 - 1e-9)))

    def test_a_singular_line_that_would_take_too_long_is_refused_naming_the_joint(self):
        path = near_singular_line(wrist_2=0.08)
        times, _ = tr.line_timing(path, 0.1, 0.1, 0.25)
        with self.assertRaises(tr.LimitError) as raised:
            tr.limit_timing(path, times, tr.JointLimits(max_duration=2.0), tcp(path))
        self.assertIn('wrist_1_joint', str(raised.exception))
        self.assertIn('longest allowed 2.0 s', str(raised.exception))
        # The same line with a generous duration goes.
        tr.limit_timing(path, times, tr.JointLimits(max_duration=30.0), tcp(path))

    def test_only_the_offending_part_is_slowed(self):
        # Slow everywhere but a burst of one joint in the middle: the cruise far from it keeps its times.
        path = one_joint_path(joint=0, span=0.2, n=200)
        path[90:111, 3] = np.concatenate([np.linspace(0, 1.0, 11), np.linspace(1.0, 0, 11)[1:]])
        times, _ = tr.line_timing(path, 0.4, 0.1, 0.25)
        timing = tr.limit_timing(path, times, tr.JointLimits())
        self.assertTrue(timing.scaled)
        self.assertIn('wrist_1_joint', timing.reason)
        self.assert_valid(path, timing, tr.JointLimits())
        h0, h1 = np.diff(times), np.diff(timing.times)
        np.testing.assert_allclose(h1[30:50], h0[30:50], rtol=1e-6)
        np.testing.assert_allclose(h1[150:170], h0[150:170], rtol=1e-6)
        self.assertGreater(np.sum(h1[90:110]), 2.0 * np.sum(h0[90:110]))


class LongFastLineTest(Checks):

    def test_long_fast_line_within_the_tcp_limit(self):
        goal = KIN.forward(HOME)
        goal[:3, 3] += [0.0, 0.5, -0.2]
        path = KIN.cartesian_line(HOME, goal, step=0.002, max_joint_step=0.1)
        length = math.sqrt(0.5 ** 2 + 0.2 ** 2)
        times, _ = tr.line_timing(path, length, 0.5, 0.5)
        points = tcp(path)
        limits = tr.JointLimits(tcp_speed=0.3)
        nominal = tr.violations(path, times, tr.velocities_from_times(path, times), limits, points)
        self.assertEqual([text for _, text in nominal if 'TCP speed' in text],
                         ['TCP speed 0.500 m/s at 1.023 s (limit 0.300 m/s)'])
        timing = tr.limit_timing(path, times, limits, points)
        self.assertTrue(timing.scaled)
        self.assert_valid(path, timing, limits, points)
        self.assertGreater(np.max(tr.tcp_speeds(points, timing.times)), 0.25)   # not slowed far below it
        # At the UR5e's own limits (1 m/s TCP) only the ends (the trapezoid's splines peak there) are slowed:
        # the middle keeps its times (within the 1 % of the discrete re-timing of the ramps).
        same = tr.limit_timing(path, times, tr.JointLimits(), points)
        self.assert_valid(path, same, tr.JointLimits(), points)
        np.testing.assert_allclose(np.diff(same.times)[30:200], np.diff(times)[30:200], rtol=1e-2)


class EdgeTest(Checks):
    """Each limit at its edge: 0.1 % under passes unchanged, 0.1 % over is slowed (or refused)."""

    def setUp(self):
        self.path = one_joint_path(joint=4, span=0.8, n=80)
        self.times, self.v = tr.line_timing(self.path, 0.8, 0.5, 1.0)
        self.peak_v, self.peak_a = [np.max(p[:, 4]) for p in tr.spline_peaks(self.path, self.times, self.v)]

    def edge(self, make, scaled_reason):
        under = tr.limit_timing(self.path, self.times, make(1.001))
        self.assertFalse(under.scaled)
        np.testing.assert_array_equal(under.times, self.times)
        limits = make(0.999)
        over = tr.limit_timing(self.path, self.times, limits)
        self.assertTrue(over.scaled)
        self.assertIn(scaled_reason, over.reason)
        self.assert_valid(self.path, over, limits)
        return over

    def test_velocity_edge(self):
        # (The trapezoid's spline accelerations peak at 4 rad/s^2 near its ends: above the UR5e's pi.)
        self.edge(lambda f: tr.JointLimits(velocity=[3.0] * 4 + [self.peak_v * f, 3.0], acceleration=[10.0] * 6),
                  'wrist_2_joint speed')

    def test_acceleration_edge(self):
        over = self.edge(lambda f: tr.JointLimits(acceleration=[3.0] * 4 + [self.peak_a * f, 3.0]),
                         'wrist_2_joint acceleration')
        self.assertLess(over.duration, self.times[-1] * 1.2)

    def test_tcp_speed_edge(self):
        points = np.zeros((81, 3))
        points[:, 0] = np.linspace(0.0, 0.4, 81)
        chord = np.max(tr.tcp_speeds(points, self.times))
        fast = [10.0] * 6
        under = tr.limit_timing(self.path, self.times, tr.JointLimits(tcp_speed=chord * 1.001, acceleration=fast),
                                points)
        self.assertFalse(under.scaled)
        limits = tr.JointLimits(tcp_speed=chord * 0.999, acceleration=fast)
        over = tr.limit_timing(self.path, self.times, limits, points)
        self.assertTrue(over.scaled)
        self.assert_valid(self.path, over, limits, points)

    def test_position_edge(self):
        high = [2 * math.pi] * 6
        high[4] = 0.8 + 1e-6
        tr.limit_timing(self.path, self.times, tr.JointLimits(positions=list(zip([-2 * math.pi] * 6, high))))
        high[4] = 0.8 - 1e-6
        with self.assertRaises(tr.LimitError) as raised:
            tr.limit_timing(self.path, self.times, tr.JointLimits(positions=list(zip([-2 * math.pi] * 6, high))))
        self.assertIn('wrist_2_joint would reach 0.800 rad', str(raised.exception))

    def test_duration_edge(self):
        slow = tr.limit_timing(self.path, self.times, tr.JointLimits(velocity=[0.2] * 6))
        tr.limit_timing(self.path, self.times, tr.JointLimits(velocity=[0.2] * 6, max_duration=slow.duration + 1e-3))
        with self.assertRaises(tr.LimitError) as raised:
            tr.limit_timing(self.path, self.times,
                            tr.JointLimits(velocity=[0.2] * 6, max_duration=slow.duration - 1e-3))
        self.assertIn('wrist_2_joint speed', str(raised.exception))

    def test_bad_limits_name_the_value(self):
        with self.assertRaises(ValueError) as raised:
            tr.JointLimits(velocity=[1, 1, -1, 1, 1, 1])
        self.assertIn('elbow_joint', str(raised.exception))
        with self.assertRaises(ValueError):
            tr.JointLimits(tcp_speed=float('nan'))
        with self.assertRaises(ValueError):
            tr.JointLimits(acceleration=[1] * 5)


class JointFallbackTest(Checks):

    def test_fast_joint_move_is_slowed(self):
        goal = HOME + np.array([1.5, 0.3, -0.4, 0.2, 0.5, -2.0])
        path, times, _ = tr.joint_timing(HOME, goal, 3.0, 12.0)
        limits = tr.JointLimits()
        points = tcp(path)
        timing = tr.limit_timing(path, times, limits, points)
        self.assertTrue(timing.scaled)
        self.assertIn('wrist_3_joint', timing.reason)
        self.assert_valid(np.array(path), timing, limits, points)

    def test_one_segment_move_is_stretched(self):
        path = [np.zeros(6), np.full(6, 0.5)]
        timing = tr.limit_timing(path, [0.0, 0.05], tr.JointLimits())
        self.assertTrue(timing.scaled)
        self.assert_valid(np.array(path), timing, tr.JointLimits())

    def test_move_outside_the_position_limits_is_refused(self):
        goal = HOME + np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])
        path, times, _ = tr.joint_timing(HOME, goal, 0.5, 1.0)
        with self.assertRaises(tr.LimitError) as raised:
            tr.limit_timing(path, times, tr.JointLimits(), tcp(path))
        self.assertIn('elbow_joint', str(raised.exception))
        self.assertIn('position limits [-3.142, 3.142]', str(raised.exception))


class ArmAdapterTest(unittest.TestCase):
    """UR5eArm.move_line: limits applied before _send; refused goals send nothing."""

    def setUp(self):
        rospy.rostime.set_rostime_initialized(True)
        from regrasp_actions.arm import UR5eArm
        arm = UR5eArm.__new__(UR5eArm)
        arm.kin, arm.acceleration, arm.line_step, arm.max_joint_step = KIN, 0.25, 0.002, 0.1
        arm.joint_speed, arm.max_samples, arm.tcp_offset = 0.5, 2000, 0.15
        arm.program_running, arm.program_topic, arm.last_timing = True, '/program', None
        arm.limits = tr.JointLimits()
        self.sent = []
        arm._send = lambda path, times, velocities: self.sent.append((np.array(path), times, velocities))
        self.arm = arm

    def start_near_singularity(self, wrist_2):
        q0 = HOME.copy()
        q0[4] = wrist_2
        self.arm.current_joints = lambda: q0.copy()
        goal = KIN.forward(q0)
        goal[:3, 3] += [0.0, 0.1, 0.0]
        return goal

    def test_slowed_line_is_sent_within_the_limits(self):
        goal = self.start_near_singularity(0.08)
        self.arm.move_line(goal, 0.1)
        self.assertEqual(len(self.sent), 1)
        path, times, velocities = self.sent[0]
        self.assertTrue(self.arm.last_timing.scaled)
        self.assertEqual(tr.violations(path, times, velocities, self.arm.limits,
                                       np.array([self.arm.tcp_points(q) for q in path])), [])

    def test_refused_before_sending_naming_the_joint(self):
        goal = self.start_near_singularity(0.08)
        self.arm.limits = tr.JointLimits(max_duration=2.0)
        with self.assertRaises(ArmError) as raised:
            self.arm.move_line(goal, 0.1)
        self.assertEqual(self.sent, [])
        self.assertIn('wrist_1_joint', str(raised.exception))
        self.assertIn('before sending it', str(raised.exception))

    def test_joint_fallback_outside_position_limits_is_refused(self):
        q0 = HOME.copy()
        self.arm.current_joints = lambda: q0.copy()
        self.arm.limits = tr.JointLimits(positions=[(-6.3, 6.3)] * 4 + [(-1.6, -1.5), (-6.3, 6.3)])
        goal = KIN.forward(HOME + np.array([0.0, 0.0, 0.0, 0.0, 0.5, 0.0]))
        with self.assertRaises(ArmError) as raised:
            self.arm.move_line(goal, 0.1)
        self.assertEqual(self.sent, [])
        self.assertIn('wrist_2_joint', str(raised.exception))


class ServerParameterTest(unittest.TestCase):

    def read(self, params):
        from regrasp_actions import server
        with mock.patch.object(rospy, 'get_param', lambda name, default=None: params.get(name, default)):
            return server.read_limits()

    def test_defaults_are_the_ur5e_values(self):
        limits = self.read({})
        np.testing.assert_allclose(limits.velocity, [math.pi] * 6)
        np.testing.assert_allclose(limits.acceleration, [math.pi] * 6)
        self.assertEqual(limits.tcp_speed, 1.0)
        self.assertEqual(limits.names, JOINT_NAMES)

    def test_bad_values_name_the_parameter_and_joint(self):
        from regrasp_actions.server import ParamError
        with self.assertRaises(ParamError) as raised:
            self.read({'~joint_velocity_limits': [1.0, 1.0, 4.0, 1.0, 1.0, 1.0]})
        self.assertIn('joint_velocity_limits', str(raised.exception))
        self.assertIn('elbow_joint', str(raised.exception))
        with self.assertRaises(ParamError) as raised:
            self.read({'~joint_acceleration_limits': [1.0] * 5})
        self.assertIn('joint_acceleration_limits', str(raised.exception))
        with self.assertRaises(ParamError) as raised:
            self.read({'~tcp_speed_limit': 0.0})
        self.assertIn('tcp_speed_limit', str(raised.exception))
        with self.assertRaises(ParamError):
            self.read({'~max_motion_duration': -1})


if __name__ == '__main__':
    unittest.main()
