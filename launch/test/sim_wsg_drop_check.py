#!/usr/bin/env python3
"""The real wsg_50_driver loses its gripper while the object is up (sim_wsg_drop.test).

One empty Regrasp goal; once the first lift has the bar 10 mm up, the WSG50 emulator drops the driver's TCP connection
(`~reset` true: a reset, false: an orderly close). The goal must end ABORTED with "gripper driver lost" in its
message, and the world's bar (/tactile_sim/truth/object_pose, its lowest corner) must end within 5 mm of the
table: the server lowers what is up and never leaves it in the air.
"""
import threading
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from tactile_regrasp_common import transforms
from tactile_regrasp_msgs.msg import RegraspAction, RegraspGoal
from std_srvs.srv import SetBool

ON_TABLE = 0.005  # m between the bar's lowest point and the table that still counts as on the table
LIFTED = 0.010    # m: the bar is up


class WsgDropCheck(unittest.TestCase):

    def setUp(self):
        rospy.init_node('sim_wsg_drop_check')
        obj = rospy.get_param('/tactile_sim/object')
        self.half = np.array([obj['length'], obj['width'], obj['height']]) / 2.0
        self.lock = threading.Lock()
        self.rest = None
        self.z = None
        self.peak = 0.0
        rospy.Subscriber('/tactile_sim/truth/object_pose', PoseStamped, self._on_pose, queue_size=20)

    def _on_pose(self, msg):
        q = msg.pose.orientation
        r = transforms.quaternion_to_matrix((q.x, q.y, q.z, q.w))
        z = msg.pose.position.z - float(np.abs(r[2, :]).dot(self.half))
        with self.lock:
            if self.rest is None:
                self.rest = z
            self.z = z - self.rest
            self.peak = max(self.peak, self.z)

    def height(self):
        with self.lock:
            return self.z

    def test_dropped_connection_aborts_and_lowers(self):
        client = actionlib.SimpleActionClient('/regrasp', RegraspAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(90.0)), 'no /regrasp action server within 90 s')
        drop = rospy.ServiceProxy('/wsg50_emulator/drop_connection', SetBool)
        drop.wait_for_service(10.0)
        reset = bool(rospy.get_param('~reset', True))
        dropped = threading.Event()

        def on_feedback(fb):
            # Feedback comes with every tactile frame of a lift: drop once the bar is clear of the table.
            if fb.phase == 'LIFT' and not dropped.is_set() and (self.height() or 0.0) > LIFTED:
                dropped.set()
                threading.Thread(target=lambda: drop(reset)).start()

        deadline = time.time() + 30.0
        while self.height() is None and time.time() < deadline:
            time.sleep(0.1)
        client.send_goal(RegraspGoal(), feedback_cb=on_feedback)
        self.assertTrue(client.wait_for_result(rospy.Duration(120.0)), 'no result within 120 s')
        result = client.get_result()
        rospy.loginfo('sim_wsg_drop_check: %s: %s', GoalStatus.to_string(client.get_state())
                      if hasattr(GoalStatus, 'to_string') else client.get_state(), result.message)
        self.assertTrue(dropped.is_set(), 'the goal never lifted: %s' % result.message)
        self.assertEqual(client.get_state(), GoalStatus.ABORTED, result.message)
        self.assertIn('gripper driver lost', result.message)
        time.sleep(1.0)
        up = self.height()
        rospy.loginfo('sim_wsg_drop_check: the bar was up to %.1f mm, ends %.1f mm above its rest',
                      1e3 * self.peak, 1e3 * up)
        self.assertGreater(self.peak, LIFTED, 'the bar was never lifted before the drop')
        self.assertLessEqual(up, ON_TABLE, 'the bar was left %.1f mm in the air' % (1e3 * up))


if __name__ == '__main__':
    rostest.rosrun('tactile_regrasp', 'sim_wsg_drop_check', WsgDropCheck)
