#!/usr/bin/env python3
"""Plays one labelled tactile_sim grasp through the detector nodelet and checks it against the truth."""
import json
import math
import os
import subprocess
import threading
import time
import unittest

import rospy
import rostest
from tactile_regrasp_msgs.msg import RotationState


class DetectorBagTest(unittest.TestCase):

    def test_grasp_against_the_truth(self):
        rospy.init_node('detector_bag_check')
        dataset = rospy.get_param('~dataset')
        with open(os.path.join(dataset, 'labels.json')) as f:
            grasp = json.load(f)['grasps'][rospy.get_param('~grasp')]
        states, lock = [], threading.Lock()

        def on_state(msg):
            with lock:
                states.append(msg)
        subscriber = rospy.Subscriber('/gelsight/rotation_state', RotationState, on_state, queue_size=500)
        # Connected to the detector's output first; then rosbag waits until the detector subscribes to the images
        # (only those are played: nobody subscribes to the truth topic) and plays the bag once.
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and subscriber.get_num_connections() == 0:
            time.sleep(0.05)
        self.assertGreater(subscriber.get_num_connections(), 0, 'the detector publishes rotation_state')
        play = subprocess.run(['rosbag', 'play', '--clock', '-q', '--wait-for-subscribers', '--topics',
                               '/gelsight/image_raw', '--bags', os.path.join(dataset, grasp['bag'])], timeout=60)
        self.assertEqual(play.returncode, 0)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and len(states) < grasp['frames']:
            time.sleep(0.1)

        with lock:
            got = list(states)
        self.assertEqual(len(got), grasp['frames'], 'a RotationState for every frame')
        truth = grasp['angles']
        onset = grasp['onset_frame']
        measured = [m.angle for m in got]
        rospy.loginfo('final angle %.2f deg (truth %.2f deg), peak truth %.2f deg', math.degrees(measured[-1]),
                      math.degrees(truth[-1]), grasp['peak_angle_deg'])
        self.assertAlmostEqual(measured[-1], truth[-1], delta=rospy.get_param('~angle_tolerance'))
        self.assertTrue(all(m.state == RotationState.NO_CONTACT for m in got[:3]))
        detected = next(i for i, m in enumerate(got) if m.state == RotationState.ROTATING)
        self.assertLessEqual(abs(detected - onset), rospy.get_param('~onset_tolerance'))
        self.assertTrue(got[detected].onset_stamp.to_sec() > 0)
        first_unstable = next(i for i, m in enumerate(got) if m.unstable)
        true_unstable = next(i for i, a in enumerate(truth) if abs(a) >= math.radians(5))
        self.assertLessEqual(abs(first_unstable - true_unstable), rospy.get_param('~onset_tolerance'))
        self.assertTrue(all(m.unstable for m in got[first_unstable:]), 'unstable is latched')
        self.assertGreater(got[-1].contact_markers, 0)


if __name__ == '__main__':
    rostest.rosrun('rotation_detector', 'detector_bag', DetectorBagTest)
