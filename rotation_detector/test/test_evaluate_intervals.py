#!/usr/bin/env python3
"""The intervals scripts/evaluate prints beside its figures: Wilson's score interval, and the bootstrap over
grasps that keeps a grasp's frames together; and the phenomena it tags grasps with."""
import importlib.machinery
import importlib.util
import os
import unittest

import numpy as np

HERE = os.path.dirname(os.path.realpath(__file__))


def load_evaluate():
    path = os.path.join(HERE, '..', 'scripts', 'evaluate')
    loader = importlib.machinery.SourceFileLoader('rotation_detector_evaluate', path)
    spec = importlib.util.spec_from_loader(loader.name, loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


evaluate = load_evaluate()


class Wilson(unittest.TestCase):
    def test_published_values(self):
        # 95%: 0 of 10 -> 0 to 0.2775; 5 of 10 -> 0.2366 to 0.7634 (Wilson 1927; Newcombe 1998, table I).
        lo, hi = evaluate.wilson(0, 10)
        self.assertAlmostEqual(lo, 0.0, places=4)
        self.assertAlmostEqual(hi, 0.2775, places=4)
        lo, hi = evaluate.wilson(5, 10)
        self.assertAlmostEqual(lo, 0.2366, places=4)
        self.assertAlmostEqual(hi, 0.7634, places=4)

    def test_a_share_of_all_is_not_certain(self):
        lo, hi = evaluate.wilson(200, 200)
        self.assertEqual(hi, 1.0)
        self.assertLess(lo, 0.99)
        self.assertGreater(lo, 0.97)

    def test_no_grasps_is_no_interval(self):
        self.assertTrue(all(np.isnan(v) for v in evaluate.wilson(0, 0)))


class BootstrapOverGrasps(unittest.TestCase):
    def test_identical_grasps_have_no_spread(self):
        lo, hi = evaluate.bootstrap_mean([[1.0, 3.0]] * 20)
        self.assertAlmostEqual(lo, 2.0)
        self.assertAlmostEqual(hi, 2.0)

    def test_width_of_independent_grasps(self):
        # 400 grasps of one value each, standard deviation 1: the mean's 95% interval is about +-1.96 / 20.
        values = np.random.default_rng(3).normal(1.0, 1.0, 400)
        lo, hi = evaluate.bootstrap_mean([[v] for v in values])
        self.assertLess(lo, values.mean())
        self.assertGreater(hi, values.mean())
        self.assertAlmostEqual(hi - lo, 2 * 1.96 / 20, delta=0.04)

    def test_frames_of_a_grasp_stay_together(self):
        # Ten grasps of 50 frames, each grasp's frames alike: the spread is that of ten values, not of 500.
        grasp_means = np.random.default_rng(4).normal(0.0, 1.0, 10)
        lo, hi = evaluate.bootstrap_mean([[m] * 50 for m in grasp_means])
        self.assertGreater(hi - lo, 0.6)

    def test_weighted_by_frames(self):
        # 50 grasps of 99 frames at 0 and 50 of one frame at 100: the mean over the frames is 1 (the mean of the
        # grasps' means would be 50).
        lo, hi = evaluate.bootstrap_mean([[0.0] * 99] * 50 + [[100.0]] * 50)
        self.assertLess(lo, 1.0)
        self.assertGreater(hi, 1.0)
        self.assertLess(hi, 1.5)

    def test_no_values_is_no_interval(self):
        self.assertTrue(all(np.isnan(v) for v in evaluate.bootstrap_mean([[], []])))


class Phenomena(unittest.TestCase):
    @staticmethod
    def grasp(shape, half_length, half_width):
        contact = {'shape': shape, 'center': [160.0, 120.0], 'half_length': half_length, 'half_width': half_width}
        return {'scenario': {'contact': contact}, 'height': 240, 'sensor': 'mini', 'label': 'rotational',
                'angles': [0.0, 0.2], 'markers_inside': 2}

    def test_a_round_contact_is_an_ellipse_of_near_equal_axes(self):
        self.assertIn('round_contact', evaluate.phenomena(self.grasp('ellipse', 33.0, 35.0)))
        self.assertIn('round_contact', evaluate.phenomena(self.grasp('ellipse', 38.0, 33.0)))
        self.assertNotIn('round_contact', evaluate.phenomena(self.grasp('ellipse', 40.0, 33.0)))
        self.assertNotIn('round_contact', evaluate.phenomena(self.grasp('rect', 30.0, 30.0)))


if __name__ == '__main__':
    unittest.main()
