#!/usr/bin/env python3
"""End-to-end rostest in the simulated lab (sim.launch): the object is measured by object_size, one empty Regrasp
goal succeeds within the attempt budget, and the final grasp lies within `~tolerance` of the centre of gravity that
only the simulated world knows (/tactile_sim/object).

Private parameters: `tolerance` (m, 0.03), `max_attempts` (int, 6), `length_tolerance` (m, 0.005), `timeout` (s).
"""
import math
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from tactile_regrasp_msgs.msg import ObjectDimensions, RegraspAction, RegraspGoal


class SimRegraspCheck(unittest.TestCase):

    def test_regrasp_finds_the_centre_of_gravity(self):
        rospy.init_node('sim_regrasp_check')
        truth = rospy.get_param('/tactile_sim/object')
        client = actionlib.SimpleActionClient('/regrasp', RegraspAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(90.0)), 'no /regrasp action server within 90 s')
        obj = rospy.wait_for_message('/object', ObjectDimensions, timeout=30.0)
        self.assertEqual(obj.header.frame_id, 'base_link')
        self.assertAlmostEqual(obj.length, truth['length'], delta=rospy.get_param('~length_tolerance', 0.005))
        self.assertAlmostEqual(obj.pose.position.x, truth['x'], delta=0.005)
        self.assertAlmostEqual(obj.pose.position.y, truth['y'], delta=0.005)

        client.send_goal(RegraspGoal())
        self.assertTrue(client.wait_for_result(rospy.Duration(rospy.get_param('~timeout', 200.0))),
                        'no result in time')
        result = client.get_result()
        rospy.loginfo('sim_regrasp_check: %s; offsets %s mm, angles %s deg', result.message,
                      ['%+.1f' % (1e3 * s) for s in result.attempt_offsets],
                      ['%+.2f' % math.degrees(a) for a in result.attempt_angles])
        self.assertEqual(client.get_state(), GoalStatus.SUCCEEDED, result.message)
        self.assertTrue(result.success)
        self.assertLessEqual(result.attempts, int(rospy.get_param('~max_attempts', 6)))
        self.assertEqual(len(result.attempt_offsets), result.attempts)

        q = obj.pose.orientation
        axis = np.array([1 - 2 * (q.y * q.y + q.z * q.z), 2 * (q.x * q.y + q.z * q.w)])
        grasp = np.array([obj.pose.position.x, obj.pose.position.y]) + result.grasp_offset * axis
        world_axis = np.array([math.cos(truth.get('yaw', 0.0)), math.sin(truth.get('yaw', 0.0))])
        cog = np.array([truth['x'], truth['y']]) + truth['cog_offset'] * world_axis
        off = float(np.dot(grasp - cog, world_axis))
        rospy.loginfo('sim_regrasp_check: final grasp %+.1f mm from the hidden centre of gravity', 1e3 * off)
        self.assertLessEqual(abs(off), rospy.get_param('~tolerance', 0.03))


if __name__ == '__main__':
    rostest.rosrun('tactile_regrasp', 'sim_regrasp_check', SimRegraspCheck)
