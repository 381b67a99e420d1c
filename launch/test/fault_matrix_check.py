#!/usr/bin/env python3
"""Fault matrix in the simulated lab (sim.launch): one faulted goal per phase of an attempt, then a fresh goal.

The fault (private parameter `fault`):
- `cancel`: the client cancels the goal;
- `gripper`: the WSG driver's process is killed (SIGKILL, as a crash);
- `arm`: the UR driver's process is killed;
- `tactile`: the GelSight stream stops (sim_world's `~blackout`).
It is injected when the goal first enters each of the nine phases (the object is unbalanced, so the first attempt
turns and PLACE, RELEASE and RETREAT happen; HOLD comes in the second attempt). For each goal it asserts:
- the terminal state (PREEMPTED for a cancel, else ABORTED) and a message naming the cause;
- the time from the fault to the server's "making the robot safe" log on /rosout: at most `notice_limit` (the
  target is 1 s; the .test allows 1.5 s for a loaded machine);
- the world's truth (/tactile_sim/truth/object_pose and the gripper's status): the object is never let go with its
  lowest point more than 5 mm above the table (a bar turned in the fingers rests on its low end while its centre
  is still up); it stays up only when the arm was lost while it was up, and then the gripper still holds it; the gripper
  ends open unless its own driver was lost (then it is never commanded and holds the object on the table);
then it brings the driver back the way a lab would (the WSG driver restarted: it homes and opens; the UR driver
restarted where the arm stopped, the object lowered and released by hand if it was left up) and, after the nine,
runs a fresh goal that must succeed.
"""
import json
import math
import os
import signal
import subprocess
import threading
import time
import unittest
import xmlrpc.client

import actionlib
import numpy as np
import rosgraph
import rosnode
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Log
from tactile_regrasp_msgs.msg import RegraspAction, RegraspGoal, RotationState
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from wsg_50_common.msg import Status
from wsg_50_common.srv import Move

from regrasp_actions import geometry, trajectory
from regrasp_actions.ur5e_kinematics import JOINT_NAMES, Ur5eKinematics
from tactile_regrasp_common import transforms
from tactile_regrasp_common.testing import wait_for

PHASES = ('APPROACH', 'DESCEND', 'CLOSE', 'SETTLE', 'LIFT', 'HOLD', 'PLACE', 'RELEASE', 'RETREAT')
CAUSE = {'cancel': 'preempted', 'gripper': 'gripper driver lost', 'arm': 'arm driver lost',
         'tactile': 'tactile stream lost'}
TCP = 0.15         # m, tool0 to the point between the fingertips (sim.launch)
ON_TABLE = 0.005   # m between the object's lowest point and the table that still counts as on the table
KIN = Ur5eKinematics()


class World(object):
    """The truth the stack never reads, and what the test needs to know of the drivers."""

    def __init__(self):
        self.lock = threading.Lock()
        obj = rospy.get_param('/tactile_sim/object')
        self.half = np.array([obj['length'], obj['width'], obj['height']]) / 2.0   # the bar's half extents
        self.table_z = None
        self.z = None             # the object's lowest point (m, base_link)
        self.status = None
        self.status_time = None
        self.holding = False
        self.releases = []        # (time, object z above rest) whenever the gripper stops holding
        self.safe_logs = []       # (stamp, text) of the server's "making the robot safe"
        self.joints = {}
        self.peak = 0.0           # largest |object angle| (rad) in the world's truth since reset_peak()
        self.frame_time = None    # last rotation_state
        rospy.Subscriber('/tactile_sim/truth/object_pose', PoseStamped, self._on_pose, queue_size=20)
        rospy.Subscriber('/tactile_sim/truth/gelsight', String, self._on_truth, queue_size=50)
        rospy.Subscriber('/gelsight/rotation_state', RotationState, self._on_state, queue_size=50)
        rospy.Subscriber('/wsg_50_driver/status', Status, self._on_status, queue_size=50)
        rospy.Subscriber('/rosout', Log, self._on_log, queue_size=200)
        rospy.Subscriber('/joint_states', JointState, self._on_joints, queue_size=50)

    def _on_pose(self, msg):
        with self.lock:
            # The lowest corner of the bar: its centre minus the half extents along the rotated axes. A bar
            # turned in the fingers touches the table with its low end while its centre is still up.
            q = msg.pose.orientation
            r = transforms.quaternion_to_matrix((q.x, q.y, q.z, q.w))
            self.z = msg.pose.position.z - float(np.abs(r[2, :]).dot(self.half))
            if self.table_z is None:   # the first pose: lying flat on the table
                self.table_z = self.z

    def _on_status(self, msg):
        with self.lock:
            self.status, self.status_time = msg, time.time()
            holding = msg.force > 0
            if self.holding and not holding and self.z is not None:
                self.releases.append((time.time(), self.z - self.table_z))
            self.holding = holding

    def _on_truth(self, msg):
        angle = abs(float(json.loads(msg.data).get('object_angle', 0.0)))
        with self.lock:
            self.peak = max(self.peak, angle)

    def _on_state(self, _msg):
        with self.lock:
            self.frame_time = time.time()

    def reset_peak(self):
        with self.lock:
            self.peak = 0.0

    def _on_log(self, msg):
        if msg.name.endswith('regrasp_server') and 'making the robot safe' in msg.msg:
            with self.lock:
                self.safe_logs.append((msg.header.stamp.to_sec(), msg.msg))

    def _on_joints(self, msg):
        with self.lock:
            for name, position in zip(msg.name, msg.position):
                if name in JOINT_NAMES:
                    self.joints[name] = position

    def height(self):
        with self.lock:
            return self.z - self.table_z

    def q(self):
        with self.lock:
            return [self.joints[n] for n in JOINT_NAMES]

    def wait_for(self, condition, timeout, what):
        wait_for(condition, timeout, what, step=0.05, lock=self.lock)


def node_pid(name):
    api = rosnode.get_api_uri(rosgraph.Master('/fault_matrix_check'), name, skip_cache=True)
    code, text, pid = xmlrpc.client.ServerProxy(api).getPid('/fault_matrix_check')
    if code != 1:
        raise AssertionError('getPid of %s failed: %s' % (name, text))
    return pid


class FaultMatrix(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('fault_matrix_check')
        cls.fault = rospy.get_param('~fault')
        cls.notice_limit = rospy.get_param('~notice_limit', 1.5)
        cls.world = World()
        cls.client = actionlib.SimpleActionClient('/regrasp', RegraspAction)
        if not cls.client.wait_for_server(rospy.Duration(90.0)):
            raise AssertionError('no /regrasp action server within 90 s')
        cls.children = []
        cls.blackout = rospy.ServiceProxy('/sim_world/blackout', SetBool)

    @classmethod
    def tearDownClass(cls):
        for child in cls.children:
            if child.poll() is None:
                child.send_signal(signal.SIGINT)
                try:
                    child.wait(10)
                except subprocess.TimeoutExpired:
                    child.kill()

    # ---- faults and recovery --------------------------------------------------------------------------------

    def inject(self):
        if self.fault == 'cancel':
            self.client.cancel_goal()
        elif self.fault == 'gripper':
            os.kill(node_pid('/wsg_50_driver'), signal.SIGKILL)
        elif self.fault == 'arm':
            os.kill(node_pid('/fake_ur_driver'), signal.SIGKILL)
        else:
            self.blackout(True)

    def start(self, args):
        self.children.append(subprocess.Popen(['rosrun', 'tactile_sim'] + args))

    def recover(self):
        w = self.world
        if self.fault == 'tactile':
            self.blackout(False)
            w.wait_for(lambda: w.frame_time is not None and time.time() - w.frame_time < 0.1, 10.0,
                       'rotation_state again after the blackout')
        elif self.fault == 'gripper':
            # A restarted wsg_50_driver homes: the fingers open on the table.
            self.start(['fake_wsg_driver', '__name:=wsg_50_driver', '_rate:=50',
                        '/joint_states:=/wsg_50_driver/joint_states'])
            w.wait_for(lambda: w.status_time is not None and time.time() - w.status_time < 0.1 and
                       w.status.force == 0, 30.0, 'the restarted WSG driver open')
        elif self.fault == 'arm':
            q = w.q()
            self.start(['fake_ur_driver', '__name:=fake_ur_driver', '_rate:=125',
                        '_initial_positions:=[%s]' % ', '.join('%.9f' % v for v in q)])
            arm = actionlib.SimpleActionClient('/scaled_pos_joint_traj_controller/follow_joint_trajectory',
                                               FollowJointTrajectoryAction)
            self.assertTrue(arm.wait_for_server(rospy.Duration(30.0)), 'the restarted UR driver did not come up')
            if w.holding:
                self.lower_by_hand(arm, w.q())
        if self.fault in ('gripper', 'arm'):
            # The server's own connections to a restarted driver come up a moment after the test's. (After a
            # cancel or a blackout the next goal starts at once: frames of the last contact are still in the
            # server's history then, which once made SETTLE end on a stale STABLE frame.)
            time.sleep(1.0)

    def lower_by_hand(self, arm, q):
        """What an operator does after an arm fault with the object up: lower the tool to the grasp height (the
        TCP at the bar's half height, as the server grasps) and open."""
        tool = KIN.forward(q)
        height = float(geometry.tcp_position(tool, TCP)[2]) - (self.world.table_z + self.world.half[2])
        self.assertGreater(height, 0.0, 'the tool is below the grasp height')
        goal_pose = tool.copy()
        goal_pose[2, 3] -= height
        path = KIN.cartesian_line(q, goal_pose, step=0.002)
        times, velocities = trajectory.line_timing(path, height, 0.02, 0.25)
        msg = JointTrajectory(joint_names=list(JOINT_NAMES))
        for p, t, v in zip(path[1:], times[1:], velocities[1:]):
            msg.points.append(JointTrajectoryPoint(positions=list(p), velocities=list(v),
                                                   time_from_start=rospy.Duration.from_sec(float(t))))
        arm.send_goal(FollowJointTrajectoryGoal(trajectory=msg))
        self.assertTrue(arm.wait_for_result(rospy.Duration(30.0)), 'lowering by hand did not finish')
        rospy.ServiceProxy('/wsg_50_driver/release', Move)(100.0, 100.0)
        self.world.wait_for(lambda: not self.world.holding, 10.0, 'the gripper open after lowering by hand')

    # ---- one goal -------------------------------------------------------------------------------------------

    def faulted_goal(self, phase):
        w = self.world
        fired = {}
        reached = threading.Event()

        def on_feedback(fb):
            if fb.phase == phase and not fired:
                fired['time'] = time.time()
                fired['attempt'] = fb.attempt
                reached.set()
                threading.Thread(target=self.inject).start()
        w.reset_peak()
        with w.lock:
            releases_before = len(w.releases)
            logs_before = len(w.safe_logs)
        self.client.send_goal(RegraspGoal(), feedback_cb=on_feedback)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(120.0)), 'no result within 120 s')
        state, result = self.client.get_state(), self.client.get_result()
        self.assertTrue(fired, 'phase %s never reached (the goal ended %s: %s); the object must be unbalanced so '
                        'that the first attempt turns' % (phase, GoalStatus.to_string(state), result.message))
        time.sleep(1.0)   # the world settles; a lost gripper's status has stopped for sure
        with w.lock:
            releases = w.releases[releases_before:]
            logs = w.safe_logs[logs_before:]
            status, status_age = w.status, time.time() - w.status_time
            peak = w.peak
        height = w.height()
        noticed = logs[0][0] - fired['time'] if logs else float('inf')
        rospy.loginfo('fault_matrix: %s in %s of attempt %d: %s after %.3f s: %s (object %.1f mm up)',
                      self.fault, phase, fired['attempt'], GoalStatus.to_string(state), noticed, result.message,
                      1000 * height)
        print('FAULT %-8s %-8s noticed after %5.3f s, object %5.1f mm up, world peak %.1f deg, measured %s deg: %s'
              % (self.fault, phase, noticed, 1000 * height, math.degrees(peak),
                 ['%+.1f' % math.degrees(a) for a in result.attempt_angles], result.message), flush=True)

        self.assertEqual(state, GoalStatus.PREEMPTED if self.fault == 'cancel' else GoalStatus.ABORTED,
                         result.message)
        self.assertFalse(result.success)
        self.assertIn(CAUSE[self.fault], result.message)
        self.assertTrue(logs, 'no "making the robot safe" log from the server')
        self.assertLessEqual(noticed, self.notice_limit, logs[0][1])
        for _, up in releases:
            self.assertLessEqual(up, ON_TABLE, 'the gripper let go of the object %.1f mm above the table' % (1e3 * up))
        kept_up = self.fault == 'arm' and 'keeps holding' in result.message
        if kept_up:
            # The tool stopped above the grasp height; a bar turned in the fingers may touch the table with its
            # low end meanwhile. Either way it must still be held.
            self.assertGreater(status.force, 0, 'the arm was lost with the object up: the gripper must hold it')
        else:
            self.assertLessEqual(height, ON_TABLE, 'the object was left %.1f mm up: %s'
                                 % (1e3 * height, result.message))
        if self.fault == 'gripper':
            self.assertGreater(status_age, 0.5, 'the killed gripper driver still publishes')
            self.assertIn('gripper not opened', result.message)
        elif not kept_up:
            self.assertEqual(status.force, 0, 'the gripper is not open: %s' % status)
            self.assertGreater(status.width, 50.0, 'the gripper is not open: %s' % status)
        self.recover()
        return noticed

    def test_every_phase_then_a_fresh_goal(self):
        noticed = []
        for phase in PHASES:
            noticed.append(self.faulted_goal(phase))
        print('FAULT %s: noticed after %.3f s at most, %.3f s on average over the nine phases'
              % (self.fault, max(noticed), sum(noticed) / len(noticed)), flush=True)
        self.client.send_goal(RegraspGoal())
        self.assertTrue(self.client.wait_for_result(rospy.Duration(180.0)), 'no result for the fresh goal')
        result = self.client.get_result()
        self.assertEqual(self.client.get_state(), GoalStatus.SUCCEEDED, result.message)
        self.assertGreater(self.world.height(), ON_TABLE)   # success: held up
        rospy.loginfo('fault_matrix: fresh goal after the %s faults: %s', self.fault, result.message)
        self.assertTrue(math.isfinite(result.grasp_offset))


if __name__ == '__main__':
    rostest.rosrun('tactile_regrasp', 'fault_matrix_check', FaultMatrix)
