#!/usr/bin/env python3
"""rostest of the fake UR5e driver (test/fake_ur.test): action, joint states, tf and the sim knobs."""
import functools
import threading
import unittest

import actionlib
import numpy as np
import rospy
import rostest
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal, FollowJointTrajectoryResult
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectoryPoint

from tactile_regrasp_common import testing, transforms
from tactile_sim import ur5e

ACTION = '/scaled_pos_joint_traj_controller/follow_joint_trajectory'
DRIVER = '/fake_ur_driver'
NAMES = list(ur5e.JOINT_NAMES)


# In ROS time, every 10 ms.
wait_for = functools.partial(testing.wait_for, step=0.01, clock=rospy.get_time, sleep=rospy.sleep)


def make_goal(points, names=None):
    """Goal from (positions in controller order unless names are given, time_from_start) pairs."""
    goal = FollowJointTrajectoryGoal()
    goal.trajectory.joint_names = list(names or NAMES)
    for positions, tfs in points:
        goal.trajectory.points.append(JointTrajectoryPoint(positions=list(positions),
                                                           time_from_start=rospy.Duration.from_sec(tfs)))
    return goal


class JointStateMonitor(object):
    """Latest /joint_states message plus an optional recording of every message."""

    def __init__(self):
        self.lock = threading.Lock()
        self.latest = None
        self.count = 0
        self.recording = None
        rospy.Subscriber('/joint_states', JointState, self._on_state, queue_size=50)

    def _on_state(self, msg):
        with self.lock:
            self.latest = msg
            self.count += 1
            if self.recording is not None:
                self.recording.append(msg)

    def positions(self, msg=None):
        """Controller-order positions of msg (default: the latest message)."""
        with self.lock:
            msg = msg or self.latest
        by_name = dict(zip(msg.name, msg.position))
        return np.array([by_name[name] for name in NAMES])

    def start_recording(self):
        with self.lock:
            self.recording = []

    def stop_recording(self):
        with self.lock:
            recorded, self.recording = self.recording, None
        return recorded

    def record_count(self):
        with self.lock:
            return len(self.recording or ())

    def wait_at_rest(self, timeout=5.0):
        """Wait until the latest message has zero velocities; returns it (or None)."""
        def rest():
            with self.lock:
                msg = self.latest
            return msg if msg is not None and not np.any(np.abs(msg.velocity) > 0.0) else None
        return wait_for(rest, timeout)


class FakeURTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.joints = JointStateMonitor()
        cls.client = actionlib.SimpleActionClient(ACTION, FollowJointTrajectoryAction)
        if not cls.client.wait_for_server(rospy.Duration(30.0)):
            raise RuntimeError('action server %s did not come up' % ACTION)
        rospy.wait_for_service(DRIVER + '/set_program_running', 10.0)
        rospy.wait_for_service(DRIVER + '/inject_abort', 10.0)
        cls.set_running = rospy.ServiceProxy(DRIVER + '/set_program_running', SetBool)
        cls.inject_abort = rospy.ServiceProxy(DRIVER + '/inject_abort', Trigger)
        cls.running = []
        rospy.Subscriber('/ur_hardware_interface/robot_program_running', Bool,
                         lambda msg: cls.running.append(msg.data))
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        if not wait_for(lambda: cls.joints.latest is not None, 10.0):
            raise RuntimeError('no /joint_states')

    def setUp(self):
        self.assertTrue(self.joints.wait_at_rest(), 'the arm is not at rest before the test')

    def run_goal(self, goal, timeout=10.0):
        self.client.send_goal(goal)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(timeout)), 'no result in %.1f s' % timeout)
        return self.client.get_state(), self.client.get_result()

    def assert_stopped(self, window=40):
        """The next `window` joint state messages (about 0.3 s at 125 Hz) all have the same positions."""
        self.joints.start_recording()
        complete = wait_for(lambda: self.joints.record_count() >= window, 5.0)
        recorded = self.joints.stop_recording()
        self.assertTrue(complete, 'only %d joint states in 5 s' % len(recorded))
        positions = np.array([self.joints.positions(msg) for msg in recorded])
        spread = np.max(np.ptp(positions, axis=0))
        self.assertLess(spread, 1e-9, 'the arm still moves after it should have stopped (%.3g rad)' % spread)
        self.assertTrue(all(not np.any(msg.velocity) for msg in recorded))
        return positions[-1]

    def start_moving(self, target, duration, client=None):
        """Send a one-point goal to target and wait until the arm has visibly left its position."""
        client = client or self.client
        start = self.joints.positions()
        client.send_goal(make_goal([(target, duration)]))
        self.assertTrue(wait_for(lambda: np.max(np.abs(self.joints.positions() - start)) > 0.01, 3.0),
                        'the arm did not start moving')
        return start

    def test_joint_states_order(self):
        msg = self.joints.latest
        self.assertEqual(list(msg.name), sorted(NAMES))
        self.assertEqual(list(msg.name)[:3], ['elbow_joint', 'shoulder_lift_joint', 'shoulder_pan_joint'])
        self.assertEqual(len(msg.position), 6)
        self.assertEqual(len(msg.velocity), 6)
        self.assertEqual(list(msg.effort), [0.0] * 6)

    def test_two_point_trajectory_timing(self):
        start = self.joints.positions()
        mid = start + np.array([0.1, -0.1, 0.1, 0.05, -0.05, 0.2])
        final = start + np.array([0.2, -0.15, 0.25, 0.1, -0.1, 0.3])
        # joint_names in alphabetical order: the server must map by name
        order = [NAMES.index(name) for name in sorted(NAMES)]
        goal = make_goal([(mid[order], 1.0), (final[order], 2.0)], names=sorted(NAMES))
        feedback = []
        self.joints.start_recording()
        sent = rospy.Time.now()
        self.client.send_goal(goal, feedback_cb=feedback.append)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(10.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.SUCCEEDED)
        self.assertEqual(self.client.get_result().error_code, FollowJointTrajectoryResult.SUCCESSFUL)

        def reached_times():
            with self.joints.lock:
                recorded = list(self.joints.recording)
            return [msg.header.stamp for msg in recorded
                    if np.max(np.abs(self.joints.positions(msg) - final)) < 1e-3]
        # the result and /joint_states are separate topics: the final state may arrive just after the result
        reached = wait_for(reached_times, 2.0)
        recorded = self.joints.stop_recording()
        self.assertTrue(reached, 'the final positions were never reached')
        delay = (reached[0] - sent).to_sec()
        self.assertGreaterEqual(delay, 2.0 - 0.05, 'reached the end too early (%.3f s)' % delay)
        self.assertLessEqual(delay, 2.0 + 0.5, 'reached the end too late (%.3f s)' % delay)
        # passes the middle point around t = 1 s
        near_mid = [msg for msg in recorded if np.max(np.abs(self.joints.positions(msg) - mid)) < 0.01]
        self.assertTrue(near_mid, 'the trajectory did not pass through its first point')
        self.assertTrue(feedback, 'no feedback')
        self.assertEqual(list(feedback[-1].joint_names), NAMES)
        self.assertEqual(len(feedback[-1].actual.positions), 6)
        np.testing.assert_allclose(self.joints.positions(), final, atol=1e-3)

    def test_tf_matches_forward_kinematics(self):
        kinematics = ur5e.UR5eKinematics()
        start = self.joints.positions()
        self.run_goal(make_goal([(start + np.array([0.3, 0.2, -0.2, 0.1, 0.4, -0.5]), 0.5)]))
        for _ in range(3):  # at rest and (matched by stamp) while moving
            msg = self.joints.latest
            q = self.joints.positions(msg)
            tool = self.tf_buffer.lookup_transform('base_link', 'tool0', msg.header.stamp, rospy.Duration(2.0))
            expected = kinematics.forward_base_link(q)
            t = tool.transform.translation
            np.testing.assert_allclose([t.x, t.y, t.z], expected[:3, 3], atol=1e-4)
            r = tool.transform.rotation
            q_expected = transforms.matrix_to_quaternion(expected)
            self.assertGreater(abs(np.dot([r.x, r.y, r.z, r.w], q_expected)), 1.0 - 1e-8)
            controller = self.tf_buffer.lookup_transform('base', 'tool0_controller', msg.header.stamp,
                                                         rospy.Duration(2.0))
            c = controller.transform.translation
            np.testing.assert_allclose([c.x, c.y, c.z], kinematics.forward(q)[:3, 3], atol=1e-4)
            base = self.tf_buffer.lookup_transform('base_link', 'base', rospy.Time(0), rospy.Duration(2.0))
            b = base.transform.rotation
            np.testing.assert_allclose(np.abs([b.x, b.y, b.z, b.w]), [0.0, 0.0, 1.0, 0.0], atol=1e-9)
            self.client.send_goal(make_goal([(q - 0.2, 1.0)]))
            wait_for(lambda: self.joints.latest.velocity and np.any(self.joints.latest.velocity), 2.0)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(5.0)))

    def test_invalid_joint_name(self):
        names = NAMES[:5] + ['wrist_4_joint']
        state, result = self.run_goal(make_goal([(self.joints.positions(), 1.0)], names=names))
        self.assertNotEqual(state, GoalStatus.SUCCEEDED)
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_JOINTS)
        self.assertIn('wrist_4_joint', result.error_string)
        state, result = self.run_goal(make_goal([(self.joints.positions(), 1.0)], names=NAMES[:5] + [NAMES[0]]))
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_JOINTS)

    def test_non_increasing_times(self):
        q = self.joints.positions()
        state, result = self.run_goal(make_goal([(q + 0.1, 1.0), (q + 0.2, 1.0)]))
        self.assertNotEqual(state, GoalStatus.SUCCEEDED)
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_GOAL)
        self.assertIn('increasing', result.error_string)
        state, result = self.run_goal(make_goal([(q[:5], 1.0)]))
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_GOAL)
        np.testing.assert_allclose(self.joints.positions(), q, atol=1e-9)  # nothing moved

    def test_goal_over_the_velocity_limit_is_rejected(self):
        q = self.joints.positions()
        # Positions and times imply 5 rad/s on wrist 3 (limit pi): rejected, nothing moves.
        step = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.5])
        state, result = self.run_goal(make_goal([(q + step, 0.1)]))
        self.assertEqual(state, GoalStatus.REJECTED)
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.INVALID_GOAL)
        self.assertIn('wrist_3_joint', result.error_string)
        self.assertIn('limit 3.142 rad/s', result.error_string)
        # A slow move whose stated velocities are over the limit: rejected too.
        goal = make_goal([(q + step, 2.0)])
        goal.trajectory.points[0].velocities = [0.0, 0.0, 4.0, 0.0, 0.0, 0.0]
        state, result = self.run_goal(goal)
        self.assertEqual(state, GoalStatus.REJECTED)
        self.assertIn('elbow_joint velocity 4.000 rad/s', result.error_string)
        np.testing.assert_allclose(self.joints.positions(), q, atol=1e-9)  # nothing moved
        # Just under the limit (0.5 rad in 0.16 s = 3.125 rad/s): accepted and executed.
        state, result = self.run_goal(make_goal([(q + step, 0.16)]))
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        # (/joint_states is a separate topic: the final state may arrive just after the result.)
        self.assertTrue(wait_for(lambda: np.max(np.abs(self.joints.positions() - (q + step))) < 1e-6, 2.0),
                        'the accepted goal did not reach its point')
        self.assertTrue(self.joints.wait_at_rest())
        state, result = self.run_goal(make_goal([(q, 0.5)]))
        self.assertEqual(state, GoalStatus.SUCCEEDED)

    def test_cancel_decelerates_over_stop_duration_then_holds(self):
        """As joint_trajectory_controller's hold: PREEMPTED at once, at rest after stop_duration (0.5 s), having
        gone on by v T / 2 with a speed that only falls."""
        target = self.joints.positions() + 0.5
        self.start_moving(target, 5.0)
        rospy.sleep(1.0)   # past the start of the spline: moving at a steady speed
        with self.joints.lock:
            before = self.joints.latest
        self.joints.start_recording()
        cancelled = rospy.get_time()
        self.client.cancel_goal()
        self.assertTrue(wait_for(lambda: self.client.get_state() == GoalStatus.PREEMPTED, 3.0),
                        'state %d, not PREEMPTED' % self.client.get_state())
        self.assertLess(rospy.get_time() - cancelled, 0.3, 'the cancel was confirmed only after the stop')
        self.assertTrue(self.joints.wait_at_rest(3.0), 'never came to rest')
        recorded = self.joints.stop_recording()
        moving = [msg for msg in recorded if np.any(msg.velocity)]
        self.assertTrue(moving, 'stopped at once: no deceleration')
        took = moving[-1].header.stamp.to_sec() - cancelled
        self.assertGreater(took, 0.35, 'at rest %.2f s after the cancel, not after stop_duration 0.5 s' % took)
        self.assertLess(took, 0.75, 'still moving %.2f s after the cancel (stop_duration 0.5 s)' % took)
        speeds = [float(np.max(np.abs(msg.velocity))) for msg in moving]
        self.assertTrue(all(b <= a + 1e-9 for a, b in zip(speeds, speeds[1:])), 'sped up while stopping')
        by_name = dict(zip(before.name, before.velocity))
        v = np.array([by_name[name] for name in NAMES])
        travelled = self.joints.positions(recorded[-1]) - self.joints.positions(before)
        # v T / 2 after the cancel, plus the steady motion between the last state before it and the cancel.
        expected = v * (0.5 / 2 + (cancelled - before.header.stamp.to_sec()))
        np.testing.assert_allclose(travelled, expected, atol=float(np.max(np.abs(v))) * 0.06 + 1e-4)
        stopped = self.assert_stopped()
        self.assertGreater(np.max(np.abs(stopped - target)), 0.1, 'the arm went on to the target')

    def test_new_goal_preempts_active(self):
        other = actionlib.SimpleActionClient(ACTION, FollowJointTrajectoryAction)
        self.assertTrue(other.wait_for_server(rospy.Duration(10.0)))
        start = self.start_moving(self.joints.positions() + 0.5, 5.0, client=other)
        self.assertEqual(other.get_state(), GoalStatus.ACTIVE)
        state, result = self.run_goal(make_goal([(start - 0.1, 1.0)]))
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.SUCCESSFUL)
        self.assertTrue(wait_for(lambda: other.get_state() == GoalStatus.PREEMPTED, 3.0),
                        'the older goal ended %d, not PREEMPTED' % other.get_state())
        np.testing.assert_allclose(self.joints.positions(), start - 0.1, atol=1e-3)

    def test_program_not_running_refuses_goals(self):
        self.assertTrue(wait_for(lambda: self.running and self.running[-1] is True, 5.0))
        try:
            self.assertTrue(self.set_running(False).success)
            self.assertTrue(wait_for(lambda: self.running[-1] is False, 5.0), 'robot_program_running not false')
            q = self.joints.positions()
            state, result = self.run_goal(make_goal([(q + 0.1, 0.5)]))
            self.assertNotEqual(state, GoalStatus.SUCCEEDED)
            self.assertIn('External Control', result.error_string)
            np.testing.assert_allclose(self.joints.positions(), q, atol=1e-9)
        finally:
            self.set_running(True)
        self.assertTrue(wait_for(lambda: self.running[-1] is True, 5.0))
        state, _ = self.run_goal(make_goal([(self.joints.positions() + 0.05, 0.3)]))
        self.assertEqual(state, GoalStatus.SUCCEEDED)

    def test_inject_abort(self):
        self.assertTrue(self.inject_abort().success)
        start = self.joints.positions()
        target = start + 0.4
        state, result = self.run_goal(make_goal([(target, 2.0)]))
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertEqual(result.error_code, FollowJointTrajectoryResult.PATH_TOLERANCE_VIOLATED)
        stopped = self.assert_stopped()
        np.testing.assert_allclose(stopped, start + 0.2, atol=0.02)  # halfway of a linear move
        # only the next goal was affected
        state, result = self.run_goal(make_goal([(start, 0.5)]))
        self.assertEqual(state, GoalStatus.SUCCEEDED)


if __name__ == '__main__':
    rospy.init_node('fake_ur_check')
    rostest.rosrun('tactile_sim', 'fake_ur', FakeURTest)
