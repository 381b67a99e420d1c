#!/usr/bin/env python3
"""rostest client of the regrasp server against tactile_sim's fake UR5e / WSG50 and test/scripted_world.py.

Scenario (first plain argument): `stable` (test 1), `unstable` (test 2, with the stop latency measured from
the fake UR's /joint_states), `faults` (tests 3-5: preemption mid-lift, a failing gripper call, an aborted
arm goal, a tactile blackout).
"""
import math
import sys
import threading
import time
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from tactile_regrasp_msgs.msg import RegraspAction, RegraspGoal, RotationState
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from wsg_50_common.msg import Status

from regrasp_actions import geometry
from regrasp_actions.ur5e_kinematics import JOINT_NAMES, Ur5eKinematics
from tactile_regrasp_common.testing import wait_for

GRASP_Z = 0.3379        # m, the object's centre = the TCP at the grasp (grasp_height 0)
CENTRE = (0.4919, 0.1333, GRASP_Z)
TCP = 0.15
THRESHOLD = math.radians(5.0)
STOP_TIME = 0.1   # s, the server's stop_time: UR5eArm.stop brakes to rest within it
FRAME = 1.0 / 25.0
Z_TOLERANCE = 0.002     # m
KIN = Ur5eKinematics()


class Monitor(object):
    """Tool height from /joint_states, gripper state from its status, and the rotation_state stream."""

    def __init__(self):
        self.lock = threading.Lock()
        self.joints = {}
        self.z = []             # (stamp, tcp z)
        self.status = None
        self.holding = False
        self.releases = []      # tcp z whenever the gripper stops holding
        self.grasps = []        # tcp z whenever it starts holding
        self.states = []        # (stamp, state, unstable, angle)
        rospy.Subscriber('/joint_states', JointState, self._on_joints, queue_size=200)
        rospy.Subscriber('/wsg_50_driver/status', Status, self._on_status, queue_size=50)
        rospy.Subscriber('/rotation_state', RotationState, self._on_state, queue_size=50)

    def _on_joints(self, msg):
        with self.lock:
            for name, position in zip(msg.name, msg.position):
                if name in JOINT_NAMES:
                    self.joints[name] = position
            if len(self.joints) == 6 and any(n in JOINT_NAMES for n in msg.name):
                tool = KIN.forward([self.joints[n] for n in JOINT_NAMES])
                self.z.append((msg.header.stamp.to_sec(), float(geometry.tcp_position(tool, TCP)[2])))

    def _on_status(self, msg):
        with self.lock:
            self.status = msg
            holding = msg.force > 0
            z = self.z[-1][1] if self.z else float('nan')
            if holding and not self.holding:
                self.grasps.append(z)
            if self.holding and not holding:
                self.releases.append(z)
            self.holding = holding

    def _on_state(self, msg):
        with self.lock:
            self.states.append((msg.header.stamp.to_sec(), msg.state, msg.unstable, msg.angle))

    def tcp_z(self):
        with self.lock:
            return self.z[-1][1]

    def wait_for(self, condition, timeout):
        return bool(wait_for(condition, timeout, lock=self.lock))

    def stop_latency(self):
        """(first unstable stamp, s until the tool stopped rising, m it rose meanwhile) from /joint_states stamps."""
        with self.lock:
            unstable = next(s for s in self.states if s[2])
            t_u = unstable[0]
            after = [(t, z) for t, z in self.z if t >= t_u - 1e-3]
            z_at = min(self.z, key=lambda tz: abs(tz[0] - t_u))[1]
        # The stop: the first sample after the unstable frame that is no higher than the one before it (an upper
        # bound: the joint states come at 125 Hz, so the arm stopped at most 8 ms earlier).
        for i in range(1, len(after)):
            if after[i][1] <= after[i - 1][1] + 1e-7:
                return t_u, after[i][0] - t_u, after[i - 1][1] - z_at
        raise AssertionError('the tool never stopped after the unstable frame')


class RegraspTestBase(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('regrasp_check', anonymous=True)
        cls.monitor = Monitor()
        cls.client = actionlib.SimpleActionClient('/regrasp', RegraspAction)
        if not cls.client.wait_for_server(rospy.Duration(30.0)):
            raise AssertionError('the regrasp action server did not start within 30 s')

    def setUp(self):
        self.feedback = []
        rospy.set_param('/scripted_world/cog_offset', 0.0)
        rospy.set_param('/scripted_world/blackout_lift', 0.0)

    def run_goal(self, goal, timeout=45.0, on_feedback=None):
        def feedback_cb(fb):
            self.feedback.append((time.time(), fb.phase, fb.attempt, fb.angle, fb.rotation_state))
            if on_feedback is not None:
                on_feedback(fb)
        self.client.send_goal(goal, feedback_cb=feedback_cb)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(timeout)), 'no result within %.0f s' % timeout)
        state, result = self.client.get_state(), self.client.get_result()
        rospy.loginfo('regrasp_check: %s: %s (attempts %d, offsets %s, angles %s)',
                      GoalStatus.to_string(state) if hasattr(GoalStatus, 'to_string') else state, result.message,
                      result.attempts, ['%+.4f' % o for o in result.attempt_offsets],
                      ['%+.2f deg' % math.degrees(a) for a in result.attempt_angles])
        return state, result

    def phases(self):
        out = []
        for _, phase, _, _, _ in self.feedback:
            if not out or out[-1] != phase:
                out.append(phase)
        return out

    def goal_in_base_link(self):
        goal = RegraspGoal()
        goal.object_pose = PoseStamped()
        goal.object_pose.header.frame_id = 'base_link'
        goal.object_pose.pose.position.x, goal.object_pose.pose.position.y, goal.object_pose.pose.position.z = CENTRE
        goal.object_pose.pose.orientation.w = 1.0
        goal.object_length = 0.25
        return goal

    def assert_safe(self, placed=True):
        """Gripper open, nothing held, and (placed) the object let go at the grasp height."""
        m = self.monitor
        self.assertTrue(m.wait_for(lambda: m.status is not None and m.status.force == 0 and m.status.width > 50.0, 3.0),
                        'the gripper is not open: %s' % m.status)
        if placed:
            self.assertTrue(m.releases, 'the gripper never let go of the object')
            self.assertAlmostEqual(m.releases[-1], GRASP_Z, delta=Z_TOLERANCE)
        self.assertLess(m.tcp_z(), GRASP_Z + 0.05 + Z_TOLERANCE)


class StableTest(RegraspTestBase):

    def test_stable_grasp_succeeds_in_one_attempt(self):
        goal = RegraspGoal()   # everything from the `object` message (published in `base`) and the parameters
        start = time.time()
        state, result = self.run_goal(goal)
        elapsed = time.time() - start
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        self.assertTrue(result.success)
        self.assertEqual(result.attempts, 1)
        self.assertAlmostEqual(result.attempt_offsets[0], 0.0, places=6)
        self.assertLess(abs(result.attempt_angles[0]), THRESHOLD)
        self.assertEqual(result.grasp_pose.header.frame_id, 'base_link')
        self.assertAlmostEqual(result.grasp_pose.pose.position.x, CENTRE[0], delta=1e-3)
        self.assertAlmostEqual(result.grasp_pose.pose.position.z, GRASP_Z + TCP, delta=1e-3)
        self.assertEqual(self.phases(), ['APPROACH', 'DESCEND', 'CLOSE', 'SETTLE', 'LIFT', 'HOLD', 'LIFT', 'HOLD'])
        # Still held, 8 cm up: the planner decides what comes next.
        m = self.monitor
        self.assertTrue(m.status.force > 0)
        self.assertAlmostEqual(m.tcp_z(), GRASP_Z + 0.08, delta=Z_TOLERANCE)
        self.assertAlmostEqual(m.grasps[0], GRASP_Z, delta=Z_TOLERANCE)
        # Feedback at every tactile frame while lifting and holding (3 s + 5 s of holds, 8 cm at 2 cm/s).
        watched = [f for f in self.feedback if f[1] in ('LIFT', 'HOLD')]
        self.assertGreater(len(watched), 0.8 * (8.0 + 4.0) / FRAME)
        self.assertGreater(elapsed, 8.0 + 4.0)
        rospy.loginfo('regrasp_check: stable goal took %.1f s, %d feedback messages while lifting/holding',
                      elapsed, len(watched))


class UnstableTest(RegraspTestBase):

    def test_unstable_grasp_is_stopped_within_a_frame_placed_back_and_regrasped(self):
        rospy.set_param('/scripted_world/cog_offset', 0.04)
        state, result = self.run_goal(self.goal_in_base_link())
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        self.assertEqual(result.attempts, 2)
        self.assertAlmostEqual(result.attempt_offsets[0], 0.0, places=6)
        # Towards the centre of gravity (+4 cm): the axis-signed angle is positive, the next offset too.
        self.assertGreater(result.attempt_angles[0], THRESHOLD)
        self.assertGreater(result.attempt_offsets[1], 0.01)
        self.assertLess(result.attempt_offsets[1], 0.08)
        self.assertLess(abs(result.attempt_angles[1]), THRESHOLD)
        self.assertAlmostEqual(result.grasp_offset, result.attempt_offsets[1])
        m = self.monitor
        t_u, latency, overshoot = m.stop_latency()
        rospy.loginfo('regrasp_check: stop latency %.1f ms after the unstable frame, overshoot %.2f mm',
                      1000 * latency, 1000 * overshoot)
        print('STOP LATENCY %.1f ms, overshoot %.2f mm' % (1000 * latency, 1000 * overshoot))
        # Detection within a frame (+ 60 ms of transport), then the brake: at rest STOP_TIME later, having gone on
        # by v STOP_TIME / 2 (the fake UR decelerates over 0.5 s on a cancel, as ur_robot_driver's controller).
        self.assertLess(latency, FRAME + 0.06 + STOP_TIME)
        self.assertLess(overshoot, 0.02 * (FRAME + 0.06 + STOP_TIME / 2))
        # Put back at the grasp height before letting go, then grasped again at the new offset.
        self.assertAlmostEqual(m.releases[0], GRASP_Z, delta=Z_TOLERANCE)
        self.assertEqual(len(m.grasps), 2)
        phases = self.phases()
        self.assertEqual(phases[:12], ['APPROACH', 'DESCEND', 'CLOSE', 'SETTLE', 'LIFT', 'PLACE', 'RELEASE', 'RETREAT',
                                       'APPROACH', 'DESCEND', 'CLOSE', 'SETTLE'])


class FaultTest(RegraspTestBase):

    def test_1_preempt_mid_lift_leaves_the_object_on_the_table(self):
        lifting = []

        def on_feedback(fb):
            if fb.phase == 'LIFT':
                lifting.append(fb)
                if len(lifting) == 15:
                    self.client.cancel_goal()
        state, result = self.run_goal(self.goal_in_base_link(), on_feedback=on_feedback)
        self.assertEqual(state, GoalStatus.PREEMPTED, result.message)
        self.assertFalse(result.success)
        self.assertIn('preempted', result.message)
        self.assertIn('lowered', result.message)
        self.assert_safe()
        self.assertAlmostEqual(self.monitor.tcp_z(), GRASP_Z, delta=Z_TOLERANCE)

    def test_2_failing_gripper_call_aborts(self):
        inject = rospy.ServiceProxy('/wsg_50_driver/inject_failure', Trigger)

        def on_feedback(fb):
            if fb.phase == 'DESCEND' and not getattr(on_feedback, 'done', False):
                on_feedback.done = True
                inject()
        state, result = self.run_goal(self.goal_in_base_link(), on_feedback=on_feedback)
        self.assertEqual(state, GoalStatus.ABORTED, result.message)
        self.assertIn('grasp', result.message)
        self.assertIn('error 18', result.message)
        self.assertIn('gripper open', result.message)
        self.assert_safe(placed=False)

    def test_3_aborted_arm_goal_aborts_and_lowers(self):
        inject = rospy.ServiceProxy('/fake_ur_driver/inject_abort', Trigger)

        def on_feedback(fb):
            if fb.phase == 'CLOSE' and not getattr(on_feedback, 'done', False):
                on_feedback.done = True
                inject()   # the next trajectory, the lift, aborts halfway
        state, result = self.run_goal(self.goal_in_base_link(), on_feedback=on_feedback)
        self.assertEqual(state, GoalStatus.ABORTED, result.message)
        self.assertIn('PATH_TOLERANCE_VIOLATED', result.message)
        self.assertIn('lowered', result.message)
        self.assert_safe()

    def test_4_blackout_aborts_and_lowers(self):
        rospy.set_param('/scripted_world/blackout_lift', 0.01)
        state, result = self.run_goal(self.goal_in_base_link())
        self.assertEqual(state, GoalStatus.ABORTED, result.message)
        self.assertIn('blackout', result.message)
        self.assertIn('lowered', result.message)
        self.assert_safe()

    def test_5_bad_goals_are_refused_before_any_motion(self):
        m = self.monitor
        with m.lock:
            z_before, samples_before = m.z[-1][1], len(m.z)
        cases = [('object_length', -0.1, 'object_length is -0.1'), ('object_length', float('nan'), 'nan'),
                 ('object_length', 1e6, 'object_length is 1000000.0'), ('object_length', 0.005, 'in [0.02, 1] m'),
                 ('rotation_threshold', -0.1, 'rotation_threshold is -0.1'),
                 ('rotation_threshold', float('nan'), 'rotation_threshold is nan'), ('max_attempts', 1000, '1000')]
        for field, value, says in cases:
            goal = self.goal_in_base_link()
            setattr(goal, field, value)
            start = time.time()
            state, result = self.run_goal(goal, timeout=10.0)
            self.assertEqual(state, GoalStatus.ABORTED, result.message)
            self.assertIn(says, result.message)
            self.assertLess(time.time() - start, 2.0, 'a refused goal must not wait: %s' % result.message)
            self.assertNotIn('APPROACH', self.phases())
        goal = self.goal_in_base_link()
        goal.object_pose.pose.position.x = float('inf')
        state, result = self.run_goal(goal, timeout=10.0)
        self.assertEqual(state, GoalStatus.ABORTED, result.message)
        self.assertIn('not finite', result.message)
        with m.lock:
            moved = max(abs(z - z_before) for _, z in m.z[samples_before:])
        self.assertLess(moved, 1e-6, 'the arm moved for a refused goal')


SCENARIOS = {'stable': StableTest, 'unstable': UnstableTest, 'faults': FaultTest}

if __name__ == '__main__':
    names = [a for a in sys.argv[1:] if not a.startswith('-') and not a.startswith('__') and ':=' not in a]
    scenario = names[0] if names else 'stable'
    rostest.rosrun('regrasp_actions', 'regrasp_' + scenario, SCENARIOS[scenario])
