#!/usr/bin/env python3
"""rostest client of sim_world (test/sim_world.test): GelSight stream, grasp, lift, turn, release."""
import json
import math
import threading
import time
import unittest

import actionlib
import cv2
import numpy as np
import rospy
import rostest
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Float32, String
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectoryPoint
from wsg_50_common.msg import Status
from wsg_50_common.srv import Move

from tactile_sim.ur5e import JOINT_NAMES, UR5eKinematics
from tactile_regrasp_common import transforms
from tactile_regrasp_common.testing import wait_for

ACTION = '/scaled_pos_joint_traj_controller/follow_joint_trajectory'
TABLE = 0.3229
OBJECT_WIDTH = 30.0   # mm
HEIGHT = 0.03
LIFT = 0.04           # m
FPS = 25.0
KIN = UR5eKinematics()


def pose_error(target, q):
    """6-vector: position and orientation (rotation vector) error of tool0 at q towards target."""
    return transforms.pose_error(KIN.forward_base_link(q), target)


def solve_ik(target, q0, iterations=200, damping=1e-3):
    """Damped least squares on the 6 joints with a numerical Jacobian, from q0."""
    q = np.array(q0, dtype=float)
    for _ in range(iterations):
        e = pose_error(target, q)
        if np.linalg.norm(e) < 1e-9:
            break
        jac = np.zeros((6, 6))
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = 1e-6
            jac[:, i] = (e - pose_error(target, q + dq)) / 1e-6
        step = jac.T.dot(np.linalg.solve(jac.dot(jac.T) + damping ** 2 * np.eye(6), e))
        q += step
    return q


def image_dots(msg):
    """Centres of the dark marker dots in a bgr8 Image message (a small detector of the test's own)."""
    img = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)
    gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY).astype(np.float32)
    dark = np.clip(cv2.GaussianBlur(gray, (0, 0), 15) - gray, 0, None)
    n, _, stats, centroids = cv2.connectedComponentsWithStats((dark > 0.35 * dark.max()).astype(np.uint8))
    return np.array([centroids[i] for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= 20])


def marker_rotation(before, after, center, radius):
    """Rotation (rad, about +z: clockwise in the image) of the dots near `center` from `before` to `after`."""
    near = before[np.linalg.norm(before - center, axis=1) < radius]
    matched = np.array([after[np.argmin(np.linalg.norm(after - p, axis=1))] for p in near])
    a, b = near - near.mean(axis=0), matched - matched.mean(axis=0)
    return math.atan2(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.sum(a * b)), len(near)


class SimWorldTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('sim_world_check')
        cls.lock = threading.Lock()
        cls.image_times = []
        cls.image = None
        cls.info = None
        cls.between = None
        cls.pose = None
        cls.truth = None
        cls.status = None
        cls.joints = {}
        rospy.Subscriber('/gelsight/image_raw', Image, cls._on_image, queue_size=10)
        rospy.Subscriber('/gelsight/camera_info', CameraInfo, cls._set('info'), queue_size=10)
        rospy.Subscriber('/tactile_sim/object_between_fingers', Float32, cls._set('between'), queue_size=10)
        rospy.Subscriber('/tactile_sim/truth/object_pose', PoseStamped, cls._set('pose'), queue_size=10)
        rospy.Subscriber('/tactile_sim/truth/gelsight', String, cls._on_truth, queue_size=10)
        rospy.Subscriber('/wsg_50_driver/status', Status, cls._set('status'), queue_size=10)
        rospy.Subscriber('/joint_states', JointState, cls._on_joints, queue_size=20)
        cls.client = actionlib.SimpleActionClient(ACTION, FollowJointTrajectoryAction)
        assert cls.client.wait_for_server(rospy.Duration(30.0)), 'no trajectory action server'
        for name in ('/wsg_50_driver/grasp', '/wsg_50_driver/release', '/sim_world/blackout'):
            rospy.wait_for_service(name, timeout=30.0)
        cls.grasp = rospy.ServiceProxy('/wsg_50_driver/grasp', Move)
        cls.release = rospy.ServiceProxy('/wsg_50_driver/release', Move)
        cls.blackout = rospy.ServiceProxy('/sim_world/blackout', SetBool)

    @classmethod
    def _set(cls, name):
        def callback(msg):
            with cls.lock:
                setattr(cls, name, msg)
        return callback

    @classmethod
    def _on_image(cls, msg):
        with cls.lock:
            cls.image = msg
            cls.image_times.append(time.time())

    @classmethod
    def _on_truth(cls, msg):
        with cls.lock:
            cls.truth = json.loads(msg.data)

    @classmethod
    def _on_joints(cls, msg):
        with cls.lock:
            for name, position in zip(msg.name, msg.position):
                if name in JOINT_NAMES:
                    cls.joints[name] = position

    def get(self, name):
        with self.lock:
            return getattr(self, name)

    def wait_for(self, predicate, timeout, what):
        return wait_for(predicate, timeout, what, lock=self.lock)

    def joint_positions(self):
        self.wait_for(lambda: len(self.joints) == 6, 10.0, 'UR joint states')
        with self.lock:
            return np.array([self.joints[n] for n in JOINT_NAMES])

    def move_to(self, q, duration):
        goal = FollowJointTrajectoryGoal()
        goal.trajectory.joint_names = list(JOINT_NAMES)
        goal.trajectory.points.append(JointTrajectoryPoint(positions=list(q),
                                                           time_from_start=rospy.Duration(duration)))
        self.client.send_goal(goal)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(duration + 10.0)), 'trajectory did not end')
        self.assertEqual(self.client.get_result().error_code, 0)

    def object_pose(self):
        msg = self.get('pose')
        p, o = msg.pose.position, msg.pose.orientation
        return np.array([p.x, p.y, p.z]), transforms.quaternion_to_matrix([o.x, o.y, o.z, o.w])

    def test_1_gelsight_stream(self):
        self.wait_for(lambda: len(self.image_times) > 5, 20.0, 'GelSight frames')
        with self.lock:
            start = len(self.image_times)
        t0 = time.time()
        self.wait_for(lambda: time.time() - t0 > 3.0 and self.image_times, 10.0, '3 s of frames')
        with self.lock:
            times = self.image_times[start:]
            image, info = self.image, self.info
        rate = (len(times) - 1) / (times[-1] - times[0])
        self.assertGreater(rate, 0.7 * FPS)
        self.assertLess(rate, 1.3 * FPS)
        self.assertEqual((image.width, image.height, image.encoding), (320, 240, 'bgr8'))
        self.assertEqual(image.header.frame_id, 'gelsight_optical_frame')
        self.assertEqual(len(image.data), 320 * 240 * 3)
        self.assertEqual((info.width, info.height), (320, 240))
        truth = self.wait_for(lambda: self.truth, 5.0, 'GelSight truth')
        self.assertFalse(truth['attached'])
        self.assertEqual(truth['phase'], 'no_contact')

    def test_2_blackout(self):
        self.wait_for(lambda: self.image_times, 20.0, 'GelSight frames')
        self.assertTrue(self.blackout(True).success)
        try:
            time.sleep(0.2)   # let a frame already in flight arrive before counting
            with self.lock:
                count = len(self.image_times)
            t0 = time.time()
            self.wait_for(lambda: time.time() - t0 > 1.0, 5.0, 'one second of blackout')
            with self.lock:
                self.assertEqual(len(self.image_times), count)
        finally:
            self.blackout(False)
        with self.lock:
            count = len(self.image_times)
        self.wait_for(lambda: len(self.image_times) > count + 3, 5.0, 'frames after the blackout')

    def test_3_grasp_lift_turn_release(self):
        # At the default pose the fingers straddle the bar.
        self.wait_for(lambda: self.between is not None and abs(self.between.data - OBJECT_WIDTH) < 1e-3, 20.0,
                      'the object between the fingers')
        start_pos, start_rot = self.object_pose()
        self.assertAlmostEqual(start_pos[2], TABLE + HEIGHT / 2, places=6)

        self.grasp(0.0, 50.0)
        self.wait_for(lambda: self.status.status == 'Holding' and abs(self.status.width - OBJECT_WIDTH) < 0.5
                      and self.status.force > 0, 10.0, 'the WSG holding at the object width')
        truth = self.wait_for(lambda: self.truth if self.truth['attached'] and self.truth['phase'] == 'settle'
                              else None, 5.0, 'the world attaching the object')
        self.assertLess(abs(truth['grasp_offset']), 0.005)
        self.assertAlmostEqual(truth['gel_angle'], 0.0, places=6)
        settled_image = self.get('image')

        # Lift by LIFT, orientation kept; IK checked with FK before sending.
        q0 = self.joint_positions()
        t0 = KIN.forward_base_link(q0)
        target = t0.copy()
        target[2, 3] += LIFT
        q1 = solve_ik(target, q0)
        t1 = KIN.forward_base_link(q1)
        np.testing.assert_allclose(t1[:3, 3], target[:3, 3], atol=1e-5)
        np.testing.assert_allclose(t1[:3, :3], t0[:3, :3], atol=1e-5)
        self.assertLess(np.max(np.abs(q1 - q0)), 0.5)
        self.move_to(q1, 2.0)

        # The object rose with the tool and turned: its +axis end (the heavy side, cog at +4 cm) goes down.
        self.wait_for(lambda: self.pose.pose.position.z > start_pos[2] + LIFT - 0.003, 5.0, 'the object lifted')
        truth = self.wait_for(lambda: self.truth if self.truth['phase'] == 'hold' else None, 5.0, 'hold phase')
        position, rotation = self.object_pose()
        self.assertAlmostEqual(position[0], start_pos[0], delta=0.003)
        self.assertAlmostEqual(position[1], start_pos[1], delta=0.003)
        self.assertLess(rotation[2, 0], -math.sin(math.radians(2.0)))
        self.assertTrue(truth['attached'])
        self.assertGreater(truth['gel_angle'], math.radians(2.0))
        self.assertGreater(truth['object_angle'], math.radians(2.0))
        self.assertAlmostEqual(truth['lift'], LIFT, delta=0.003)
        self.assertEqual(self.get('status').status, 'Holding')
        # The turn is on the GelSight topic itself: the markers in the contact turned by the gel's angle, with the
        # sign the GelSight's mount gives it (image_sign).
        held_image = self.get('image')
        center = np.array([held_image.width / 2.0, held_image.height / 2.0])
        seen, markers = marker_rotation(image_dots(settled_image), image_dots(held_image), center, 70.0)
        rospy.loginfo('GelSight markers turned by %.2f deg over %d markers (truth: gel %.2f deg)',
                      math.degrees(seen), markers, math.degrees(truth['gel_angle']))
        self.assertGreaterEqual(markers, 4)
        self.assertIn(truth['image_sign'], (-1.0, 1.0))
        self.assertAlmostEqual(seen, truth['image_sign'] * truth['gel_angle'], delta=math.radians(1.0))

        # Lower again and release: the object lies on the table, level.
        self.move_to(q0, 2.0)
        self.wait_for(lambda: self.pose.pose.position.z < start_pos[2] + 0.002, 5.0, 'the object lowered')
        self.release(100.0, 100.0)
        self.wait_for(lambda: not self.truth['attached'], 5.0, 'the world detaching the object')
        self.wait_for(lambda: self.status.width > 99.0, 5.0, 'the gripper open')
        position, rotation = self.object_pose()
        self.assertAlmostEqual(position[2], TABLE + HEIGHT / 2, places=6)
        np.testing.assert_allclose(rotation, start_rot, atol=1e-6)
        self.assertAlmostEqual(position[0], start_pos[0], delta=0.003)
        self.wait_for(lambda: self.truth['phase'] == 'no_contact', 5.0, 'the free gel')


if __name__ == '__main__':
    rostest.rosrun('tactile_sim', 'sim_world', SimWorldTest)
