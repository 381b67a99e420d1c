#!/usr/bin/env python3
"""Bad sources for the standalone GelSight driver node.

Replayed sources that cannot be read, and bad parameters, end the node with a non-zero status and a message
that names them. Live sources that are missing or go away are retried with backoff, reported on
/diagnostics, and stream again once they are back. Nothing empty or corrupt is ever published.
"""
import os
import sys
import tempfile
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticStatus
from tactile_regrasp_common.testing import free_port, wait_for

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gelsight_test_tools import Node, Recorder  # noqa: E402
from mjpeg_server import MjpegServer  # noqa: E402


class BadSourcesTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('bad_sources_check')
        cls.tmp = tempfile.mkdtemp(prefix='gelsight_bad_')

    def assert_fatal(self, name, params, *words):
        node = Node(name, params)
        code = node.wait(30.0)
        out = node.output()
        if code is None:
            node.interrupt()
        self.assertIsNotNone(code, 'the node kept running on %s:\n%s' % (params, out))
        self.assertNotEqual(code, 0, 'the node exited 0 on %s:\n%s' % (params, out))
        for word in words:
            self.assertIn(word, out, 'the error does not name %r:\n%s' % (word, out))

    def test_missing_file_is_fatal_and_named(self):
        path = os.path.join(self.tmp, 'no_such_recording.avi')
        self.assert_fatal('missing_file', {'source': path}, path, 'No such file')

    def test_corrupt_file_is_fatal_and_named(self):
        path = os.path.join(self.tmp, 'corrupt.avi')
        with open(path, 'wb') as f:
            f.write(b'RIFF\x00\x10\x00\x00AVI LIST' + os.urandom(4000))
        self.assert_fatal('corrupt_file', {'source': path}, path)

    def test_empty_folder_is_fatal_and_named(self):
        folder = tempfile.mkdtemp(prefix='empty_', dir=self.tmp)
        self.assert_fatal('empty_folder', {'source': folder}, folder, 'no image files')

    def test_bad_parameters_are_fatal_and_named(self):
        self.assert_fatal('bad_crop', {'source': '/dev/video0', 'crop': 0.6}, '~crop', '[0, 0.45]')
        self.assert_fatal('bad_size', {'source': '/dev/video0', 'width': 320, 'height': 0}, 'both')
        self.assert_fatal('bad_fps', {'source': '/dev/video0', 'fps': -5.0}, '~fps')

    def test_missing_camera_is_retried_and_reported(self):
        device = '/dev/video_gelsight_missing'
        recorder = Recorder('/missing_camera')
        node = Node('missing_camera', {'source': device, 'retry_min': 0.2, 'retry_max': 1.0})
        try:
            errors = wait_for(lambda: [s for s in recorder.statuses(device, 'GelSight source')
                                       if s.level == DiagnosticStatus.ERROR and device in s.message], 10.0)
            self.assertTrue(errors, 'no diagnostics error naming %s' % device)
            self.assertIsNone(node.proc.poll(), 'the node gave up on a missing camera:\n' + node.output())
            self.assertEqual(recorder.count(), 0)
            out = node.output()
            self.assertIn('Cannot open GelSight camera \'%s\'' % device, out)
            self.assertIn('Retrying', out)
        finally:
            code = node.interrupt()
            recorder.close()
        self.assertEqual(code, 0, 'no clean exit on SIGINT:\n' + node.output())

    def test_stream_that_goes_away_is_reconnected(self):
        port = free_port()
        url = 'http://127.0.0.1:%d/stream.mjpg' % port
        server = MjpegServer(port, fps=30.0)
        recorder = Recorder('/stream')
        node = Node('stream', {'source': url, 'retry_min': 0.2, 'retry_max': 1.0, 'crop': 0.0,
                               'open_timeout': 2.0, 'read_timeout': 1.0})
        try:
            # Server not up yet: retried, reported, nothing published.
            self.assertTrue(wait_for(lambda: [s for s in recorder.statuses(url, 'GelSight source')
                                              if s.level == DiagnosticStatus.ERROR], 10.0),
                            'no diagnostics error while the stream is down')
            self.assertEqual(recorder.count(), 0)

            server.start()
            self.assertTrue(wait_for(lambda: recorder.count() >= 15, 20.0),
                            'no frames after the stream came up:\n' + node.output())

            server.stop()
            stopped = time.monotonic()
            self.assertTrue(wait_for(lambda: 'stopped delivering frames' in node.output(), 10.0),
                            'the loss of the stream was not reported:\n' + node.output())
            time.sleep(1.0)
            before = recorder.count()
            self.assertTrue(wait_for(lambda: any(s.level == DiagnosticStatus.ERROR
                                                 for s in recorder.statuses(url, 'GelSight source')[-3:]), 10.0))

            server.start()
            self.assertTrue(wait_for(lambda: recorder.count() >= before + 15, 20.0),
                            'no frames after the stream came back:\n' + node.output())
            rospy.loginfo('stream: %d frames before the outage, %d after; outage noticed within %.1f s',
                          before, recorder.count() - before, time.monotonic() - stopped)
            for msg in recorder.images:
                self.assertEqual((msg.width, msg.height, msg.encoding), (320, 240, 'bgr8'))
                self.assertEqual(len(msg.data), 320 * 240 * 3)
        finally:
            server.stop()
            code = node.interrupt()
            recorder.close()
        self.assertEqual(code, 0, 'no clean exit on SIGINT:\n' + node.output())
        # Info lines reach the log file when the node exits (stdout is buffered when it is a file).
        self.assertIn('is back', node.output())


if __name__ == '__main__':
    rostest.rosrun('gelsight_driver', 'bad_sources', BadSourcesTest)
