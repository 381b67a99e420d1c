#!/usr/bin/env python3
"""rostest client of the fake wsg_50_driver (test/fake_wsg.test): services, topics, blocking, stop, faults."""
import threading
import time
import unittest

import rospy
import rostest
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float32
from std_srvs.srv import Empty, Trigger
from wsg_50_common.msg import Status
from wsg_50_common.srv import Conf, Incr, Move
from tactile_regrasp_common.testing import wait_for

NS = '/wsg_50_driver/'
OBJECT_TOPIC = '/tactile_sim/object_between_fingers'
TOL = 0.5  # mm


class FakeWsgBase(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('fake_wsg_check')
        cls.lock = threading.Lock()
        cls.status = None
        cls.status_times = []
        cls.moving_history = []
        cls.joint_states = None
        rospy.Subscriber(NS + 'status', Status, cls._on_status)
        rospy.Subscriber(NS + 'moving', Bool, cls._on_moving)
        rospy.Subscriber('/joint_states', JointState, cls._on_joints)
        cls.object_pub = rospy.Publisher(OBJECT_TOPIC, Float32, queue_size=1, latch=True)
        for name in ('move', 'grasp', 'release', 'homing', 'stop', 'set_force', 'move_incrementally',
                     'inject_failure'):
            rospy.wait_for_service(NS + name, timeout=20.0)
        cls.move = rospy.ServiceProxy(NS + 'move', Move)
        cls.grasp = rospy.ServiceProxy(NS + 'grasp', Move)
        cls.release = rospy.ServiceProxy(NS + 'release', Move)
        cls.homing = rospy.ServiceProxy(NS + 'homing', Empty)
        cls.stop = rospy.ServiceProxy(NS + 'stop', Empty)
        cls.set_force = rospy.ServiceProxy(NS + 'set_force', Conf)
        cls.move_incrementally = rospy.ServiceProxy(NS + 'move_incrementally', Incr)
        cls.inject_failure = rospy.ServiceProxy(NS + 'inject_failure', Trigger)

    @classmethod
    def _on_status(cls, msg):
        with cls.lock:
            cls.status = msg
            cls.status_times.append(time.monotonic())

    @classmethod
    def _on_moving(cls, msg):
        with cls.lock:
            cls.moving_history.append(msg.data)

    @classmethod
    def _on_joints(cls, msg):
        with cls.lock:
            cls.joint_states = msg

    def wait_for(self, condition, timeout, what):
        """Poll `condition()` until true; fail naming `what` after `timeout` s."""
        return wait_for(condition, timeout, what, step=0.01, lock=self.lock)

    def wait_for_width(self, width, timeout=2.0):
        """The first status at `width` (within TOL) with the fingers at rest."""
        return self.wait_for(lambda: self.status is not None and abs(self.status.width - width) <= TOL and
                             self.status.speed == 0.0 and self.status, timeout, 'status width %.1f mm at rest' % width)

    def set_object(self, width):
        self.wait_for(lambda: self.object_pub.get_num_connections() > 0, 10.0,
                      'the driver to subscribe to ' + OBJECT_TOPIC)
        self.object_pub.publish(Float32(data=width))

    def setUp(self):
        # Every test starts open, with nothing between the fingers.
        self.set_object(float('nan'))
        self.move(110.0, 420.0)
        self.wait_for_width(110.0)


class FakeWsgTest(FakeWsgBase):

    def test_move_blocks_until_done(self):
        start = time.monotonic()
        resp = self.move(50.0, 100.0)
        elapsed = time.monotonic() - start
        self.assertEqual(resp.error, 0)
        # 60 mm at 100 mm/s: 0.6 s, plus 0.02 s of acceleration ramps.
        self.assertGreater(elapsed, 0.55)
        self.assertLess(elapsed, 0.9)
        status = self.wait_for_width(50.0)
        self.assertEqual(status.status, 'Idle')
        self.assertEqual(status.force, 0.0)

    def test_out_of_range_fails(self):
        with self.assertRaises(rospy.ServiceException):
            self.move(120.0, 100.0)
        with self.assertRaises(rospy.ServiceException):
            self.grasp(-1.0, 50.0)
        with self.assertRaises(rospy.ServiceException):
            self.move(50.0, 500.0)
        with self.assertRaises(rospy.ServiceException):
            self.set_force(200.0)
        with self.assertRaises(rospy.ServiceException):
            self.move_incrementally('sideways', 5.0)
        with self.assertRaises(rospy.ServiceException):
            self.move(float('nan'), 100.0)
        # Nothing moved, and the driver still answers.
        self.assertEqual(self.move(100.0, 200.0).error, 0)
        self.wait_for_width(100.0)

    def test_grasp_object_then_release(self):
        self.set_object(40.0)
        self.assertEqual(self.set_force(30.0).error, 0)
        resp = self.grasp(0.0, 50.0)
        self.assertEqual(resp.error, 0)
        status = self.wait_for(lambda: self.status is not None and self.status.status == 'Holding' and self.status,
                               2.0, 'status Holding')
        self.assertAlmostEqual(status.width, 40.0, delta=TOL)
        self.assertAlmostEqual(status.force, 30.0, places=3)
        self.assertAlmostEqual(status.force_finger0, 30.0, places=3)
        self.assertAlmostEqual(status.force_finger1, 30.0, places=3)
        self.assertEqual(self.release(80.0, 100.0).error, 0)
        status = self.wait_for_width(80.0)
        self.assertEqual(status.force, 0.0)
        self.assertEqual(status.status, 'Idle')
        self.assertEqual(self.set_force(40.0).error, 0)

    def test_grasp_nothing_reports_no_part(self):
        self.assertEqual(self.grasp(20.0, 200.0).error, 0)
        status = self.wait_for_width(20.0)
        self.assertEqual(status.status, 'No part found')
        self.assertEqual(status.force, 0.0)

    def test_moving_topic(self):
        with self.lock:
            del self.moving_history[:]
        mover = threading.Thread(target=self.move, args=(10.0, 100.0))
        mover.start()
        self.wait_for(lambda: True in self.moving_history, 2.0, '~moving true during a move')
        with self.lock:
            width = self.status.width
        self.assertGreater(width, 10.0 + TOL)
        mover.join(5.0)
        self.assertFalse(mover.is_alive())
        with self.lock:
            del self.moving_history[:]
        self.wait_for(lambda: len(self.moving_history) >= 3, 2.0, '~moving messages after the move')
        with self.lock:
            self.assertFalse(any(self.moving_history))
        self.wait_for_width(10.0)

    def test_joint_states(self):
        self.assertEqual(self.move(60.0, 200.0).error, 0)
        msg = self.wait_for(lambda: self.joint_states is not None and self.joint_states.velocity[1] == 0.0 and
                            abs(self.joint_states.position[1] - 0.030) < 0.0005 and self.joint_states,
                            2.0, 'joint states at rest at 60 mm')
        self.assertEqual(list(msg.name), ['wsg50_finger_left_joint', 'wsg50_finger_right_joint'])
        self.assertEqual(len(msg.position), 2)
        self.assertAlmostEqual(msg.position[0], -0.030, delta=0.0005)
        self.assertAlmostEqual(msg.position[1] - msg.position[0], 0.060, delta=0.0005)

    def test_inject_failure_fails_next_call_only(self):
        self.assertTrue(self.inject_failure().success)
        with self.assertRaises(rospy.ServiceException):
            self.move(60.0, 200.0)
        status = self.wait_for(lambda: self.status, 1.0, 'a status message')
        self.assertAlmostEqual(status.width, 110.0, delta=TOL)
        self.assertEqual(self.move(60.0, 200.0).error, 0)
        self.wait_for_width(60.0)

    def test_stop_interrupts_slow_move(self):
        result = {}

        def slow_move():
            start = time.monotonic()
            result['error'] = self.move(0.0, 10.0).error  # 11 s if nothing stops it
            result['elapsed'] = time.monotonic() - start

        mover = threading.Thread(target=slow_move)
        mover.start()
        self.wait_for(lambda: self.status.width < 108.0, 3.0, 'the slow move to get going')
        rospy.ServiceProxy(NS + 'stop', Empty)()
        mover.join(2.0)
        self.assertFalse(mover.is_alive(), 'stop did not end the blocked move call')
        self.assertEqual(result['error'], 19)  # E_CMD_ABORTED
        self.assertLess(result['elapsed'], 5.0)
        with self.lock:
            stamp = len(self.moving_history)
        self.wait_for(lambda: len(self.moving_history) >= stamp + 3, 2.0, 'status after the stop')
        with self.lock:
            width = self.status.width
            self.assertFalse(self.moving_history[-1])
        self.assertGreater(width, 60.0)
        self.assertLess(width, 108.0)
        with self.lock:
            stamp = len(self.moving_history)
        self.wait_for(lambda: len(self.moving_history) >= stamp + 5, 2.0, 'more status messages')
        with self.lock:
            self.assertAlmostEqual(self.status.width, width, places=3)  # it stays where it stopped

    def test_homing_and_incremental(self):
        self.assertEqual(self.move(50.0, 200.0).error, 0)
        self.assertEqual(self.move_incrementally('close', 5.0).error, 0)
        self.wait_for_width(45.0)
        self.homing()
        self.wait_for_width(110.0)


class PollingSilenceTest(FakeWsgBase):
    """`~status_during_motion` false (fake_wsg.test silent:=true): like the real driver in polling mode, nothing is
    published while a motion call blocks, and publishing resumes when it returns."""

    def test_silent_while_a_move_blocks(self):
        with self.lock:
            self.status_times.clear()
        start = time.monotonic()
        self.move(10.0, 100.0)          # 100 mm at 100 mm/s: about 1 s
        end = time.monotonic()
        self.wait_for_width(10.0)
        with self.lock:
            during = [t for t in self.status_times if start + 0.05 < t < end - 0.05]
            after = [t for t in self.status_times if t > end]
        self.assertEqual(during, [], 'status published while the move blocked')
        self.assertGreater(len(after), 0)


class NaltModeTest(unittest.TestCase):
    """`~nalt_codes` and `~publish_status` false (fake_wsg.test nalt:=true): the answers of nalt's real driver as
    measured on the WSG50 emulator (tactile_sim/README.md): error 0 or 255, nothing published."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('fake_wsg_check')
        cls.published = []
        rospy.Subscriber(NS + 'status', Status, lambda msg: cls.published.append(msg))
        rospy.Subscriber('/joint_states', JointState, lambda msg: cls.published.append(msg))
        cls.object_pub = rospy.Publisher(OBJECT_TOPIC, Float32, queue_size=1, latch=True)
        for name in ('move', 'grasp', 'inject_failure'):
            rospy.wait_for_service(NS + name, timeout=20.0)
        cls.move = rospy.ServiceProxy(NS + 'move', Move)
        cls.grasp = rospy.ServiceProxy(NS + 'grasp', Move)
        cls.inject_failure = rospy.ServiceProxy(NS + 'inject_failure', Trigger)

    def set_object(self, width):
        self.object_pub.publish(Float32(float('nan') if width is None else width))
        time.sleep(0.3)

    def test_answers_and_silence(self):
        self.set_object(None)
        self.assertEqual(self.grasp(0.0, 200.0).error, 255)      # no part found
        self.assertEqual(self.move(80.0, 200.0).error, 0)
        self.set_object(30.0)
        self.assertEqual(self.move(10.0, 200.0).error, 255)      # blocked by the part
        self.assertEqual(self.move(80.0, 200.0).error, 0)
        self.assertEqual(self.grasp(0.0, 200.0).error, 0)        # holds it
        self.inject_failure()
        self.assertEqual(self.move(80.0, 200.0).error, 255)      # a refused command: 255, not a failed call
        self.assertRaises(rospy.ServiceException, self.move, 120.0, 100.0)
        time.sleep(0.5)
        self.assertEqual(self.published, [])


if __name__ == '__main__':
    mode = rospy.myargv()[1:2]
    test = {'silent': PollingSilenceTest, 'nalt': NaltModeTest}.get(mode[0] if mode else '', FakeWsgTest)
    rostest.rosrun('tactile_sim', 'fake_wsg', test)
