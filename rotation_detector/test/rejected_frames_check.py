#!/usr/bin/env python3
"""Publishes good and bad images to the detector nodelet and reads its /diagnostics (see rejected_frames.test)."""
import threading
import time
import unittest

import cv2
import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from tactile_regrasp_msgs.msg import RotationState
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger

TOPIC = '/gelsight/image_raw'
RATE = 10.0
WINDOW = 3.0  # s, ~diagnostic_window in rejected_frames.test


def gel(width=320, height=240, rows=7, cols=9, seed=0):
    """A lit gel with a dot grid, as the core's tests draw it (BGR, uint8)."""
    x = np.arange(width)[None, :]
    y = np.arange(height)[:, None]
    img = np.zeros((height, width, 3), np.uint8)
    img[..., 0] = 150 + 50 * x // width
    img[..., 1] = 130 + 40 * y // height
    img[..., 2] = 110
    s = min(width / (cols + 0.5), height / (rows + 0.5))
    for r in range(rows):
        for c in range(cols):
            centre = (int(round((width / 2 + (c - (cols - 1) / 2) * s) * 16)),
                      int(round((height / 2 + (r - (rows - 1) / 2) * s) * 16)))
            cv2.circle(img, centre, int(round(0.17 * s * 16)), (40, 40, 40), -1, cv2.LINE_AA, 4)
    noise = np.random.RandomState(seed).normal(0, 1.5, img.shape)
    return np.clip(img + noise, 0, 255).astype(np.uint8)


def message(pixels, encoding='bgr8', step=None, data=None):
    m = Image()
    m.header.stamp = rospy.Time.now()
    m.header.frame_id = 'gelsight_optical_frame'
    m.height, m.width = pixels.shape[:2]
    m.encoding = encoding
    m.step = step if step is not None else pixels.strides[0]
    m.data = data if data is not None else pixels.tobytes()
    return m


class RejectedFramesTest(unittest.TestCase):

    def setUp(self):
        rospy.init_node('rejected_frames_check')
        self.lock = threading.Lock()
        self.detector = None  # the last "Rotation detector" status
        self.rate = None  # the last input topic status
        self.states = []
        rospy.Subscriber('/diagnostics', DiagnosticArray, self.on_diagnostics, queue_size=50)
        rospy.Subscriber('/gelsight/rotation_state', RotationState, self.on_state, queue_size=100)
        self.pub = rospy.Publisher(TOPIC, Image, queue_size=50)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and self.pub.get_num_connections() == 0:
            time.sleep(0.1)
        self.assertGreater(self.pub.get_num_connections(), 0, 'the detector did not subscribe to %s' % TOPIC)

    def on_diagnostics(self, msg):
        with self.lock:
            for s in msg.status:
                if s.name.endswith('Rotation detector'):
                    self.detector = (rospy.get_time(), s)
                elif s.name.endswith('topic status') and 'image_raw' in s.name:
                    self.rate = (rospy.get_time(), s)

    def on_state(self, msg):
        with self.lock:
            self.states.append(msg)

    def publish(self, make, n):
        for i in range(n):
            self.pub.publish(make(i))
            time.sleep(1.0 / RATE)

    def wait_status(self, check, what, timeout=6.0):
        """The first detector status published after now that satisfies check(status, values)."""
        since = rospy.get_time()
        deadline = time.monotonic() + timeout
        last = None
        while time.monotonic() < deadline:
            with self.lock:
                got = self.detector
            if got is not None and got[0] > since:
                last = got[1]
                values = {kv.key: kv.value for kv in last.values}
                if check(last, values):
                    return last, values
            time.sleep(0.05)
        self.fail('%s: no such /diagnostics status within %.0f s; the last one: %s' % (
            what, timeout, 'none' if last is None else '%d "%s" %s' % (
                last.level, last.message, {kv.key: kv.value for kv in last.values})))

    def events(self):
        with self.lock:
            status = self.rate[1] if self.rate else None
        self.assertIsNotNone(status, 'no input topic status on /diagnostics')
        return int({kv.key: kv.value for kv in status.values}['Events since startup'])

    def test_rejected_frames_show_on_diagnostics(self):
        good = gel()
        self.publish(lambda i: message(gel(seed=i)), 20)
        self.wait_status(lambda s, v: s.level == DiagnosticStatus.OK, 'after 20 good frames')
        time.sleep(1.2)
        self.assertEqual(self.events(), 20)
        time.sleep(WINDOW - 1.0)  # the good frames leave the diagnostic window

        cases = [
            ('16UC1 encoding', lambda i: message(good[..., 0].astype(np.uint16), encoding='16UC1'),
             'unsupported encoding', '16UC1'),
            ('truncated bgr8', lambda i: message(good, data=good.tobytes()[:1000]), 'truncated data', '1000'),
            ('step short of a row', lambda i: message(good, step=320), 'bad size', 'step of 320'),
            ('all black', lambda i: message(np.zeros_like(good)), 'all black', '320x240'),
        ]
        for what, make, cause, figure in cases:
            key = 'rejected: ' + next(k for k in ('unsupported encoding', 'bad size', 'truncated data', 'all black')
                                      if cause in k)
            self.publish(make, 10)
            # Only these 10 frames were rejected in the window (the last cause's left it in the pause below).
            status, values = self.wait_status(
                lambda s, v: s.level >= DiagnosticStatus.WARN and ('10 ' + cause) in s.message, what)
            rospy.loginfo('%s: level %d, "%s"', what, status.level, status.message)
            self.assertEqual(status.level, DiagnosticStatus.ERROR, '%s: no frame processed in the window' % what)
            self.assertIn(figure, values['last rejected frame'], what)
            self.assertTrue(any(k.startswith(key) and v == '10' for k, v in values.items()),
                            '%s: count 10 under %s in %s' % (what, key, values))
            # Rejected frames are not input: the rate still counts the 20 good ones.
            self.assertEqual(self.events(), 20, what)
            time.sleep(WINDOW + 0.5)

        # A new size: a WARN naming it; on good frames the detector is OK again once the rejections and the size
        # change have left the diagnostic window.
        self.publish(lambda i: message(gel(640, 480, 10, 14, seed=i)), 5)
        self.wait_status(lambda s, v: s.level == DiagnosticStatus.WARN and 'size changed to 640x480' in s.message,
                         'size change')
        self.recover(640, 480)

        # Random pixels right after a reset: the reference is refused (WARN naming why), the states claim no contact
        # and no markers, and the detector retakes it from the good frames that follow.
        rospy.wait_for_service('/gelsight/rotation_detector/reset', timeout=5)
        self.assertTrue(rospy.ServiceProxy('/gelsight/rotation_detector/reset', Trigger)().success)
        with self.lock:
            self.states = []
        noise = np.random.RandomState(5)
        self.publish(lambda i: message(noise.randint(0, 256, (480, 640, 3)).astype(np.uint8)), 6)
        status, values = self.wait_status(
            lambda s, v: s.level == DiagnosticStatus.WARN and 'reference refused' in s.message, 'noise after a reset')
        rospy.loginfo('noise after a reset: "%s"', status.message)
        self.assertIn('refused: ', values['reference'])
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and len(self.states) < 6:
            time.sleep(0.05)
        with self.lock:
            states = list(self.states)
        self.assertEqual(len(states), 6, 'one rotation_state per noise frame')
        self.assertTrue(all(m.state == RotationState.NO_CONTACT and m.markers_tracked == 0 for m in states))
        self.recover(640, 480)
        with self.lock:
            self.assertGreater(self.states[-1].markers_tracked, 100)

    def recover(self, width, height):
        """Good frames until the detector's status is OK."""
        stop = threading.Event()

        def keep_publishing():
            i = 0
            while not stop.is_set():
                self.pub.publish(message(gel(width, height, 10, 14, seed=i % 8)))
                i += 1
                time.sleep(1.0 / RATE)
        thread = threading.Thread(target=keep_publishing)
        thread.start()
        try:
            self.wait_status(lambda s, v: s.level == DiagnosticStatus.OK, 'recovery on good frames', timeout=10.0)
        finally:
            stop.set()
            thread.join()


if __name__ == '__main__':
    rostest.rosrun('rotation_detector', 'rejected_frames', RejectedFramesTest)
