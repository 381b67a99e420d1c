"""Grasp episodes and labelled datasets: labels follow the truth, bags hold every frame."""
import json
import math
import os
import shutil
import tempfile
import unittest

import numpy as np
import rosbag

from tactile_sim import dataset, episode


class EpisodeTest(unittest.TestCase):

    def test_each_kind_is_drawn_as_asked(self):
        rng = np.random.default_rng(11)
        for kind in episode.KINDS:
            for sensor in ('mini', 'r15'):
                scenario = episode.sample_scenario(rng, sensor, kind)
                gels, states = episode._physics_only(scenario)
                self.assertEqual(episode.label(gels, states)['label'], kind)

    def test_labels_from_the_truth(self):
        rng = np.random.default_rng(5)
        scenario = episode.sample_scenario(rng, 'mini', 'rotational')
        gels, states = episode._physics_only(scenario)
        result = episode.label(gels, states)
        angles = [abs(g.object_angle) for g in gels]
        self.assertGreaterEqual(max(angles), math.radians(5))
        onset = result['onset_frame']
        self.assertGreaterEqual(angles[onset], math.radians(0.5))
        self.assertTrue(all(a < math.radians(0.5) for a in angles[:onset]))
        # Nothing turns before the lift.
        self.assertTrue(all(g.object_angle == 0.0 for g in gels if g.phase in ('no_contact', 'press', 'settle')))

    def test_bad_kind(self):
        with self.assertRaises(ValueError):
            episode.sample_scenario(np.random.default_rng(0), 'mini', 'wobbly')


class DatasetTest(unittest.TestCase):

    def setUp(self):
        self.out = tempfile.mkdtemp(prefix='tactile_dataset_')

    def tearDown(self):
        shutil.rmtree(self.out, ignore_errors=True)

    def test_small_dataset_round_trip(self):
        labels = dataset.make_dataset(self.out, 4, seed=3, sensor='both', workers=2)
        with open(os.path.join(self.out, 'labels.json')) as f:
            self.assertEqual(json.load(f)['count'], 4)
        self.assertEqual([g['sensor'] for g in labels['grasps']], ['mini', 'r15', 'mini', 'r15'])
        for g in labels['grasps']:
            with rosbag.Bag(os.path.join(self.out, g['bag'])) as bag:
                images = [m for _, m, _ in bag.read_messages(topics=[dataset.IMAGE_TOPIC])]
                truths = [json.loads(m.data) for _, m, _ in bag.read_messages(topics=[dataset.TRUTH_TOPIC])]
            self.assertEqual(len(images), g['frames'])
            self.assertEqual(len(truths), g['frames'])
            self.assertEqual(len(g['angles']), g['frames'])
            self.assertEqual((images[0].width, images[0].height), (g['width'], g['height']))
            self.assertEqual(images[0].encoding, 'bgr8')
            self.assertEqual(len(images[0].data), g['width'] * g['height'] * 3)
            stamps = [m.header.stamp.to_sec() for m in images]
            self.assertAlmostEqual((stamps[-1] - stamps[0]) / (len(stamps) - 1), 1.0 / g['fps'], places=6)
            self.assertAlmostEqual(truths[-1]['object_angle'], g['angles'][-1], places=9)
            self.assertEqual(g['label'], g['drawn_as'])

    def test_same_seed_same_dataset(self):
        a = dataset.make_dataset(os.path.join(self.out, 'a'), 2, seed=9, sensor='mini', workers=1)
        b = dataset.make_dataset(os.path.join(self.out, 'b'), 2, seed=9, sensor='mini', workers=1)
        self.assertEqual([g['angles'] for g in a['grasps']], [g['angles'] for g in b['grasps']])


if __name__ == '__main__':
    unittest.main()
