#!/usr/bin/env python3
"""Corrupt replayed sources through the standalone GelSight driver node (issue 12).

Every file is made here, under a temporary folder: JPEG folders with a truncated image and a cut image with an
end marker appended, MJPG videos truncated before the replay and while it plays, and a video deleted during a
looped replay. A frame that did not decode whole is never published (each published frame is compared with the
whole original, row by row); a rejected frame shows in /diagnostics as WARN; a source that ends early or vanishes
is logged as an ERROR naming the file and the frame counts, and /diagnostics says ERROR naming it.
"""
import os
import shutil
import sys
import tempfile
import unittest

import cv2
import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticStatus
from tactile_regrasp_common.testing import free_port, wait_for

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gelsight_test_tools import Node, Recorder  # noqa: E402
from mjpeg_server import MjpegServer  # noqa: E402

WIDTH, HEIGHT = 320, 240


def textured(i):
    """Noise on a gradient with the frame number: any missing or made-up part of a frame shows."""
    rng = np.random.RandomState(100 + i)
    img = rng.randint(40, 220, (HEIGHT, WIDTH, 3)).astype(np.uint8)
    cv2.putText(img, str(i), (40, 140), cv2.FONT_HERSHEY_SIMPLEX, 3, (255, 255, 255), 5)
    return img


def to_array(msg):
    return np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)


def worst_row(a, b):
    """The largest mean absolute difference of a row: a partly decoded frame has whole rows wrong."""
    return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean(axis=(1, 2)).max())


def grey_rows(img):
    """Rows that are one flat grey, as libjpeg fills what a truncated JPEG lacks."""
    return int(np.sum(np.all(img == img[:, :1, :], axis=(1, 2)) & (np.ptp(img, axis=(1, 2)) == 0)))


def write_mjpg(path, frames):
    writer = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*'MJPG'), 25.0, (WIDTH, HEIGHT))
    assert writer.isOpened(), 'OpenCV cannot write MJPG'
    for i in range(frames):
        writer.write(textured(i))
    writer.release()


def jpeg_frames(path):
    """(start, end) byte offsets of the JPEG of every frame of an MJPG AVI, and their whole decoded images."""
    data = open(path, 'rb').read()
    spans, images, pos = [], [], 0
    while True:
        start = data.find(b'\xff\xd8\xff', pos)
        if start < 0:
            break
        end = data.find(b'\xff\xd9', start) + 2
        spans.append((start, end))
        images.append(cv2.imdecode(np.frombuffer(data[start:end], np.uint8), cv2.IMREAD_COLOR))
        pos = end
    return spans, images


class CorruptSourcesTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        rospy.init_node('corrupt_sources_check')
        cls.tmp = tempfile.mkdtemp(prefix='gelsight_corrupt_')

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def start(self, name, source, **params):
        recorder = Recorder('/' + name)
        node = Node(name, dict({'source': source, 'crop': 0.0, 'width': 0, 'height': 0, 'wait_for_subscriber': True},
                               **params))
        return node, recorder

    def source_statuses(self, recorder, source, level):
        return [s for s in recorder.statuses(source, 'GelSight source') if s.level == level]

    def assert_whole(self, images, originals, name):
        """The published frames are, in order, whole copies of the first originals."""
        self.assertLessEqual(len(images), len(originals))
        for i, msg in enumerate(images):
            img = to_array(msg)
            self.assertEqual(img.shape, originals[i].shape)
            self.assertEqual(grey_rows(img), 0, '%s: frame %d has grey-filled rows' % (name, i))
            self.assertLess(worst_row(img, originals[i]), 4.0, '%s: frame %d is not whole' % (name, i))

    def finish(self, node, recorder):
        code = node.interrupt()
        recorder.close()
        self.assertEqual(code, 0, 'no clean exit on SIGINT:\n' + node.output())

    def test_folder_with_truncated_and_cut_jpegs(self):
        folder = os.path.join(self.tmp, 'jpegs')
        os.makedirs(folder)
        originals = []
        for i in range(6):
            path = os.path.join(folder, 'frame_%d.jpg' % i)
            cv2.imwrite(path, textured(i))
            data = open(path, 'rb').read()
            if i == 2:
                data = data[:len(data) // 2]  # truncated
            elif i == 4:
                data = data[:len(data) // 2] + b'\xff\xd9'  # cut, with an end marker appended
            else:
                originals.append(cv2.imread(path))
            open(path, 'wb').write(data)
        node, recorder = self.start('jpeg_folder', folder, fps=10.0)
        try:
            self.assertTrue(wait_for(lambda: self.source_statuses(recorder, folder, DiagnosticStatus.WARN) and
                                     'finished' in node.output() + ''.join(s.message for s in
                                                                           recorder.statuses(folder)), 20.0),
                            'no WARN diagnostics for the rejected frames:\n' + node.output())
            self.assertTrue(wait_for(lambda: recorder.count() >= 4, 5.0))
            self.assertEqual(recorder.count(), 4, 'corrupt frames were published:\n' + node.output())
            self.assert_whole(recorder.images, originals, folder)
            warned = self.source_statuses(recorder, folder, DiagnosticStatus.WARN)
            self.assertTrue(any('2 frames rejected' in s.message and 'frame_4.jpg' in s.message for s in warned),
                            [s.message for s in warned])
            out = node.output()
            self.assertIn('frame_2.jpg', out)
            self.assertIn('Premature end of JPEG file', out)
        finally:
            self.finish(node, recorder)

    def test_folder_with_black_and_wrong_size_images(self):
        folder = os.path.join(self.tmp, 'pngs')
        os.makedirs(folder)
        originals = []
        for i in range(5):
            img = textured(i)
            if i == 1:
                img = np.full_like(img, 2)  # all black: LEDs off
            elif i == 3:
                img = cv2.resize(img, (WIDTH // 2, HEIGHT))  # a stray image of another size
            else:
                originals.append(img)
            cv2.imwrite(os.path.join(folder, 'frame_%d.png' % i), img)
        node, recorder = self.start('png_folder', folder, fps=10.0)
        try:
            self.assertTrue(wait_for(lambda: any('finished' in s.message for s in recorder.statuses(folder)), 20.0),
                            node.output())
            self.assertEqual(recorder.count(), 3, 'black or wrong-size frames were published:\n' + node.output())
            self.assert_whole(recorder.images, originals, folder)
            warned = [s.message for s in self.source_statuses(recorder, folder, DiagnosticStatus.WARN)]
            self.assertTrue(any('2 frames rejected' in m and 'wrong size' in m for m in warned), warned)
            self.assertIn('all-black', node.output())
        finally:
            self.finish(node, recorder)

    def test_video_truncated_before_the_replay(self):
        whole = os.path.join(self.tmp, 'whole.avi')
        write_mjpg(whole, 40)
        spans, originals = jpeg_frames(whole)
        self.assertEqual(len(spans), 40)
        path = os.path.join(self.tmp, 'truncated.avi')
        start, end = spans[25]
        open(path, 'wb').write(open(whole, 'rb').read()[:(start + end) // 2])
        node, recorder = self.start('truncated_video', path, fps=40.0)
        try:
            self.assertTrue(wait_for(lambda: self.source_statuses(recorder, path, DiagnosticStatus.ERROR), 20.0),
                            'no ERROR diagnostics for the truncated video:\n' + node.output())
            errors = self.source_statuses(recorder, path, DiagnosticStatus.ERROR)
            self.assertTrue(any(path in s.message and '25 of the 40' in s.message for s in errors),
                            [s.message for s in errors])
            self.assertEqual(recorder.count(), 25, node.output())
            self.assert_whole(recorder.images, originals, path)
            self.assertTrue(wait_for(lambda: '[ERROR]' in node.output(), 5.0), node.output())
            self.assertIn(path, node.output())
            self.assertIn('25 of the 40 frames', node.output())
        finally:
            self.finish(node, recorder)

    def test_video_truncated_while_it_plays(self):
        path = os.path.join(self.tmp, 'playing.avi')
        write_mjpg(path, 60)
        spans, originals = jpeg_frames(path)
        node, recorder = self.start('playing_video', path, fps=20.0)
        try:
            self.assertTrue(wait_for(lambda: recorder.count() >= 10, 20.0), node.output())
            start, end = spans[40]
            os.truncate(path, (start + end) // 2)
            self.assertTrue(wait_for(lambda: self.source_statuses(recorder, path, DiagnosticStatus.ERROR), 20.0),
                            'no ERROR diagnostics for the video truncated while it played:\n' + node.output())
            errors = self.source_statuses(recorder, path, DiagnosticStatus.ERROR)
            self.assertTrue(any(path in s.message and '40 of the 60' in s.message for s in errors),
                            [s.message for s in errors])
            self.assertEqual(recorder.count(), 40, node.output())
            self.assert_whole(recorder.images, originals, path)
            self.assertIn('40 of the 60 frames', node.output())
        finally:
            self.finish(node, recorder)

    def test_video_deleted_during_a_looped_replay(self):
        path = os.path.join(self.tmp, 'looped.avi')
        write_mjpg(path, 20)
        spare = path + '.spare'
        shutil.copy(path, spare)
        node, recorder = self.start('looped_video', path, fps=40.0, loop=True, retry_min=0.2, retry_max=0.5)
        try:
            self.assertTrue(wait_for(lambda: recorder.count() >= 25, 20.0), node.output())
            os.remove(path)
            self.assertTrue(wait_for(lambda: self.source_statuses(recorder, path, DiagnosticStatus.ERROR), 10.0),
                            'no ERROR diagnostics for the vanished video:\n' + node.output())
            errors = self.source_statuses(recorder, path, DiagnosticStatus.ERROR)
            self.assertTrue(any(path in s.message and 'No such file' in s.message for s in errors),
                            [s.message for s in errors])
            self.assertIsNone(node.proc.poll(), 'the node died:\n' + node.output())
            self.assertTrue(wait_for(lambda: '[ERROR]' in node.output(), 5.0), node.output())
            self.assertIn(path, node.output())
            # Back again: the replay goes on.
            before = recorder.count()
            shutil.copy(spare, path)
            self.assertTrue(wait_for(lambda: recorder.count() >= before + 20, 20.0),
                            'the replay did not resume:\n' + node.output())
        finally:
            self.finish(node, recorder)
        self.assertIn('is back', node.output())

    def test_stream_with_truncated_frames(self):
        port = free_port()
        url = 'http://127.0.0.1:%d/stream.mjpg' % port
        # Flat grey 150 with a dark disc: a truncated frame decoded anyway has its lower part made up.
        server = MjpegServer(port, fps=30.0, size=(320, 240), corrupt_every=5)
        server.start()
        node, recorder = self.start('flaky_stream', url, wait_for_subscriber=False)
        try:
            self.assertTrue(wait_for(lambda: recorder.count() >= 40, 20.0), node.output())
            for i, msg in enumerate(list(recorder.images)):
                bottom = to_array(msg)[HEIGHT * 3 // 4:]
                self.assertLess(float(np.abs(bottom.astype(np.int16) - 150).mean()), 3.0,
                                'stream frame %d is not whole' % i)
            self.assertTrue(wait_for(lambda: [s for s in self.source_statuses(recorder, url, DiagnosticStatus.WARN)
                                              if 'frames rejected' in s.message and 'JPEG' in s.message], 10.0),
                            [s.message for s in recorder.statuses(url, 'GelSight source')][-3:])
        finally:
            server.stop()
            self.finish(node, recorder)


if __name__ == '__main__':
    rostest.rosrun('gelsight_driver', 'corrupt_sources', CorruptSourcesTest)
