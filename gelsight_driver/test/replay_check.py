#!/usr/bin/env python3
"""Replays videos and image folders through the GelSight nodelet in a manager and checks what comes out."""
import os
import sys
import tempfile
import time
import unittest

import cv2
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticStatus
from tactile_regrasp_common.testing import wait_for

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gelsight_test_tools import Recorder, load_nodelet, make_video, unload_nodelet  # noqa: E402

# One real GelSight Mini recording with a clearly visible rotation (../shared/data/README.md).
REAL_VIDEO = 'gelsight_mini_wiggle/wooden_mat/exp_num_6/camera_2.avi'


def count_frames(path):
    capture = cv2.VideoCapture(path)
    n = 0
    while capture.read()[0]:
        n += 1
    return n, capture.get(cv2.CAP_PROP_FPS)


class ReplayTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('replay_check')
        cls.manager = rospy.get_param('~manager')
        cls.video = rospy.get_param('~video')
        cls.data_dir = rospy.get_param('~data_dir', '')

    def replay(self, ns, params, frames, rate, size):
        """Loads the nodelet in namespace ns and checks `frames` frames of `size` arrive at `rate` fps."""
        recorder = Recorder(ns)
        name = ns + '/gelsight_driver'
        # Every frame must be seen: the replay starts once our subscriber is connected.
        params = dict(params, wait_for_subscriber=True)
        self.assertTrue(load_nodelet(self.manager, name, params), 'the manager refused to load the nodelet')
        try:
            expected_seconds = frames / float(rate)
            self.assertTrue(wait_for(lambda: recorder.count() >= frames, expected_seconds * 2 + 15),
                            '%d of %d frames arrived on %s/image_raw' % (recorder.count(), frames, ns))
            # No frame more than the source has, once it has finished.
            time.sleep(1.0)
            images, infos, arrivals = recorder.images, recorder.infos, recorder.arrivals
            self.assertEqual(len(images), frames)
            for msg in images:
                self.assertEqual((msg.width, msg.height), size)
                self.assertEqual(msg.encoding, 'bgr8')
                self.assertEqual(msg.step, size[0] * 3)
                self.assertEqual(len(msg.data), msg.step * msg.height)
                self.assertEqual(msg.header.frame_id, params.get('frame_id', 'gelsight_optical_frame'))
            stamps = [m.header.stamp.to_sec() for m in images]
            self.assertTrue(all(b > a for a, b in zip(stamps, stamps[1:])), 'stamps must increase')
            stamp_rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
            arrival_rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
            rospy.loginfo('%s: %d frames, %.2f fps by stamp, %.2f fps by arrival (expected %.2f)',
                          ns, len(images), stamp_rate, arrival_rate, rate)
            self.assertAlmostEqual(stamp_rate, rate, delta=0.05 * rate)
            self.assertAlmostEqual(arrival_rate, rate, delta=0.10 * rate)
            self.assertEqual(len(infos), frames)
            self.assertEqual([i.header.stamp for i in infos], [m.header.stamp for m in images])
            self.assertEqual((infos[0].width, infos[0].height), size)
            # Diagnostics name the source; once the replay has ended they say so.
            source = params['source']
            self.assertTrue(wait_for(lambda: any('finished' in s.message
                                                 for s in recorder.statuses(source, 'GelSight source')), 5.0),
                            'no "finished" diagnostics for %s' % source)
            rate_status = recorder.statuses(source, 'image_raw topic status')
            self.assertTrue(rate_status, 'no topic status diagnostics for %s' % source)
            self.assertTrue(any(s.level == DiagnosticStatus.OK for s in rate_status),
                            'the rate was never reported OK: %s' % [s.message for s in rate_status])
        finally:
            self.assertTrue(unload_nodelet(self.manager, name))
            recorder.close()

    def test_synthetic_video_cropped_and_resized(self):
        self.replay('/synthetic', {'source': self.video, 'crop': 0.15, 'width': 320, 'height': 240},
                    frames=90, rate=30.0, size=(320, 240))

    def test_synthetic_video_native_size_other_rate_and_frame(self):
        self.replay('/native', {'source': self.video, 'crop': 0.0, 'width': 0, 'height': 0, 'fps': 45.0,
                                'frame_id': 'left_gel'},
                    frames=90, rate=45.0, size=(640, 480))

    def test_image_folder(self):
        folder = tempfile.mkdtemp(prefix='gelsight_frames_')
        make_video(folder, '--images', '--frames', 24, '--width', 320, '--height', 240)
        self.replay('/folder', {'source': folder, 'crop': 0.0, 'fps': 20.0}, frames=24, rate=20.0, size=(320, 240))

    def test_real_gelsight_mini_recording(self):
        path = os.path.join(self.data_dir, REAL_VIDEO)
        if not os.path.exists(path):
            self.skipTest('real GelSight data not found at %s (../shared/data absent): skipped' % path)
        frames, fps = count_frames(path)
        self.assertGreater(frames, 40)
        # The recordings are cropped to 320x240 already: no further crop.
        self.replay('/real', {'source': path, 'crop': 0.0}, frames=frames, rate=fps, size=(320, 240))


if __name__ == '__main__':
    rostest.rosrun('gelsight_driver', 'replay', ReplayTest)
