#!/usr/bin/env python3
"""UR5eArm.stop on the fake UR5e whose cancel decelerates over 0.5 s (ur_robot_driver's stop_trajectory_duration):
the brake holds the arm within about stop_time of the call and a few tenths of a mm further along the lift, the
cancel only after 0.5 s and several mm; both end at rest and the next motion starts from there. Prints the
figures (time to rest, distance after the call)."""
import functools
import time
import unittest

import numpy as np
import rospy
import rostest

from regrasp_actions.arm import UR5eArm
from tactile_regrasp_common.testing import wait_for

LIFT_SPEED = 0.02   # m/s, the server's lift_speed


# Polled every 5 ms: the stop is timed to the sample.
wait_for = functools.partial(wait_for, step=0.005)


class ArmStopTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('arm_stop_check')
        cls.arm = UR5eArm()
        if not wait_for(lambda: not cls.arm.missing(), 20.0):
            raise AssertionError('the fake UR is not ready: %s' % cls.arm.missing())

    def lift_and_stop(self, stop_time):
        """Lift at LIFT_SPEED, stop after 1 s; (seconds to rest, m travelled after the call, final pose)."""
        arm = self.arm
        arm.stop_time = stop_time
        start = arm.current_pose()
        goal = start.copy()
        goal[2, 3] += 0.05
        motion = arm.move_line(goal, LIFT_SPEED)
        time.sleep(1.0)
        at_call = arm.last_pose()[2, 3]
        called = time.time()
        arm.stop()
        returned = time.time()
        self.assertEqual(motion.poll(), 'stopped')
        heights = []

        def at_rest():
            heights.append((time.time(), arm.last_pose()[2, 3]))
            recent = [z for t, z in heights if t > heights[-1][0] - 0.1]
            return len(heights) > 30 and heights[-1][0] - heights[0][0] > 0.1 and np.ptp(recent) < 1e-6
        self.assertTrue(wait_for(at_rest, 3.0), 'the arm did not come to rest')
        moving = [t for (t, z), (_, z_next) in zip(heights, heights[1:]) if abs(z_next - z) > 1e-7]
        rest = max([returned] + moving) - called
        travelled = heights[-1][1] - at_call
        final = arm.current_pose()
        self.assertLess(final[2, 3], goal[2, 3] - 0.02, 'went on to the goal')
        # The next motion starts from rest where it stopped.
        back = arm.move_line(start, 0.05)
        self.assertTrue(wait_for(lambda: back.poll() is not None, 10.0))
        self.assertEqual(back.poll(), '')
        print('arm_stop: stop_time %.2f (%s): at rest %.3f s after stop(), %.2f mm further up'
              % (stop_time, arm.last_stop[0], rest, 1000 * travelled))
        return rest, travelled, arm.last_stop

    def test_brake_stops_within_stop_time(self):
        rest, travelled, how = self.lift_and_stop(0.1)
        self.assertEqual(how[0], 'brake')
        self.assertLess(rest, 0.3)
        self.assertLess(travelled, 0.0015)
        self.assertGreater(travelled, -0.0005)

    def test_cancel_decelerates_over_the_controllers_stop_duration(self):
        rest, travelled, how = self.lift_and_stop(0.0)
        self.assertEqual(how[0], 'cancel')
        self.assertGreater(rest, 0.35)
        self.assertGreater(travelled, 0.003)


if __name__ == '__main__':
    rostest.rosrun('regrasp_actions', 'arm_stop', ArmStopTest)
