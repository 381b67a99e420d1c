"""Observability: the bound on the object's angle in a frame, and what a rigid registration of the contact map
reads, on imprints whose answer is known."""
import math
import unittest
from dataclasses import replace

from tactile_sim.episode import Scenario
from tactile_sim.observability import angle_bound, registered_turn, still_and_peak
from tactile_sim.renderer import Contact, GelState


def scenario(shape, half_length, half_width, texture_seed=5):
    return Scenario(sensor='mini', seed=3, contact=Contact(center=(160.0, 120.0), half_length=half_length,
                                                           half_width=half_width, shape=shape, axis_angle=0.3,
                                                           texture_seed=texture_seed))


PRESSED = GelState(time=1.0, press=1.0, load=0.5, phase='hold')


class AngleBound(unittest.TestCase):

    def test_a_flat_face_pins_its_angle_down(self):
        bound = angle_bound(scenario('rect', 60, 30), PRESSED)
        self.assertGreater(bound, 0.0)
        self.assertLess(bound, 0.05)

    def test_nothing_pressed_holds_no_angle(self):
        self.assertEqual(angle_bound(scenario('rect', 60, 30), replace(PRESSED, press=0.0)), float('inf'))

    def test_a_round_dent_holds_its_angle_in_its_grain(self):
        # A circle's outline says nothing of its turn: what the frame holds is the grain on it.
        s = scenario('ellipse', 30, 30)
        with_grain, without = angle_bound(s, PRESSED), angle_bound(s, PRESSED, texture=False)
        self.assertLess(with_grain, 1.0)
        self.assertGreater(without, 3.0 * with_grain)


class RegisteredTurn(unittest.TestCase):

    def turned(self, angle_deg, slip_deg=0.0):
        a = math.radians(angle_deg)
        return replace(PRESSED, object_angle=a, gel_angle=a - math.radians(slip_deg))

    def test_a_flat_face_turning_reads_its_turn(self):
        s = scenario('rect', 60, 30)
        self.assertAlmostEqual(registered_turn(s, PRESSED, self.turned(6.0), dots=False), 6.0, delta=0.5)

    def test_a_round_dent_turning_under_fixed_lights_reads_far_less_than_its_turn(self):
        # Its shading does not turn with it: the turn is in the grain alone, and the map of the largest colour
        # change, smoothed over 0.3 spacings, keeps little of it.
        s = scenario('ellipse', 30, 30)
        self.assertLess(abs(registered_turn(s, PRESSED, self.turned(10.0, slip_deg=6.0))), 5.0)


class StillAndPeak(unittest.TestCase):

    def test_the_last_pressed_frame_before_the_turn_and_the_largest_turn(self):
        states = [replace(PRESSED, press=p, object_angle=math.radians(a))
                  for p, a in [(0.5, 0), (1, 0), (1, 0.1), (1, 0.6), (1, 3.0), (1, 2.0)]]
        self.assertEqual(still_and_peak(states), (2, 4))
        self.assertEqual(still_and_peak(states[:3]), (None, None))
