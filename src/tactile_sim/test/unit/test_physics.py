"""Grasp physics: elastic twist, rotational slip, table contact, translational slip, bad input."""
import math
import unittest

from tactile_sim.physics import GelSpec, GraspPhysics, ObjectSpec


def lift_and_hold(physics, height=0.05, speed=0.03, hold=1.0, dt=0.01):
    """Lifts at `speed` to `height`, holds; returns the states after each step."""
    states, t = [], 0.0
    total = height / speed + hold
    while t < total:
        t += dt
        s = physics.step(min(height, speed * t), duration=dt)
        states.append((s.object_angle, s.gel_angle, s.rotating_slip, s.table_contact))
    return states, physics.state


class ElasticTwistTest(unittest.TestCase):

    def test_a_few_cm_off_turns_a_300_g_object_by_about_5_degrees(self):
        obj = ObjectSpec(mass=0.3, cog_offset=0.03, length=0.25)
        _, s = lift_and_hold(GraspPhysics(obj, GelSpec(), offset=0.0, force=30.0))
        self.assertAlmostEqual(math.degrees(s.object_angle), 5.0, delta=0.5)
        self.assertAlmostEqual(s.object_angle, s.gel_angle, places=9)
        self.assertFalse(s.rotating_slip)

    def test_angle_grows_with_the_distance_to_the_centre_of_gravity_and_has_its_sign(self):
        angles = []
        for offset in (0.03, 0.02, 0.01, -0.01):
            obj = ObjectSpec(mass=0.3, cog_offset=0.03)
            _, s = lift_and_hold(GraspPhysics(obj, GelSpec(), offset=offset, force=40.0))
            angles.append(s.object_angle)
        self.assertAlmostEqual(angles[0], 0.0, places=6)
        self.assertTrue(0 < angles[1] < angles[2] < angles[3], angles)
        obj = ObjectSpec(mass=0.3, cog_offset=-0.03)
        _, s = lift_and_hold(GraspPhysics(obj, GelSpec(), offset=0.0, force=40.0))
        self.assertLess(s.object_angle, 0.0)

    def test_no_rotation_before_the_object_leaves_the_table(self):
        obj = ObjectSpec(mass=0.5, cog_offset=0.08)
        p = GraspPhysics(obj, GelSpec(), offset=0.0, force=30.0)
        for _ in range(100):
            s = p.step(0.0, duration=0.01)
        self.assertEqual(s.object_angle, 0.0)
        self.assertEqual(s.gel_shear, 0.0)


class SlipTest(unittest.TestCase):

    def test_rotational_slip_saturates_the_gel_while_the_object_turns_on(self):
        obj = ObjectSpec(mass=0.6, cog_offset=0.06, length=0.3, friction=0.7)
        p = GraspPhysics(obj, GelSpec(), offset=-0.06, force=15.0)
        states, s = lift_and_hold(p, height=0.08, hold=1.5)
        self.assertTrue(any(st[2] for st in states), 'never slipped')
        saturated = GelSpec().kinetic_ratio * p.torque_limit() / GelSpec().torsional_stiffness
        self.assertGreater(s.object_angle, s.gel_angle + math.radians(3))
        self.assertLessEqual(max(abs(st[1]) for st in states), p.torque_limit() / GelSpec().torsional_stiffness + 1e-6)
        self.assertAlmostEqual(min(abs(st[1]) for st in states[-10:]), saturated, delta=math.radians(3))

    def test_the_table_stops_the_low_end(self):
        obj = ObjectSpec(mass=0.8, cog_offset=0.1, length=0.3, friction=1.5)
        p = GraspPhysics(obj, GelSpec(torsional_stiffness=0.3), offset=-0.1, force=60.0)
        states, s = lift_and_hold(p, height=0.02, hold=0.5)
        arm = obj.length / 2 + 0.1
        self.assertTrue(s.table_contact)
        self.assertAlmostEqual(s.object_angle, math.asin(0.02 / arm), places=6)

    def test_translational_slip_when_the_weight_beats_the_grip(self):
        obj = ObjectSpec(mass=0.8, cog_offset=0.0, friction=0.3)
        p = GraspPhysics(obj, GelSpec(), offset=0.0, force=8.0)
        _, s = lift_and_hold(p)
        self.assertGreater(s.slip_translation, 0.005)
        self.assertTrue(s.dropped)

    def test_a_firm_grip_only_shears_the_gel(self):
        obj = ObjectSpec(mass=0.3, friction=1.0)
        _, s = lift_and_hold(GraspPhysics(obj, GelSpec(shear_stiffness=2e4), offset=0.0, force=30.0))
        self.assertEqual(s.slip_translation, 0.0)
        self.assertAlmostEqual(s.gel_shear, 0.3 * 9.81 / 2e4, delta=1e-6)


class BadInputTest(unittest.TestCase):

    def test_each_bad_field_is_named(self):
        for kwargs, word in (({'shape': 'sphere'}, 'shape'), ({'length': 1.0}, 'length'), ({'mass': 0}, 'mass'),
                             ({'cog_offset': 0.2, 'length': 0.3}, 'cog_offset'), ({'friction': 5}, 'friction')):
            with self.assertRaises(ValueError) as ctx:
                GraspPhysics(ObjectSpec(**kwargs), GelSpec(), 0.0, 30.0)
            self.assertIn(word, str(ctx.exception))
        with self.assertRaises(ValueError):
            GraspPhysics(ObjectSpec(length=0.2), GelSpec(), 0.15, 30.0)
        with self.assertRaises(ValueError):
            GraspPhysics(ObjectSpec(), GelSpec(), 0.0, 0.0)
        with self.assertRaises(ValueError):
            GraspPhysics(ObjectSpec(), GelSpec(kinetic_ratio=0.0), 0.0, 30.0)


if __name__ == '__main__':
    unittest.main()
