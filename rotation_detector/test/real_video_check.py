#!/usr/bin/env python3
"""Real GelSight Mini video -> driver nodelet -> detector nodelet, in one manager started by this test.

Checks that every frame gets a RotationState, that the markers are tracked through the video, and reports the
measured rotation. Skips with a message where ../shared/data is absent.
"""
import math
import os
import subprocess
import threading
import time
import unittest

import rospy
import rostest
from tactile_regrasp_msgs.msg import RotationState

VIDEO = 'gelsight_mini_wiggle/wooden_mat/exp_num_6/camera_2.avi'
FRAMES = 160


class RealVideoTest(unittest.TestCase):

    def test_real_video_through_driver_and_detector(self):
        rospy.init_node('real_video_check')
        path = os.path.join(rospy.get_param('~data_dir'), VIDEO)
        if not os.path.exists(path):
            self.skipTest('real GelSight data not found at %s (../shared/data absent): skipped' % path)
        states, lock = [], threading.Lock()

        def on_state(msg):
            with lock:
                states.append(msg)
        rospy.Subscriber('/gelsight/rotation_state', RotationState, on_state, queue_size=500)
        launch = subprocess.Popen(['roslaunch', 'rotation_detector', 'detector.launch', 'source:=' + path, 'crop:=0',
                                   'wait_for_subscriber:=true'], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and len(states) < FRAMES:
                time.sleep(0.2)
        finally:
            launch.send_signal(2)
            launch.wait(20)
        with lock:
            got = list(states)
        self.assertEqual(len(got), FRAMES, 'a RotationState for every frame of the video')
        tracked = [m.markers_tracked for m in got[5:]]
        reference = max(tracked)
        share = sum(1 for t in tracked if t >= 0.5 * reference) / float(len(tracked))
        angles = [math.degrees(m.angle) for m in got]
        rospy.loginfo('real video: %d markers at most, tracked >= 50%% in %.0f%% of frames; angle range %.1f..%.1f deg',
                      reference, 100 * share, min(angles), max(angles))
        self.assertGreaterEqual(reference, 20)
        self.assertGreater(share, 0.9)
        self.assertTrue(all(m.state == RotationState.NO_CONTACT and not m.unstable for m in got[:3]))


if __name__ == '__main__':
    rostest.rosrun('rotation_detector', 'real_video', RealVideoTest)
