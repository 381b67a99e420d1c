"""policy_benchmark's informed search: the stable band it measures, and its row (no ROS)."""
import importlib.machinery
import importlib.util
import os
import types
import unittest

import numpy as np

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'scripts', 'policy_benchmark')


def _load():
    loader = importlib.machinery.SourceFileLoader('policy_benchmark', SCRIPT)
    module = importlib.util.module_from_spec(importlib.util.spec_from_loader('policy_benchmark', loader))
    loader.exec_module(module)
    return module


class InformedSearchTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.bench = _load()
        cls.physics = cls.bench._physics()
        if cls.physics is None:
            raise unittest.SkipTest('tactile_sim is not importable')

    def test_band_edges_hold_and_past_them_the_side_is_right(self):
        rng = np.random.default_rng(3)
        checked = 0
        for _ in range(6):
            case = self.bench.Case(rng, 'sim', self.physics)
            limit = case.length / 2 - 0.015
            band = case.stable_band(limit)
            self.assertIsNotNone(band)
            a, b = band
            self.assertGreater(a, 0.0)
            self.assertGreater(b, 0.0)
            self.assertTrue(case.attempt(case.cog - a)[0])
            self.assertTrue(case.attempt(case.cog + b)[0])
            for s, side in ((case.cog - a - 0.004, 1.0), (case.cog + b + 0.004, -1.0)):
                if abs(s) <= limit:
                    stable, angle = case.attempt(s)
                    self.assertFalse(stable)
                    self.assertEqual(np.sign(angle), side)   # axis-signed: towards the centre of gravity
                    checked += 1
        self.assertGreater(checked, 3)

    def test_informed_row_holds_every_object_and_counts_narrow_bands(self):
        args = types.SimpleNamespace(bound=12, seed=2, latency=(0.03, 0.07), lift_speed=0.02, stop_time=0.1,
                                     margin=0.015, budget=8)
        model, policy, cases, success, mean, regrasped, p95, worst, _, note = self.bench.informed_row(
            'sim', self.physics, args)
        self.assertEqual((model, policy, cases), ('sim', 'informed', 12))
        self.assertEqual(success, 100.0)
        self.assertTrue(1.0 <= mean <= worst <= args.budget)
        self.assertIn('7 bands < 0.8 L', note)


if __name__ == '__main__':
    unittest.main()
