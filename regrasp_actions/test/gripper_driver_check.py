#!/usr/bin/env python3
"""rostest: regrasp_actions' Wsg50Gripper through the real wsg_50_driver on tactile_sim's WSG50 emulator
(test/gripper_driver.test), as sim.launch wsg:=driver runs it (use_status=False: the driver publishes no status)."""
import threading
import time
import unittest

import rospy
import rostest
from std_msgs.msg import Float32
from std_srvs.srv import SetBool
from wsg_50_common.msg import Status
from wsg_50_common.srv import Conf

from regrasp_actions.episode import GripperError
from regrasp_actions.gripper import Wsg50Gripper

EMU = '/wsg50_emulator'


class GripperDriverTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('gripper_driver_check')
        cls.fingers = None
        rospy.Subscriber(EMU + '/fingers', Status, cls._on_fingers, queue_size=10)
        cls.object_pub = rospy.Publisher('/tactile_sim/object_between_fingers', Float32, queue_size=1, latch=True)
        rospy.wait_for_service('/wsg_50_driver/stop', timeout=30.0)
        cls.gripper = Wsg50Gripper('/wsg_50_driver', speed=100.0, grasp_speed=50.0, use_status=False)

    @classmethod
    def _on_fingers(cls, msg):
        cls.fingers = msg

    def set_object(self, width):
        self.object_pub.publish(Float32(float('nan') if width is None else width))
        time.sleep(0.3)

    def width(self):
        time.sleep(0.1)
        return self.fingers.width

    def test_1_motions(self):
        g = self.gripper
        self.assertEqual(g.missing(), [])
        self.assertEqual(g.health(), '')
        self.set_object(None)
        g.open(80.0)
        self.assertAlmostEqual(self.width(), 80.0, places=2)
        holding, text = g.grasp(20.0)      # nothing between the fingers: the driver answers 255, not an error
        self.assertFalse(holding)
        self.assertIn('255', text)
        self.assertFalse(g.is_holding())
        g.open(80.0)
        self.set_object(30.0)
        holding, text = g.grasp(20.0)
        self.assertTrue(holding, text)
        self.assertTrue(g.is_holding())
        time.sleep(0.1)
        self.assertAlmostEqual(self.fingers.force, 20.0)
        g.release(70.0)
        self.assertFalse(g.is_holding())
        self.assertAlmostEqual(self.width(), 70.0, places=2)
        self.set_object(None)
        g.stop()
        with self.assertRaises(GripperError):
            g.open(120.0)                  # the driver refuses the width: the call fails
        self.assertEqual(g.health(), '')

    def test_2_error_then_ack(self):
        g = self.gripper
        rospy.ServiceProxy(EMU + '/fail_next_fast_stop', Conf)(18)
        with self.assertRaises(GripperError) as caught:
            g.open(90.0)
        self.assertIn('255', str(caught.exception))
        with self.assertRaises(GripperError):
            g.open(90.0)                   # fast stop: refused until acknowledged
        g.ack()
        g.open(90.0)
        self.assertAlmostEqual(self.width(), 90.0, places=2)

    def test_3_dropped_connection(self):
        g = self.gripper
        reset = rospy.get_param('~drop', 'rst') == 'rst'
        self.assertTrue(rospy.ServiceProxy(EMU + '/drop_connection', SetBool)(reset).success)
        time.sleep(1.0)
        if reset:
            # The driver's 50 Hz poll meets the reset and the driver exits: health() sees it without a call
            # (its service stops answering), and the next call cannot connect.
            self.assertIn('does not answer', g.health())
            with self.assertRaises(GripperError) as caught:
                g.open(100.0)
            self.assertIn('wsg_50_driver', str(caught.exception))
            self.assertIn('/wsg_50_driver/move', g.health())
            return
        # An orderly close: the driver spins in its read loop for ever; a call never returns. health() says so
        # once the call outlives its motion (110 mm at 100 mm/s) plus call_margin, and the next call is refused.
        caller = threading.Thread(target=lambda: self.assertRaises(GripperError, g.open, 100.0), daemon=True)
        caller.start()
        time.sleep(0.5)
        self.assertEqual(g.health(), '')
        time.sleep(110.0 / 100.0 + g.call_margin)
        self.assertIn('has not returned', g.health())
        with self.assertRaises(GripperError) as caught:
            g.release(100.0)
        self.assertIn('still busy', str(caught.exception))


if __name__ == '__main__':
    rostest.rosrun('regrasp_actions', 'gripper_driver', GripperDriverTest)
