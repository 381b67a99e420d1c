#!/usr/bin/env python3
"""rostest: the real wsg_50_driver over tactile_sim's WSG50 emulator (test/wsg_driver.test).

What it pins down is how the real driver behaves (tactile_sim/README.md, "WSG50 emulator"): motion services block
for the motion, error 0 / 255 only, a width out of range fails the call, no status in polling mode (GCC >= 5),
an RST ends the driver.
"""
import math
import time
import unittest

import rosgraph
import rospy
import rostest
from std_msgs.msg import Float32
from std_srvs.srv import Empty, SetBool
from wsg_50_common.msg import Status
from wsg_50_common.srv import Conf, Incr, Move

NS = '/wsg_50_driver'
EMU = '/wsg50_emulator'


class WsgDriverTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('wsg_driver_check')
        cls.fingers = None
        cls.status_count = 0
        rospy.Subscriber(EMU + '/fingers', Status, cls._on_fingers, queue_size=10)
        rospy.Subscriber(NS + '/status', Status, cls._on_status, queue_size=10)
        cls.object_pub = rospy.Publisher('/tactile_sim/object_between_fingers', Float32, queue_size=1, latch=True)
        for name in ('move', 'grasp', 'release', 'homing', 'stop', 'ack', 'set_force', 'set_acceleration',
                     'move_incrementally'):
            rospy.wait_for_service(NS + '/' + name, timeout=30.0)
        types = {'move': Move, 'grasp': Move, 'release': Move, 'homing': Empty, 'stop': Empty, 'ack': Empty,
                 'set_force': Conf, 'set_acceleration': Conf, 'move_incrementally': Incr}
        cls.srv = {name: rospy.ServiceProxy(NS + '/' + name, t) for name, t in types.items()}
        cls.fail_next = rospy.ServiceProxy(EMU + '/fail_next', Conf)
        cls.drop = rospy.ServiceProxy(EMU + '/drop_connection', SetBool)

    @classmethod
    def _on_fingers(cls, msg):
        cls.fingers = msg

    @classmethod
    def _on_status(cls, msg):
        cls.status_count += 1

    def set_object(self, width):
        self.object_pub.publish(Float32(float('nan') if width is None else width))
        time.sleep(0.3)

    def timed(self, name, *args):
        start = time.monotonic()
        response = self.srv[name](*args)
        return response, time.monotonic() - start

    def finger_width(self):
        time.sleep(0.1)
        return self.fingers.width

    def test_1_services(self):
        self.set_object(None)
        # The driver homed at start (main.cpp: homing, tare): the fingers are fully open.
        self.assertAlmostEqual(self.finger_width(), 110.0, places=2)
        # A move blocks for the whole motion: 60 mm at 100 mm/s, 5000 mm/s^2 = 0.62 s.
        response, took = self.timed('move', 50.0, 100.0)
        self.assertEqual(response.error, 0)
        self.assertGreater(took, 0.6)
        self.assertLess(took, 1.2)
        self.assertAlmostEqual(self.finger_width(), 50.0, places=2)
        # Out-of-range width: the call fails (the driver returns false), nothing moves.
        self.assertRaises(rospy.ServiceException, self.srv['move'], 120.0, 100.0)
        # An empty grasp: the emulator answers E_CMD_FAILED (no part found), the driver turns it into 255.
        response, took = self.timed('grasp', 0.0, 100.0)
        self.assertEqual(response.error, 255)
        self.assertGreater(took, 0.5)
        self.assertAlmostEqual(self.finger_width(), 0.0, places=2)
        self.assertEqual(self.fingers.status, 'No part found')
        # set_force / set_acceleration answer nothing (empty responses' error stays 0).
        self.assertEqual(self.srv['set_force'](25.0).error, 0)
        self.assertEqual(self.srv['set_acceleration'](2000.0).error, 0)
        time.sleep(0.1)
        self.assertAlmostEqual(self.fingers.acc, 2000.0)
        # A grasp on a 30 mm part holds it with the force limit.
        self.srv['move'](80.0, 200.0)
        self.set_object(30.0)
        response, _ = self.timed('grasp', 0.0, 100.0)
        self.assertEqual(response.error, 0)
        time.sleep(0.1)
        self.assertEqual(self.fingers.status, 'Holding')
        self.assertAlmostEqual(self.fingers.force, 25.0)
        self.assertAlmostEqual(self.fingers.width, 30.0, places=2)
        self.assertEqual(self.srv['release'](70.0, 100.0).error, 0)
        self.assertAlmostEqual(self.finger_width(), 70.0, places=2)
        self.assertEqual(self.fingers.force, 0.0)
        # A move closing onto the part: E_AXIS_BLOCKED, 255 from the driver.
        self.assertEqual(self.srv['move'](10.0, 100.0).error, 255)
        self.assertAlmostEqual(self.finger_width(), 30.0, places=2)
        self.set_object(None)
        # move_incrementally 'close' does nothing after a grasp (the driver's objectGraspped), 'open' releases to 110.
        self.srv['move_incrementally']('close', 10.0)
        self.assertAlmostEqual(self.finger_width(), 30.0, places=2)
        self.srv['move_incrementally']('open', 10.0)
        self.assertAlmostEqual(self.finger_width(), 110.0, places=2)
        self.srv['move_incrementally']('close', 10.0)
        self.assertAlmostEqual(self.finger_width(), 100.0, places=2)
        # stop and homing.
        self.srv['stop']()
        _, took = self.timed('homing')
        self.assertAlmostEqual(self.finger_width(), 110.0, places=2)
        self.assertGreater(took, 0.1)

    def test_2_status_topic(self):
        # nalt's getStateValues returns a local array's address; GCC >= 5 makes that NULL, so the polling
        # timer returns before publishing: no status, no joint states, ever.
        count = self.status_count
        time.sleep(2.0)
        self.assertEqual(self.status_count - count, 0, 'wsg_50_driver published status: the driver was fixed?')

    def test_3_injected_error_then_ack(self):
        self.set_object(None)
        self.assertEqual(self.srv['move'](110.0, 200.0).error, 0)
        self.assertEqual(self.fail_next(18).error, 0)
        self.assertEqual(self.srv['move'](60.0, 100.0).error, 255)  # refused at once, nothing moves
        self.assertAlmostEqual(self.finger_width(), 110.0, places=2)
        self.srv['ack']()
        self.assertEqual(self.srv['move'](60.0, 100.0).error, 0)
        self.assertAlmostEqual(self.finger_width(), 60.0, places=2)
        # Fast stop: every motion refused until ack.
        rospy.ServiceProxy(EMU + '/fail_next_fast_stop', Conf)(3)
        self.assertEqual(self.srv['move'](70.0, 100.0).error, 255)
        self.assertEqual(self.srv['move'](70.0, 100.0).error, 255)
        self.srv['ack']()
        self.assertEqual(self.srv['move'](70.0, 100.0).error, 0)

    def test_3b_late_answer(self):
        # The driver waits for a late reply (up to its 60 s socket timeout, then it exits): the call blocks.
        late = rospy.ServiceProxy(EMU + '/answer_late', Conf)
        self.assertEqual(late(1.0).error, 0)
        _, took = self.timed('set_force', 30.0)
        self.assertGreater(took, 0.95)
        self.assertLess(took, 1.5)
        self.assertEqual(self.srv['move'](110.0, 200.0).error, 0)
        self.assertEqual(late(0.5).error, 0)
        _, took = self.timed('move', 50.0, 100.0)     # 0.62 s of motion, then the result 0.5 s late
        self.assertGreater(took, 1.05)
        self.assertLess(took, 1.6)
        self.assertEqual(late(-1.0).error, 1)         # refused

    def test_4_dropped_connection(self):
        # An RST (cut cable, gripper reboot): the driver's next recv fails and it exits (quit()); its services go.
        self.assertTrue(self.drop(True).success)
        deadline = time.monotonic() + 5.0
        error = None
        while time.monotonic() < deadline and error is None:
            time.sleep(0.2)
            try:
                self.srv['set_force'](20.0)
            except rospy.ServiceException as err:
                error = err
        self.assertIsNotNone(error, 'wsg_50_driver still answers after its connection was reset')
        # The driver died without unregistering: the master still lists its services.
        services = [name for name, _ in rosgraph.Master('/wsg_driver_check').getSystemState()[2]]
        self.assertIn(NS + '/move', services)
        self.assertTrue(math.isfinite(self.fingers.width))


if __name__ == '__main__':
    rostest.rosrun('tactile_sim', 'wsg_driver', WsgDriverTest)
