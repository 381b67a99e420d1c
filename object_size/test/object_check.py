#!/usr/bin/env python3
"""rostest of the object_size nodelet: the `object` it publishes against expected values, or its silence.

Private parameters:
- `topic` (str, `/object`): ObjectDimensions topic.
- `frame` (str, ``): expected header.frame_id (empty: not checked).
- `count` (int, 3): messages whose median is checked; `timeout` (float, 60 s) to receive them.
- `length`, `width`, `height`, `x`, `y`, `z` (float, unset = not checked) with `length_tol`, `size_tol`,
  `centre_tol` (m); `yaw` (rad, unset) with `yaw_tol` (rad): the principal axis up to its sign.
- `skip_unless_file` (str, ``): skip the whole test with a message when this file does not exist (real data).
- `expect_none` (bool, false): expect no object for `timeout` s, and a /diagnostics status of `diagnostic_name`
  at WARN or worse whose message contains `diagnostic_contains`.
- `diagnostic_level` (int, 1 = WARN): with `expect_none` or `diagnostic_stays`, the level that status must reach.
- `diagnostic_stays` (float, 0 s): once reached, every such status for this long must stay at that level and
  contain `diagnostic_contains` (dropped clouds are not hidden by good ones in between).
- `input_not_ok` (bool, false): the input rate status ("points topic status") must never be OK: dropped clouds
  are not counted as input.
"""
import math
import os
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from tactile_regrasp_msgs.msg import ObjectDimensions
from tactile_regrasp_common import transforms
from tactile_regrasp_common.testing import wait_for


def yaw_of(q):
    """Yaw of the x axis of a geometry_msgs/Quaternion in the xy plane."""
    return transforms.yaw_of((q.x, q.y, q.z, q.w))


class ObjectCheck(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('object_check')
        cls.lock = threading.Lock()
        cls.objects = []
        cls.statuses = []
        rospy.Subscriber(rospy.get_param('~topic', '/object'), ObjectDimensions, cls.on_object)
        rospy.Subscriber('/diagnostics', DiagnosticArray, cls.on_diagnostics)

    @classmethod
    def on_object(cls, msg):
        with cls.lock:
            cls.objects.append(msg)

    @classmethod
    def on_diagnostics(cls, msg):
        with cls.lock:
            cls.statuses.extend(msg.status)

    def wait_for(self, condition, timeout):
        return bool(wait_for(condition, timeout, step=0.05, lock=self.lock))

    def test_object(self):
        path = rospy.get_param('~skip_unless_file', '')
        if path and not os.path.exists(path):
            self.skipTest('%s is absent (../shared/data not beside the project): real-scene test skipped' % path)
        timeout = float(rospy.get_param('~timeout', 60.0))
        if rospy.get_param('~expect_none', False):
            self.check_none(timeout)
            return
        if rospy.get_param('~diagnostic_stays', 0.0):
            self.check_stays(timeout)
        count = int(rospy.get_param('~count', 3))
        self.assertTrue(self.wait_for(lambda: len(self.objects) >= count, timeout),
                        'fewer than %d object messages within %.0f s' % (count, timeout))
        with self.lock:
            objs = list(self.objects[:count])
        frame = rospy.get_param('~frame', '')
        for o in objs:
            if frame:
                self.assertEqual(o.header.frame_id, frame)
            n = np.array(o.table_plane[:3])
            self.assertAlmostEqual(np.linalg.norm(n), 1.0, places=3)
            self.assertGreater(o.num_points, 0)

        def median(f):
            return float(np.median([f(o) for o in objs]))
        got = {'length': median(lambda o: o.length), 'width': median(lambda o: o.width),
               'height': median(lambda o: o.height), 'x': median(lambda o: o.pose.position.x),
               'y': median(lambda o: o.pose.position.y), 'z': median(lambda o: o.pose.position.z)}
        rospy.loginfo('object_check: measured %s', ', '.join('%s %.4f' % kv for kv in sorted(got.items())))
        tols = {'length': rospy.get_param('~length_tol', 0.003), 'width': rospy.get_param('~size_tol', 0.005),
                'height': rospy.get_param('~size_tol', 0.005)}
        for key in ('length', 'width', 'height'):
            if rospy.has_param('~' + key):
                want = float(rospy.get_param('~' + key))
                self.assertLessEqual(abs(got[key] - want), tols[key],
                                     '%s %.4f m, expected %.4f +- %.4f' % (key, got[key], want, tols[key]))
        centre = [k for k in 'xyz' if rospy.has_param('~' + k)]
        if centre:
            err = math.sqrt(sum((got[k] - float(rospy.get_param('~' + k))) ** 2 for k in centre))
            tol = float(rospy.get_param('~centre_tol', 0.003))
            self.assertLessEqual(err, tol, 'centre %s off by %.4f m (tolerance %.4f)' % (centre, err, tol))
        if rospy.has_param('~yaw'):
            want = float(rospy.get_param('~yaw'))
            yaw = yaw_of(objs[-1].pose.orientation)
            diff = abs((yaw - want + math.pi / 2) % math.pi - math.pi / 2)
            self.assertLessEqual(diff, float(rospy.get_param('~yaw_tol', 0.035)),
                                 'axis yaw %.3f rad, expected %.3f (mod pi)' % (yaw, want))

    def named(self):
        name = rospy.get_param('~diagnostic_name', 'object_size')
        return [s for s in self.statuses if name in s.name and 'topic status' not in s.name]

    def check_level(self, timeout):
        """Waits for the node's status at `diagnostic_level` with `diagnostic_contains`; returns its index."""
        level = int(rospy.get_param('~diagnostic_level', DiagnosticStatus.WARN))
        text = rospy.get_param('~diagnostic_contains', '')

        def reached():
            return any(s.level >= level and text in s.message for s in self.named())
        self.assertTrue(self.wait_for(reached, timeout), 'no /diagnostics status at level %d with %r within %.0f s: %s'
                        % (level, text, timeout, [(s.level, s.message) for s in self.named()[-3:]]))
        with self.lock:
            return [i for i, s in enumerate(self.named()) if s.level >= level and text in s.message][0]

    def check_stays(self, timeout):
        first = self.check_level(timeout)
        level = int(rospy.get_param('~diagnostic_level', DiagnosticStatus.WARN))
        text = rospy.get_param('~diagnostic_contains', '')
        time.sleep(float(rospy.get_param('~diagnostic_stays')))
        with self.lock:
            later = self.named()[first:]
        self.assertGreater(len(later), 2)
        hidden = [(s.level, s.message) for s in later if s.level < level or text not in s.message]
        self.assertFalse(hidden, 'the dropped clouds vanished from /diagnostics: %s' % hidden[:3])

    def check_input_not_ok(self):
        if not rospy.get_param('~input_not_ok', False):
            return
        # The rate is averaged over the last 10 diagnostics periods: wait until they all had clouds coming.
        self.wait_for(lambda: len([s for s in self.statuses if 'points topic status' in s.name]) >= 12, 25.0)
        with self.lock:
            rates = [s for s in self.statuses if 'points topic status' in s.name]
        self.assertTrue(rates, 'no input rate status')
        self.assertFalse([s for s in rates if s.level == DiagnosticStatus.OK],
                         'dropped clouds counted as input: %s' % [s.message for s in rates[-3:]])

    def check_none(self, timeout):
        self.check_level(timeout)
        time.sleep(1.0)
        with self.lock:
            self.assertEqual(len(self.objects), 0, 'an object was published: %s' % self.objects[:1])
        self.check_input_not_ok()


if __name__ == '__main__':
    rostest.rosrun('object_size', 'object_check', ObjectCheck)
