"""The WSG50 gripper model (tactile_sim.wsg50), without ROS, on simulated time."""
import math
import unittest

from tactile_sim import wsg50

DT = 0.001


def run_until_done(gripper, cmd, timeout=30.0, dt=DT):
    """Step until `cmd` is done; the simulated time it took."""
    start = gripper.time
    while not cmd.done:
        if gripper.time - start > timeout:
            raise AssertionError('%r not done after %.1f s simulated' % (cmd, timeout))
        gripper.step(dt)
    return gripper.time - start


class MoveTimingTest(unittest.TestCase):

    def test_trapezoid_duration(self):
        g = wsg50.Wsg50(width=110.0)
        cmd = g.move(50.0, 100.0)
        self.assertFalse(cmd.done)
        self.assertTrue(g.moving)
        self.assertEqual(g.status, wsg50.POSITIONING)
        elapsed = run_until_done(g, cmd)
        # 60 mm at 100 mm/s, 5000 mm/s^2: d / v + v / a = 0.62 s.
        self.assertAlmostEqual(elapsed, 60.0 / 100.0 + 100.0 / 5000.0, delta=2 * DT)
        self.assertEqual(cmd.code, wsg50.E_SUCCESS)
        self.assertAlmostEqual(g.width, 50.0, places=6)
        self.assertFalse(g.moving)
        self.assertEqual(g.speed, 0.0)
        self.assertEqual(g.status, wsg50.IDLE)

    def test_midpoint_and_cruise_speed(self):
        g = wsg50.Wsg50(width=110.0)
        g.move(50.0, 100.0)
        g.advance_to(0.31)  # half of 0.62 s: the profile is symmetric
        self.assertAlmostEqual(g.width, 80.0, places=6)
        self.assertAlmostEqual(g.speed, -100.0, places=6)  # closing: negative
        self.assertTrue(g.moving)

    def test_coarse_step_lands_on_target(self):
        g = wsg50.Wsg50(width=10.0)
        cmd = g.move(100.0, 200.0)
        g.advance_to(0.3)
        self.assertFalse(cmd.done)
        self.assertGreater(g.speed, 0.0)  # opening: positive
        g.advance_to(5.0)
        self.assertTrue(cmd.ok)
        self.assertEqual(g.width, 100.0)

    def test_triangular_profile_when_too_short(self):
        g = wsg50.Wsg50(width=50.0)
        self.assertTrue(g.set_acceleration(100.0).ok)
        cmd = g.move(51.0, 420.0)
        elapsed = run_until_done(g, cmd)
        # 1 mm never reaches 420 mm/s at 100 mm/s^2: 2 sqrt(d / a) = 0.2 s.
        self.assertAlmostEqual(elapsed, 2.0 * math.sqrt(1.0 / 100.0), delta=2 * DT)
        self.assertAlmostEqual(g.width, 51.0, places=6)

    def test_acceleration_setting_changes_duration(self):
        g = wsg50.Wsg50(width=110.0)
        self.assertTrue(g.set_acceleration(500.0).ok)
        self.assertEqual(g.acc, 500.0)
        elapsed = run_until_done(g, g.move(50.0, 100.0))
        self.assertAlmostEqual(elapsed, 0.6 + 100.0 / 500.0, delta=2 * DT)

    def test_zero_distance_move_is_done_at_once(self):
        g = wsg50.Wsg50(width=70.0)
        cmd = g.move(70.0, 50.0)
        self.assertTrue(cmd.ok)
        self.assertFalse(g.moving)

    def test_time_never_runs_backwards(self):
        g = wsg50.Wsg50(width=110.0, time=10.0)
        g.move(0.0, 10.0)
        g.advance_to(11.0)
        width = g.width
        g.advance_to(10.5)
        g.advance_to(float('nan'))
        self.assertEqual(g.time, 11.0)
        self.assertEqual(g.width, width)


class RangeErrorTest(unittest.TestCase):

    def assert_rejected(self, g, cmd, code=wsg50.E_RANGE):
        self.assertTrue(cmd.done)
        self.assertEqual(cmd.code, code)
        self.assertTrue(cmd.message)
        self.assertFalse(g.moving)

    def test_width_out_of_range(self):
        for command in ('move', 'grasp', 'release'):
            for width in (-0.1, 110.1, 120.0, float('nan'), float('inf')):
                g = wsg50.Wsg50(width=60.0)
                self.assert_rejected(g, getattr(g, command)(width, 50.0))
                g.step(1.0)
                self.assertEqual(g.width, 60.0, (command, width))

    def test_speed_out_of_range(self):
        for command in ('move', 'grasp', 'release'):
            for speed in (0.0, -10.0, 420.5, float('nan')):
                g = wsg50.Wsg50(width=60.0)
                self.assert_rejected(g, getattr(g, command)(30.0, speed))
        g = wsg50.Wsg50(width=60.0)
        self.assertFalse(g.move(0.0, 420.0).done)  # the limits themselves are fine
        self.assertFalse(wsg50.Wsg50(width=60.0).move(110.0, 0.01).done)

    def test_force_and_acceleration_out_of_range(self):
        g = wsg50.Wsg50()
        for force in (4.9, 80.1, float('nan')):
            self.assertEqual(g.set_force(force).code, wsg50.E_RANGE)
        for acc in (99.0, 5001.0, float('nan')):
            self.assertEqual(g.set_acceleration(acc).code, wsg50.E_RANGE)
        self.assertEqual(g.force_setting, wsg50.FORCE_DEFAULT)
        self.assertEqual(g.acc, wsg50.ACC_DEFAULT)

    def test_bad_constructor_arguments(self):
        with self.assertRaises(ValueError):
            wsg50.Wsg50(width=111.0)
        with self.assertRaises(ValueError):
            wsg50.Wsg50(force=100.0)
        with self.assertRaises(ValueError):
            wsg50.Wsg50(acceleration=50.0)

    def test_injected_failure_fails_next_call_only(self):
        g = wsg50.Wsg50(width=110.0)
        g.inject_failure()
        self.assertTrue(g.set_force(30.0).ok)  # configuration is not affected
        self.assert_rejected(g, g.move(50.0, 100.0), wsg50.E_CMD_FAILED)
        self.assertEqual(g.width, 110.0)
        cmd = g.move(50.0, 100.0)
        run_until_done(g, cmd)
        self.assertTrue(cmd.ok)
        g.inject_failure()
        self.assert_rejected(g, g.grasp(0.0, 100.0), wsg50.E_CMD_FAILED)
        g.inject_failure()
        self.assert_rejected(g, g.release(100.0, 100.0), wsg50.E_CMD_FAILED)


class GraspTest(unittest.TestCase):

    def test_grasp_stops_at_object_with_set_force(self):
        g = wsg50.Wsg50(width=110.0, object_width=40.0)
        self.assertTrue(g.set_force(30.0).ok)
        cmd = g.grasp(0.0, 50.0)
        self.assertEqual(g.status, wsg50.GRASPING)
        elapsed = run_until_done(g, cmd)
        self.assertTrue(cmd.ok)
        self.assertAlmostEqual(elapsed, 70.0 / 50.0 + 0.5 * 50.0 / 5000.0, delta=2 * DT)
        self.assertAlmostEqual(g.width, 40.0, places=6)
        self.assertEqual(g.status, wsg50.HOLDING)
        self.assertTrue(g.holding)
        self.assertFalse(g.moving)
        self.assertAlmostEqual(g.grasped_width, 40.0, places=6)
        self.assertEqual(g.force, 30.0)
        self.assertEqual(g.force_finger0, 30.0)
        self.assertEqual(g.force_finger1, 30.0)
        self.assertTrue(g.set_force(60.0).ok)  # applies to the part held
        self.assertEqual(g.force, 60.0)
        g.step(1.0)
        self.assertTrue(g.holding)
        self.assertAlmostEqual(g.width, 40.0, places=6)

    def test_default_force(self):
        g = wsg50.Wsg50(width=60.0, object_width=lambda: 25.0)
        run_until_done(g, g.grasp(10.0, 100.0))
        self.assertTrue(g.holding)
        self.assertEqual(g.force, wsg50.FORCE_DEFAULT)

    def test_grasp_on_nothing_reports_no_part(self):
        g = wsg50.Wsg50(width=110.0)
        cmd = g.grasp(0.0, 100.0)
        run_until_done(g, cmd)
        self.assertEqual(cmd.code, wsg50.E_SUCCESS)
        self.assertEqual(g.status, wsg50.NO_PART_FOUND)
        self.assertEqual(g.width, 0.0)
        self.assertEqual(g.force, 0.0)
        self.assertEqual(g.force_finger0, 0.0)
        self.assertFalse(g.holding)
        self.assertEqual(g.grasped_width, 0.0)

    def test_object_narrower_than_grasp_target_is_not_found(self):
        g = wsg50.Wsg50(width=110.0, object_width=10.0)
        run_until_done(g, g.grasp(20.0, 100.0))
        self.assertEqual(g.status, wsg50.NO_PART_FOUND)
        self.assertEqual(g.width, 20.0)
        self.assertEqual(g.force, 0.0)

    def test_object_appearing_mid_grasp(self):
        world = {'object': None}
        g = wsg50.Wsg50(width=110.0, object_width=lambda: world['object'])
        cmd = g.grasp(0.0, 100.0)
        g.advance_to(0.3)
        self.assertFalse(cmd.done)
        world['object'] = 30.0
        run_until_done(g, cmd)
        self.assertTrue(g.holding)
        self.assertAlmostEqual(g.width, 30.0, places=6)

    def test_object_already_touching(self):
        g = wsg50.Wsg50(width=35.0, object_width=50.0)
        cmd = g.grasp(0.0, 100.0)
        self.assertTrue(cmd.ok)
        self.assertTrue(g.holding)
        self.assertEqual(g.width, 35.0)  # the object cannot push the fingers open

    def test_part_lost(self):
        world = {'object': 40.0}
        g = wsg50.Wsg50(width=80.0, object_width=lambda: world['object'])
        run_until_done(g, g.grasp(5.0, 50.0))
        self.assertTrue(g.holding)
        world['object'] = 38.0  # the fingers follow the part while it is held
        g.step(DT)
        self.assertAlmostEqual(g.width, 38.0, places=6)
        self.assertTrue(g.holding)
        world['object'] = None
        g.step(DT)
        self.assertEqual(g.status, wsg50.PART_LOST)
        self.assertFalse(g.holding)
        self.assertEqual(g.force, 0.0)
        self.assertTrue(g.moving)
        g.step(5.0)
        self.assertFalse(g.moving)
        self.assertEqual(g.width, 5.0)  # closed on to the grasp's target
        self.assertEqual(g.status, wsg50.PART_LOST)

    def test_move_closing_onto_object_is_blocked(self):
        g = wsg50.Wsg50(width=100.0, object_width=40.0)
        cmd = g.move(20.0, 100.0)
        run_until_done(g, cmd)
        self.assertEqual(cmd.code, wsg50.E_AXIS_BLOCKED)
        self.assertAlmostEqual(g.width, 40.0, places=6)
        self.assertFalse(g.holding)
        self.assertEqual(g.force, 0.0)
        cmd = g.move(90.0, 100.0)  # opening is never blocked
        run_until_done(g, cmd)
        self.assertTrue(cmd.ok)
        self.assertEqual(g.width, 90.0)

    def test_release_drops_the_grip(self):
        g = wsg50.Wsg50(width=110.0, object_width=40.0)
        run_until_done(g, g.grasp(0.0, 50.0))
        self.assertTrue(g.holding)
        cmd = g.release(80.0, 100.0)
        self.assertFalse(g.holding)
        self.assertEqual(g.force, 0.0)
        self.assertEqual(g.status, wsg50.RELEASING)
        elapsed = run_until_done(g, cmd)
        self.assertTrue(cmd.ok)
        self.assertAlmostEqual(elapsed, 40.0 / 100.0 + 100.0 / 5000.0, delta=2 * DT)
        self.assertEqual(g.width, 80.0)
        self.assertEqual(g.status, wsg50.IDLE)
        self.assertEqual(g.force, 0.0)


class StopHomingIncrementTest(unittest.TestCase):

    def test_stop_halts_mid_move(self):
        g = wsg50.Wsg50(width=110.0)
        cmd = g.move(0.0, 10.0)
        g.advance_to(2.0)
        # 2 s at 10 mm/s after a 2 ms ramp: 110 - (0.01 + 10 * 1.998).
        self.assertAlmostEqual(g.width, 110.0 - 0.01 - 19.98, places=6)
        self.assertTrue(g.stop().ok)
        self.assertEqual(cmd.code, wsg50.E_CMD_ABORTED)
        self.assertFalse(g.moving)
        self.assertEqual(g.speed, 0.0)
        self.assertEqual(g.status, wsg50.IDLE)
        width = g.width
        g.step(3.0)
        self.assertEqual(g.width, width)

    def test_stop_keeps_a_grip(self):
        g = wsg50.Wsg50(width=60.0, object_width=40.0)
        run_until_done(g, g.grasp(0.0, 50.0))
        g.stop()
        self.assertTrue(g.holding)
        self.assertEqual(g.status, wsg50.HOLDING)

    def test_new_command_supersedes(self):
        g = wsg50.Wsg50(width=110.0)
        first = g.move(0.0, 50.0)
        g.step(0.5)
        second = g.move(100.0, 50.0)
        self.assertEqual(first.code, wsg50.E_CMD_ABORTED)
        run_until_done(g, second)
        self.assertTrue(second.ok)
        self.assertEqual(g.width, 100.0)

    def test_homing_opens_fully(self):
        g = wsg50.Wsg50(width=30.0, object_width=20.0)
        run_until_done(g, g.grasp(0.0, 50.0))
        self.assertTrue(g.holding)
        cmd = g.homing()
        self.assertEqual(g.status, wsg50.POSITIONING)
        self.assertFalse(g.holding)
        elapsed = run_until_done(g, cmd)
        self.assertTrue(cmd.ok)
        self.assertEqual(g.width, wsg50.WIDTH_MAX)
        self.assertAlmostEqual(elapsed, 90.0 / wsg50.HOMING_SPEED + wsg50.HOMING_SPEED / 5000.0, delta=2 * DT)
        self.assertEqual(g.status, wsg50.IDLE)

    def test_incremental_moves(self):
        g = wsg50.Wsg50(width=50.0)
        cmd = g.move_incrementally('close', 10.0)
        elapsed = run_until_done(g, cmd)
        self.assertTrue(cmd.ok)
        self.assertAlmostEqual(g.width, 40.0, places=6)
        self.assertAlmostEqual(elapsed, 10.0 / wsg50.INCREMENT_SPEED + wsg50.INCREMENT_SPEED / 5000.0, delta=2 * DT)
        run_until_done(g, g.move_incrementally('open', 5.0))
        self.assertAlmostEqual(g.width, 45.0, places=6)
        run_until_done(g, g.move_incrementally('close', 100.0))
        self.assertEqual(g.width, 0.0)  # clamped
        run_until_done(g, g.move_incrementally('open', 500.0))
        self.assertEqual(g.width, 110.0)  # clamped

    def test_incremental_bad_input(self):
        g = wsg50.Wsg50(width=50.0)
        for direction, increment in (('up', 5.0), ('', 5.0), ('open', -1.0), ('close', float('nan'))):
            cmd = g.move_incrementally(direction, increment)
            self.assertEqual(cmd.code, wsg50.E_RANGE, (direction, increment))
        self.assertEqual(g.width, 50.0)

    def test_incremental_while_holding(self):
        g = wsg50.Wsg50(width=60.0, object_width=40.0)
        run_until_done(g, g.grasp(0.0, 50.0))
        cmd = g.move_incrementally('close', 5.0)
        self.assertTrue(cmd.ok)
        self.assertTrue(g.holding)
        self.assertAlmostEqual(g.width, 40.0, places=6)
        cmd = g.move_incrementally('open', 5.0)  # releases fully, as wsg_50_driver
        self.assertFalse(g.holding)
        run_until_done(g, cmd)
        self.assertEqual(g.width, 110.0)


class ObjectWidthTest(unittest.TestCase):

    def test_nan_is_nothing_and_bad_values_are_refused(self):
        self.assertIsNone(wsg50.object_width(float('nan')))
        self.assertEqual(wsg50.object_width(0.0), 0.0)
        self.assertEqual(wsg50.object_width(30), 30.0)
        for bad in (-0.1, float('inf'), float('-inf')):
            with self.assertRaises(ValueError):
                wsg50.object_width(bad)


if __name__ == '__main__':
    unittest.main()
