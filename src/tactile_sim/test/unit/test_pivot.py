"""The 'pivot' physics: the bar pivoting on its heavy end, lift-off at the spring's equilibrium, the stiffness sized
by the contact, creep past the limit surface, the drop, bad input, and `make_physics`."""
import math
import unittest

from tactile_sim.physics import GRAVITY, GelSpec, GraspPhysics, ObjectSpec, make_physics
from tactile_sim.pivot import REFERENCE_PATCH, PivotPhysics, polar_moment


def lift(physics, height=0.05, speed=0.02, hold=1.0, dt=0.005):
    """Lifts at ``speed`` to ``height`` and holds; the states (copied as tuples) after every step."""
    out, t = [], 0.0
    while t < height / speed + hold:
        t += dt
        s = physics.step(min(height, speed * t), duration=dt)
        out.append((s.lift, s.object_angle, s.gel_angle, s.table_contact, s.load_fraction, s.rotating_slip))
    return out, physics.state


class PivotTest(unittest.TestCase):

    def test_the_bar_pivots_on_its_heavy_end_then_hangs_at_the_springs_equilibrium(self):
        obj = ObjectSpec(length=0.3, height=0.02, mass=0.3, cog_offset=0.04, friction=1.2)
        p = PivotPhysics(obj, GelSpec(), offset=0.0, force=40.0)
        states, s = lift(p)
        pivoting = [st for st in states if st[3]]
        self.assertTrue(pivoting, 'never rested on its end')
        for z, theta, gel, _, load, _ in pivoting[1:]:
            # The angle is the table's: the heavy end's lower corner on the table.
            corner = 0.15 * math.sin(theta) - 0.01 * (1 - math.cos(theta))
            self.assertAlmostEqual(corner, z, delta=2e-6)
            self.assertAlmostEqual(theta, gel, places=9)        # sticking: the gel twists with the bar
            self.assertLess(load, 1.0)                            # the table carries part of the weight
        # Hanging free at k theta = m g d cos(theta).
        k = p.stiffness
        self.assertFalse(s.table_contact)
        self.assertAlmostEqual(k * s.gel_angle, 0.3 * GRAVITY * 0.04 * math.cos(s.object_angle), places=6)
        self.assertAlmostEqual(s.load_fraction, 1.0)

    def test_its_load_share_rises_as_the_spring_takes_the_torque(self):
        obj = ObjectSpec(length=0.3, height=0.02, mass=0.5, cog_offset=0.1, friction=1.5)
        states, _ = lift(PivotPhysics(obj, GelSpec(), offset=0.0, force=80.0), height=0.02)
        loads = [st[4] for st in states if st[3]]
        self.assertGreater(len(loads), 10)
        self.assertTrue(all(b >= a - 1e-9 for a, b in zip(loads, loads[1:])), loads)
        # At the start the grasp carries m g (a - d) / a of the weight (moments about the table end).
        self.assertAlmostEqual(loads[0], (0.15 - 0.1) / 0.15, delta=0.03)

    def test_the_centre_of_gravity_at_the_grasp_lifts_flat(self):
        obj = ObjectSpec(length=0.3, mass=0.4, cog_offset=0.05)
        _, s = lift(PivotPhysics(obj, GelSpec(), offset=0.05, force=30.0))
        self.assertAlmostEqual(s.object_angle, 0.0, places=9)
        self.assertFalse(s.table_contact)

    def test_sign_follows_the_side_of_the_centre_of_gravity(self):
        for cog, sign in ((0.05, 1.0), (-0.05, -1.0)):
            _, s = lift(PivotPhysics(ObjectSpec(mass=0.3, cog_offset=cog), GelSpec(), offset=0.0, force=40.0))
            self.assertEqual(math.copysign(1.0, s.object_angle), sign)

    def test_nothing_turns_on_the_table(self):
        p = PivotPhysics(ObjectSpec(mass=0.5, cog_offset=0.08), GelSpec(), offset=0.0, force=30.0)
        for _ in range(50):
            s = p.step(0.0, duration=0.01)
        self.assertEqual(s.object_angle, 0.0)
        self.assertEqual(s.load_fraction, 0.0)

    def test_stiffness_scales_with_the_contacts_polar_moment(self):
        gel = GelSpec(torsional_stiffness=1.2, pad_length=REFERENCE_PATCH[0], pad_height=REFERENCE_PATCH[1])
        full = PivotPhysics(ObjectSpec(height=0.03), gel, 0.0, 30.0)
        low = PivotPhysics(ObjectSpec(height=0.007), gel, 0.0, 30.0)
        self.assertAlmostEqual(full.stiffness, 1.2)
        self.assertAlmostEqual(low.stiffness / full.stiffness,
                               polar_moment(REFERENCE_PATCH[0], 0.007) / polar_moment(*REFERENCE_PATCH))
        self.assertLess(low.stiffness, 0.5 * full.stiffness)


class CreepTest(unittest.TestCase):

    def test_past_the_limit_surface_the_object_creeps_under_a_saturated_gel(self):
        obj = ObjectSpec(length=0.3, height=0.03, mass=0.8, cog_offset=0.1, friction=0.5)
        p = PivotPhysics(obj, GelSpec(), offset=0.0, force=20.0)
        states, s = lift(p, height=0.08, hold=2.0)
        self.assertTrue(any(st[5] for st in states), 'never slipped')
        self.assertGreater(s.slip_angle, math.radians(2))
        self.assertGreater(s.object_angle, s.gel_angle)
        # The gel never carries more than the static limit.
        self.assertLessEqual(max(abs(st[2]) for st in states) * p.stiffness, p.torque_limit() * (1 + 1e-6))

    def test_too_little_grip_drops_it(self):
        obj = ObjectSpec(length=0.2, mass=1.5, cog_offset=0.0, friction=0.3)
        _, s = lift(PivotPhysics(obj, GelSpec(), offset=0.0, force=2.0), hold=3.0)
        self.assertTrue(s.dropped)


class InputTest(unittest.TestCase):

    def test_bad_grasps_are_refused(self):
        with self.assertRaises(ValueError):
            PivotPhysics(ObjectSpec(length=0.2), GelSpec(), offset=0.2, force=30.0)
        with self.assertRaises(ValueError):
            PivotPhysics(ObjectSpec(), GelSpec(), offset=0.0, force=500.0)

    def test_make_physics_picks_the_model_by_name(self):
        self.assertIsInstance(make_physics('gel', ObjectSpec(), GelSpec(), 0.0, 30.0), GraspPhysics)
        self.assertIsInstance(make_physics('pivot', ObjectSpec(), GelSpec(), 0.0, 30.0), PivotPhysics)
        with self.assertRaisesRegex(ValueError, 'gel, pivot'):
            make_physics('rigid', ObjectSpec(), GelSpec(), 0.0, 30.0)


if __name__ == '__main__':
    unittest.main()
