"""Trapezoidal timing of joint paths: increasing times, rest at both ends, the requested peak speed."""
import unittest

import numpy as np

from regrasp_actions import trajectory as tr


class TimingTest(unittest.TestCase):

    def test_trapezoid_and_triangle(self):
        self.assertAlmostEqual(tr.trapezoid_duration(0.05, 0.02, 0.25), 0.05 / 0.02 + 0.02 / 0.25)
        self.assertAlmostEqual(tr.trapezoid_duration(0.001, 0.1, 0.25), 2 * (0.001 / 0.25) ** 0.5)
        for length, speed in ((0.05, 0.02), (0.001, 0.1)):
            total = tr.trapezoid_duration(length, speed, 0.25)
            self.assertAlmostEqual(tr.trapezoid_time(length, length, speed, 0.25), total)
            self.assertAlmostEqual(tr.trapezoid_time(0.0, length, speed, 0.25), 0.0)
            self.assertAlmostEqual(tr.trapezoid_time(length / 2, length, speed, 0.25), total / 2)

    def test_line_timing_is_strictly_increasing_and_rests_at_the_ends(self):
        path = [np.full(6, 0.01 * i) for i in range(26)]
        times, velocities = tr.line_timing(path, 0.05, 0.02, 0.25)
        self.assertEqual(times[0], 0.0)
        self.assertTrue(np.all(np.diff(times) > 0))
        np.testing.assert_allclose(velocities[0], 0.0)
        np.testing.assert_allclose(velocities[-1], 0.0)
        self.assertAlmostEqual(times[-1], 0.05 / 0.02 + 0.02 / 0.25)
        # Cruise: 0.25 rad per 0.05 m at 0.02 m/s is 0.1 rad/s.
        np.testing.assert_allclose(velocities[13], 0.1, rtol=1e-6)

    def test_zero_length_line_still_has_a_valid_time_axis(self):
        times, _ = tr.line_timing([np.zeros(6), np.zeros(6)], 0.0, 0.02, 0.25)
        self.assertEqual(list(times), [0.0, 0.05])

    def test_bad_input(self):
        with self.assertRaises(ValueError):
            tr.line_timing([np.zeros(6)], 0.1, 0.02, 0.25)
        with self.assertRaises(ValueError):
            tr.line_timing([np.zeros(6)] * 2, 0.1, 0.0, 0.25)

    def test_joint_timing(self):
        path, times, _ = tr.joint_timing(np.zeros(6), np.array([0.5, 0, 0, 0, 0, -1.0]), 0.5, 1.0)
        self.assertEqual(len(path), 21)
        np.testing.assert_allclose(path[-1], [0.5, 0, 0, 0, 0, -1.0])
        self.assertAlmostEqual(times[-1], 1.0 / 0.5 + 0.5 / 1.0)


if __name__ == '__main__':
    unittest.main()
