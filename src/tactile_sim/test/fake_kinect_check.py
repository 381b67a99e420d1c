#!/usr/bin/env python3
"""rostest of the fake_kinect node: cloud format and rate, the mount tf, the object in the cloud, pose updates.

Private parameters: `topic` (the cloud), `driver` (the node's name, to read its mount parameters), `rate` (Hz).
The object comes from /tactile_sim/object as set by the .test file.
"""
import math
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import PointCloud2, PointField
from tactile_regrasp_common.testing import wait_for
from tactile_regrasp_common.transforms import quaternion_to_matrix, rpy_to_matrix

WIDTH, HEIGHT = 640, 576
ABOVE_TABLE = 0.01      # m: object points are this far above the table plane
LENGTH_TOL = 0.01       # m


def cloud_xyz_rgb(msg):
    """(H, W, 3) float32 points and (H, W, 3) uint8 colours, read through the field offsets."""
    offsets = {f.name: f.offset for f in msg.fields}
    floats = np.frombuffer(msg.data, dtype='<f4').reshape(msg.height, msg.width, msg.point_step // 4)
    xyz = np.stack([floats[..., offsets[n] // 4] for n in 'xyz'], axis=-1)
    packed = np.ascontiguousarray(floats[..., offsets['rgb'] // 4]).view('<u4')
    rgb = np.stack([(packed >> 16) & 255, (packed >> 8) & 255, packed & 255], axis=-1).astype(np.uint8)
    return xyz, rgb


class FakeKinectCheck(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('fake_kinect_check')
        cls.topic = rospy.get_param('~topic', '/k4a/points2')
        cls.driver = rospy.get_param('~driver', '/k4a/fake_kinect')
        cls.rate = float(rospy.get_param('~rate', 5.0))
        cls.lock = threading.Lock()
        cls.clouds = []          # (receive time, msg), newest last, a few kept
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        cls.sub = rospy.Subscriber(cls.topic, PointCloud2, cls.on_cloud, queue_size=2, buff_size=2 ** 24)
        cls.pose_pub = rospy.Publisher('/tactile_sim/truth/object_pose', PoseStamped, queue_size=5)

    @classmethod
    def on_cloud(cls, msg):
        with cls.lock:
            cls.clouds.append((time.monotonic(), msg))
            del cls.clouds[:-3]

    def latest(self):
        with self.lock:
            return self.clouds[-1][1] if self.clouds else None

    def wait_for(self, condition, timeout, what, step=None):
        """Polls condition() (returning a value, e.g. an array, or None) until it holds; calls step() each round."""
        def boxed():
            value = condition()
            return None if value is None else (value,)
        return wait_for(boxed, timeout, what, step=0.05, each=step, sleep=rospy.sleep)[0]

    def first_cloud(self):
        return self.wait_for(self.latest, 30.0, 'a cloud on %s' % self.topic)

    def camera_transform(self):
        tf = self.tf_buffer.lookup_transform('base_link', 'depth_camera_link', rospy.Time(0), rospy.Duration(10.0))
        t, q = tf.transform.translation, tf.transform.rotation
        return np.array([t.x, t.y, t.z]), quaternion_to_matrix((q.x, q.y, q.z, q.w))

    def object_points(self, msg):
        """Object points in base_link: above the table by > 1 cm, isolated noise pixels dropped."""
        xyz, rgb = cloud_xyz_rgb(msg)
        t, rot = self.camera_transform()
        base = xyz.astype(np.float64) @ rot.T + t
        with np.errstate(invalid='ignore'):
            above = base[..., 2] > ABOVE_TABLE
        # A table pixel pushed above 1 cm by noise (4.8 sigma) is alone; object pixels have neighbours.
        pad = np.pad(above, 1)
        neighbours = sum(pad[1 + i:1 + i + HEIGHT, 1 + j:1 + j + WIDTH]
                         for i in (-1, 0, 1) for j in (-1, 0, 1) if (i, j) != (0, 0))
        keep = above & (neighbours >= 3)
        return base[keep], rgb[keep], base, rgb

    @staticmethod
    def span(points, yaw):
        along = points[:, :2] @ np.array([math.cos(yaw), math.sin(yaw)])
        return along.max() - along.min()

    def test_1_cloud_format(self):
        msg = self.first_cloud()
        self.assertEqual((msg.height, msg.width), (HEIGHT, WIDTH))
        self.assertEqual(msg.header.frame_id, 'depth_camera_link')
        self.assertFalse(msg.is_dense)
        self.assertFalse(msg.is_bigendian)
        self.assertEqual(msg.point_step, 16)
        self.assertEqual(msg.row_step, WIDTH * 16)
        self.assertEqual(len(msg.data), msg.row_step * msg.height)
        fields = [(f.name, f.offset, f.datatype, f.count) for f in msg.fields]
        self.assertEqual(fields, [('x', 0, PointField.FLOAT32, 1), ('y', 4, PointField.FLOAT32, 1),
                                  ('z', 8, PointField.FLOAT32, 1), ('rgb', 12, PointField.FLOAT32, 1)])
        xyz, _ = cloud_xyz_rgb(msg)
        invalid = np.isnan(xyz[..., 2])
        self.assertTrue(invalid[0, 0] and invalid[-1, -1], 'the NFOV corners must be NaN')
        self.assertGreater(invalid.mean(), 0.2)
        self.assertLess(invalid.mean(), 0.4)
        z = xyz[..., 2][~invalid]
        self.assertGreaterEqual(float(z.min()), 0.5)
        self.assertLessEqual(float(z.max()), 3.86)

    def test_2_tf_matches_the_parameters(self):
        t, rot = self.camera_transform()
        p = {name: rospy.get_param(self.driver + '/camera_' + name) for name in
             ('x', 'y', 'z', 'roll', 'pitch', 'yaw')}
        np.testing.assert_allclose(t, [p['x'], p['y'], p['z']], atol=1e-6)
        np.testing.assert_allclose(rot, rpy_to_matrix(p['roll'], p['pitch'], p['yaw']), atol=1e-6)

    def test_3_object_spans_its_length(self):
        obj = rospy.get_param('/tactile_sim/object')
        msg = self.first_cloud()
        points, rgb, base, all_rgb = self.object_points(msg)
        self.assertGreater(len(points), 500)
        span = self.span(points, obj['yaw'])
        rospy.loginfo('object span %.4f m (configured %.4f m), %d points', span, obj['length'], len(points))
        self.assertAlmostEqual(span, obj['length'], delta=LENGTH_TOL)
        self.assertAlmostEqual(float(np.median(points[:, 0])), obj['x'], delta=0.01)
        self.assertAlmostEqual(float(np.median(points[:, 1])), obj['y'], delta=0.01)
        self.assertAlmostEqual(float(np.percentile(points[:, 2], 90)), obj['height'], delta=0.005)
        # The object has its own colour.
        with np.errstate(invalid='ignore'):
            table = np.abs(base[..., 2]) < 0.005
        self.assertGreater(np.abs(rgb.mean(axis=0) - all_rgb[table].mean(axis=0)).max(), 20)

    def test_4_rate(self):
        self.first_cloud()
        stamps = []

        def collect():
            msg = self.latest()
            if msg is not None and (not stamps or msg.header.stamp > stamps[-1]):
                stamps.append(msg.header.stamp)
            return True if len(stamps) >= 11 else None

        self.wait_for(collect, 10 * 2.0 / self.rate + 10.0, '11 clouds')
        measured = (len(stamps) - 1) / (stamps[-1] - stamps[0]).to_sec()
        rospy.loginfo('cloud rate %.2f Hz (set %.2f Hz)', measured, self.rate)
        self.assertGreater(measured, 0.7 * self.rate)
        self.assertLess(measured, 1.2 * self.rate)

    def test_5_pose_moves_the_object_then_the_parameter_resets_it(self):
        obj = rospy.get_param('/tactile_sim/object')
        target = (0.5, -0.1, 0.10)   # lifted: the centre 10 cm above the table
        yaw = -0.4
        pose = PoseStamped()
        pose.header.frame_id = 'base_link'
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = target
        pose.pose.orientation.z, pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        sent = []

        def publish():
            pose.header.stamp = rospy.Time.now()
            self.pose_pub.publish(pose)
            if not sent:
                sent.append(pose.header.stamp)

        def moved():
            msg = self.latest()
            if msg is None or not sent or msg.header.stamp <= sent[0]:
                return None
            points = self.object_points(msg)[0]
            if len(points) < 500:
                return None
            centre = np.median(points[:, :2], axis=0)
            return points if np.hypot(*(centre - target[:2])) < 0.01 else None

        points = self.wait_for(moved, 15.0, 'the object at the published pose', step=publish)
        self.assertAlmostEqual(self.span(points, yaw), obj['length'], delta=LENGTH_TOL)
        self.assertAlmostEqual(float(np.percentile(points[:, 2], 90)), target[2] + obj['height'] / 2, delta=0.005)
        self.assertGreater(float(points[:, 2].min()), target[2] - obj['height'] / 2 - 0.005)

        # A new object description replaces the pose from the topic.
        new = dict(obj, x=0.65, y=0.05, yaw=-0.2)
        rospy.set_param('/tactile_sim/object', new)

        def back_on_table():
            msg = self.latest()
            if msg is None:
                return None
            points = self.object_points(msg)[0]
            if len(points) < 500:
                return None
            centre = np.median(points[:, :2], axis=0)
            return points if np.hypot(centre[0] - 0.65, centre[1] - 0.05) < 0.01 else None

        points = self.wait_for(back_on_table, 15.0, 'the object from the new parameter')
        self.assertAlmostEqual(self.span(points, -0.2), obj['length'], delta=LENGTH_TOL)
        self.assertAlmostEqual(float(np.percentile(points[:, 2], 90)), obj['height'], delta=0.005)


if __name__ == '__main__':
    rostest.rosrun('tactile_sim', 'fake_kinect', FakeKinectCheck)
