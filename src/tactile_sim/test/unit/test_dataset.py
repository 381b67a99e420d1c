"""Grasp episodes and labelled datasets: labels follow the truth, bags hold every frame."""
import json
import math
import os
import shutil
import tempfile
import unittest
from dataclasses import replace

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

    def test_a_recording_that_starts_in_contact(self):
        t = episode.Timeline(pre_touch=0.4, approach=0.5)
        self.assertEqual(t.at(0.1), ('pre_touch', 1.0, 0.0))
        self.assertEqual(t.at(0.5)[0], 'no_contact')
        self.assertAlmostEqual(t.duration(), episode.Timeline(approach=0.5).duration() + 0.4)
        scenario = episode.sample_scenario(np.random.default_rng(5), 'mini', 'rotational')
        scenario.timeline.pre_touch = 0.4
        gels, states = episode._physics_only(scenario)
        pre = [g for g in gels if g.phase == 'pre_touch']
        self.assertEqual(len(pre), 10)  # 0.4 s at 25 fps
        # Pressed, nothing turning or loaded; then free before the grasp; and the grasp still turns the object.
        self.assertTrue(all(g.press == 1.0 and g.object_angle == 0.0 and g.load == 0.0 for g in pre))
        self.assertEqual(gels[len(pre)].phase, 'no_contact')
        self.assertEqual(episode.label(gels, states)['label'], 'rotational')

    def test_the_harder_set_draws_its_phenomena_apart(self):
        plain = episode.sample_scenario(np.random.default_rng(7), 'mini', None)
        seen = set()
        for k in range(40):
            harder = (np.random.default_rng([k, 16]), np.random.default_rng([k, 16, 2]))
            scenario = episode.sample_scenario(np.random.default_rng(7), 'mini', None, harder=harder)
            seen.update(scenario.harder)
            # Everything else is drawn as in the default set.
            self.assertEqual(scenario.obj, plain.obj)
            self.assertEqual(scenario.offset, plain.offset)
            spacing = scenario.sensor_config().grid_spacing()
            c = scenario.contact
            if 'few_markers' in scenario.harder:
                self.assertLessEqual(c.half_length, 1.3 * spacing)
                self.assertLessEqual(c.half_width, 0.9 * spacing)
            else:
                self.assertEqual(replace(c, sweep_shift=(0.0, 0.0), adhesion=0.0), plain.contact)
            self.assertEqual(scenario.timeline.pre_touch > 0, 'start_in_contact' in scenario.harder)
            self.assertEqual(c.sweep_shift != (0.0, 0.0), 'moving_outline' in scenario.harder)
            self.assertLessEqual(math.hypot(*c.sweep_shift), 1.5 * spacing)
            self.assertEqual(0.2 <= c.adhesion <= 0.7, 'rim_adhesion' in scenario.harder)
        self.assertEqual(seen, set(episode.HARDER))
        self.assertEqual(plain.harder, [])
        # The phenomena added since draw from the second stream: whatever it draws, the first ones stay as they were.
        first = [episode.sample_scenario(np.random.default_rng(7), 'mini', None,
                                         harder=(np.random.default_rng([3, 16]), np.random.default_rng([m, 16, 2])))
                 for m in range(6)]
        self.assertGreater(len({(s.contact.adhesion, s.contact.sweep_shift) for s in first}), 1)
        for one in first[1:]:
            self.assertEqual(one.timeline, first[0].timeline)
            self.assertEqual((one.contact.half_length, one.contact.half_width),
                             (first[0].contact.half_length, first[0].contact.half_width))

    def test_each_mini_gel_prints_its_own_grid(self):
        rng = np.random.default_rng(3)
        pitches, offsets = [], []
        for _ in range(12):
            scenario = episode.sample_scenario(rng, 'mini', None)
            config = scenario.sensor_config()
            pitches.append(config.grid_spacing())
            offsets.append(config.grid_offset)
            self.assertTrue(0.95 * 43.0 <= config.grid_spacing() <= 1.03 * 43.0)
            self.assertLessEqual(max(abs(v) for v in config.grid_offset), 0.5 * config.grid_spacing())
            config.validate()
        self.assertGreater(np.std(pitches), 0.2)
        self.assertGreater(np.std(offsets), 2.0)
        # The r15 keeps a grid fitted to its image.
        self.assertEqual(episode.sample_scenario(rng, 'r15', None).sensor_config().grid_offset, (0.0, 0.0))

    def test_the_outline_sweeps_over_the_lift(self):
        scenario = episode.sample_scenario(np.random.default_rng(5), 'mini', 'rotational')
        scenario.contact.sweep_shift = (10.0, 0.0)
        gels, _ = episode._physics_only(scenario)
        sweeps = [g.sweep for g in gels]
        self.assertTrue(all(g.sweep == 0.0 for g in gels if g.phase in ('no_contact', 'press', 'settle')))
        self.assertEqual(sweeps[-1], 1.0)
        self.assertTrue(all(b >= a for a, b in zip(sweeps, sweeps[1:])))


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

    def test_the_harder_set_lists_its_phenomena(self):
        labels = dataset.make_dataset(self.out, 6, seed=4, sensor='mini', workers=2, hard=True)
        self.assertTrue(labels['hard'])
        for g in labels['grasps']:
            self.assertTrue(set(g['harder']) <= set(episode.HARDER))
            self.assertGreaterEqual(g['markers_inside'], 0)
            if 'start_in_contact' in g['harder']:
                self.assertEqual(g['phases'][0], 'pre_touch')

    def test_same_seed_same_dataset(self):
        a = dataset.make_dataset(os.path.join(self.out, 'a'), 2, seed=9, sensor='mini', workers=1)
        b = dataset.make_dataset(os.path.join(self.out, 'b'), 2, seed=9, sensor='mini', workers=1)
        self.assertEqual([g['angles'] for g in a['grasps']], [g['angles'] for g in b['grasps']])


if __name__ == '__main__':
    unittest.main()
