"""Regrasp policies: the paper's step rule exactly, the secant policy's steps, and properties over random objects."""
import math
import unittest

import numpy as np

from regrasp_actions.policy import PaperPolicy, SecantPolicy, make_policy

THRESHOLD = math.radians(5.0)
DEG = math.pi / 180.0


class PaperPolicyTest(unittest.TestCase):

    def test_first_grasp_is_the_centre(self):
        self.assertEqual(PaperPolicy(0.3).first_offset(), 0.0)
        self.assertEqual(SecantPolicy(0.3).first_offset(), 0.0)

    def test_steps_0p4L_then_L_over_6_halved_at_each_flip(self):
        p = PaperPolicy(0.3, margin=0.015)
        self.assertAlmostEqual(p.next_offset(0.0, 10 * DEG), 0.12)            # 0.4 L towards the centre of gravity
        self.assertAlmostEqual(p.next_offset(0.12, -8 * DEG), 0.12 - 0.025)   # flip: back by (L/6) / 2
        self.assertAlmostEqual(p.next_offset(0.095, -7 * DEG), 0.07)          # no flip: same size, same way
        self.assertAlmostEqual(p.next_offset(0.07, 6 * DEG), 0.07 + 0.0125)   # flip again: halved again
        self.assertEqual([a.rule for a in p.history], ['first', 'paper_flip', 'paper', 'paper_flip'])

    def test_later_steps_are_L_over_6_without_flips(self):
        p = PaperPolicy(1.2, margin=0.0)
        self.assertAlmostEqual(p.next_offset(0.3, -30 * DEG), 0.3 - 0.48)
        self.assertAlmostEqual(p.next_offset(-0.18, -20 * DEG), -0.38)
        self.assertAlmostEqual(p.next_offset(-0.38, -20 * DEG), -0.58)
        self.assertEqual(p.next_offset(-0.58, -20 * DEG), -0.6)              # clamped to the end

    def test_halve_from_last_goes_back_to_the_midpoint(self):
        p = PaperPolicy(0.3, halve_from='last')
        self.assertAlmostEqual(p.next_offset(0.0, 10 * DEG), 0.12)
        self.assertAlmostEqual(p.next_offset(0.12, -8 * DEG), 0.06)
        # The same halved step would land on the rejected centre: the step is halved once more.
        self.assertAlmostEqual(p.next_offset(0.06, -8 * DEG), 0.03)

    def test_gives_up_when_the_centre_of_gravity_is_beyond_the_end(self):
        p = PaperPolicy(0.2, margin=0.02)                                     # allowed range +-0.08 = 0.4 L
        self.assertAlmostEqual(p.next_offset(0.0, 10 * DEG), 0.08)
        self.assertIsNone(p.next_offset(0.08, 10 * DEG))
        self.assertEqual(p.history[-1].rule, 'exhausted')


class SecantPolicyTest(unittest.TestCase):

    def test_linear_angles_hit_the_centre_of_gravity_by_regula_falsi(self):
        k, cog = 3.0, 0.07
        p = SecantPolicy(0.3, prior_slope=None)
        s1 = p.next_offset(0.0, k * cog)
        self.assertAlmostEqual(s1, 0.12)                                      # the paper's first step
        self.assertAlmostEqual(p.next_offset(s1, k * (cog - s1)), cog, places=9)
        self.assertEqual(p.history[-1].rule, 'regula_falsi')

    def test_model_based_first_step_uses_the_prior_slope(self):
        p = SecantPolicy(0.3, prior_slope=3.0)
        self.assertAlmostEqual(p.next_offset(0.0, 0.21), 0.07)
        self.assertEqual(p.history[-1].rule, 'model')
        # A saturated first angle says nothing about the distance: halfway to the end (or, without censored
        # bisection, the paper's 0.4 L).
        q = SecantPolicy(0.3, prior_slope=3.0)
        self.assertAlmostEqual(q.next_offset(0.0, -0.1, saturated=True), -0.0675)
        self.assertEqual(q.history[-1].rule, 'end_bisection')
        q = SecantPolicy(0.3, prior_slope=3.0, censored_bisection=False)
        self.assertAlmostEqual(q.next_offset(0.0, -0.1, saturated=True), -0.12)
        self.assertEqual(q.history[-1].rule, 'first')

    def test_same_side_secant_extrapolates_with_a_capped_step(self):
        k, cog = 3.0, 0.07
        p = SecantPolicy(0.3, prior_slope=100.0)                              # far too steep: a short first step
        s1 = p.next_offset(0.0, k * cog)
        self.assertAlmostEqual(s1, 0.005)
        s2 = p.next_offset(s1, k * (cog - s1))
        self.assertEqual(p.history[-1].rule, 'secant')
        self.assertAlmostEqual(s2, s1 + 0.05)                                 # capped at max(3 x 5 mm, L/6)
        self.assertAlmostEqual(p.next_offset(s2, k * (cog - s2)), cog, places=9)

    def test_flat_or_wrong_slope_falls_back_to_the_paper_step(self):
        p = SecantPolicy(0.3, prior_slope=None)
        p.next_offset(0.0, 8 * DEG)
        self.assertAlmostEqual(p.next_offset(0.12, 9 * DEG), 0.135)           # larger further on: L/6, clamped
        self.assertEqual(p.history[-1].rule, 'paper')

    def test_saturated_angles_bisect_the_bracket(self):
        p = SecantPolicy(0.3, prior_slope=None, saturation_angle=20 * DEG)
        p.next_offset(0.0, 30 * DEG)
        s = p.next_offset(0.12, -25 * DEG)
        self.assertAlmostEqual(s, 0.06)
        self.assertEqual(p.history[-1].rule, 'bisection')

    def test_censored_angles_bisect_towards_the_end_of_the_object(self):
        # Lift stopped at the threshold: only the sign counts; the centre of gravity lies between the frontier
        # and the end (limit 0.15 - 0.015 = 0.135).
        p = SecantPolicy(0.3)
        self.assertAlmostEqual(p.next_offset(0.0, 5.5 * DEG, saturated=True), 0.0675)
        self.assertEqual(p.history[-1].rule, 'end_bisection')
        self.assertAlmostEqual(p.next_offset(0.0675, 5.3 * DEG, saturated=True), 0.10125)
        # A flip brackets it: bisection inside the bracket.
        self.assertAlmostEqual(p.next_offset(0.10125, -5.2 * DEG, saturated=True), 0.084375)
        self.assertEqual(p.history[-1].rule, 'bisection')
        # Towards the negative end too.
        q = SecantPolicy(0.3)
        self.assertAlmostEqual(q.next_offset(0.0, -5.5 * DEG, saturated=True), -0.0675)

    def test_censored_bisection_can_be_switched_off(self):
        p = SecantPolicy(0.3, censored_bisection=False)
        self.assertAlmostEqual(p.next_offset(0.0, 5.5 * DEG, saturated=True), 0.12)   # the paper's 0.4 L
        self.assertEqual(p.history[-1].rule, 'first')

    def test_illinois_keeps_moving_a_stale_end(self):
        # A strongly curved angle profile makes plain regula falsi creep from one side; Illinois speeds it up.
        def angle(s):
            return 0.3 * math.tanh(40.0 * (0.02 - s)) + 0.01 * (0.02 - s) / abs(0.02 - s)
        p = SecantPolicy(0.3, prior_slope=None, saturation_angle=math.pi)
        s = p.first_offset()
        seen = []
        for _ in range(8):
            if abs(s - 0.02) < 0.003:
                break
            s = p.next_offset(s, angle(s))
            seen.append(s)
        self.assertLess(abs(s - 0.02), 0.003, seen)
        self.assertLessEqual(len(seen), 6, seen)

    def test_stays_inside_the_bracket_and_never_repeats(self):
        p = SecantPolicy(0.3, prior_slope=None)
        p.next_offset(0.0, 10 * DEG)
        p.next_offset(0.12, -10 * DEG)
        s = p.next_offset(0.06, -10 * DEG)
        self.assertTrue(0.0 < s < 0.06)
        # Contradicting measurements (a positive angle on the + side of a negative one) still give a new offset.
        s2 = p.next_offset(s, -10 * DEG)
        self.assertTrue(0.0 < s2 < s)
        for a in p.history:
            self.assertGreaterEqual(abs(s2 - a.offset), p.repeat_tolerance)

    def test_gives_up_in_a_bracket_narrower_than_twice_the_tolerance(self):
        p = SecantPolicy(0.3, prior_slope=None, repeat_tolerance=0.002)
        p.next_offset(0.0, 10 * DEG)
        self.assertIsNone(p.next_offset(0.003, -10 * DEG))


class InterfaceTest(unittest.TestCase):

    def test_factory_and_bad_arguments(self):
        self.assertIsInstance(make_policy('paper', 0.2), PaperPolicy)
        self.assertIsInstance(make_policy('secant', 0.2, 0.01, prior_slope=None), SecantPolicy)
        with self.assertRaises(ValueError):
            make_policy('random', 0.2)
        with self.assertRaises(ValueError):
            make_policy('paper', 0.2, margin=0.1)
        with self.assertRaises(ValueError):
            make_policy('secant', -0.2)
        with self.assertRaises(ValueError):
            SecantPolicy(0.2).next_offset(0.0, 0.0)
        with self.assertRaises(ValueError):
            PaperPolicy(0.2).next_offset(float('nan'), 0.1)


def _angle_model(rng, kind):
    """(length, cog, tolerance, attempt(s) -> (stable, measured angle)) of one random object."""
    length = rng.uniform(0.15, 0.35)
    cog = rng.uniform(-0.4, 0.4) * length
    k = rng.uniform(0.7, 8.0)                    # rad/m: m g / k_gel for 0.07-0.8 kg
    sat = rng.uniform(8.0, 40.0) * DEG
    tol = rng.uniform(0.01, 0.03)                # the dead band: |c - s| < tol holds

    def attempt(s):
        d = cog - s
        if abs(d) < tol:
            return True, math.copysign(0.5 * THRESHOLD * abs(d) / tol, d)
        if kind == 'linear':
            a = k * abs(d)
        else:
            a = sat * math.tanh(k * abs(d) / sat)
        if kind == 'noisy':
            a = a * math.exp(rng.normal(0.0, 0.3)) + rng.normal(0.0, 1.0) * DEG
        return False, math.copysign(max(THRESHOLD, a), d)
    return length, cog, tol, attempt


class PropertyTest(unittest.TestCase):
    """Over random objects: reaches a stable grasp within 8 attempts, never leaves the object, never repeats."""

    CASES = 400
    BUDGET = 8

    def _check(self, name, kind, seed):
        rng = np.random.default_rng(seed)
        counts = []
        for case in range(self.CASES):
            length, cog, tol, attempt = _angle_model(rng, kind)
            margin = 0.015
            policy = make_policy(name, length, margin)
            s = policy.first_offset()
            for n in range(1, self.BUDGET + 1):
                self.assertLessEqual(abs(s), length / 2 - margin + 1e-12)
                stable, angle = attempt(s)
                if stable:
                    break
                rejected = [a.offset for a in policy.history] + [s]
                s = policy.next_offset(s, angle)
                self.assertIsNotNone(s, 'case %d (%s, %s): gave up, history %s' % (case, name, kind, policy.history))
                self.assertGreaterEqual(min(abs(s - r) for r in rejected), policy.repeat_tolerance - 1e-12)
            else:
                self.fail('case %d (%s, %s, L %.3f, cog %.3f, tol %.3f): no stable grasp in %d: %s'
                          % (case, name, kind, length, cog, tol, self.BUDGET, policy.history))
            counts.append(n)
        return np.array(counts)

    def test_secant_linear(self):
        self.assertLess(self._check('secant', 'linear', 1).mean(), 2.5)

    def test_secant_saturating(self):
        self.assertLess(self._check('secant', 'saturating', 2).mean(), 2.5)

    def test_secant_noisy(self):
        self.assertLess(self._check('secant', 'noisy', 3).mean(), 2.7)

    def test_paper_linear(self):
        self._check('paper', 'linear', 4)

    def test_paper_saturating(self):
        self._check('paper', 'saturating', 5)

    def test_paper_noisy(self):
        self._check('paper', 'noisy', 6)

    def test_secant_needs_fewer_grasps_than_the_paper(self):
        self.assertLess(self._check('secant', 'saturating', 7).mean(), self._check('paper', 'saturating', 7).mean())


if __name__ == '__main__':
    unittest.main()
