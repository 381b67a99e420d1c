"""Unit tests of tactile_sim.world (no ROS)."""
import math
import unittest

import numpy as np

from tactile_sim.physics import ObjectSpec
from tactile_sim.renderer import PRESETS
from tactile_sim.world import World

TABLE = 0.3
DT = 0.005


def tool_at(x, y, grasp_z, tcp=0.15):
    """tool0 pointing straight down with its grasp point at (x, y, grasp_z)."""
    t = np.eye(4)
    t[:3, :3] = np.diag([1.0, -1.0, -1.0])
    t[:3, 3] = [x, y, grasp_z + tcp]
    return t


class WorldTest(unittest.TestCase):

    def make(self, cog=0.04, yaw=0.0, sensor='mini'):
        return World(ObjectSpec(length=0.25, width=0.03, height=0.03, mass=0.3, cog_offset=cog),
                     x=0.5, y=0.1, yaw=yaw, table_height=TABLE, sensor=sensor)

    def run_for(self, world, t, seconds, tool, width=30.0, force=40.0, status='Holding', rise=0.0):
        for _ in range(int(round(seconds / DT))):
            t += DT
            tool = tool.copy()
            tool[2, 3] += rise * DT
            world.update(t, tool, width, force, status)
        return t, tool

    def test_between_fingers_geometry(self):
        w = self.make()
        mid = TABLE + 0.015
        self.assertAlmostEqual(w.object_between_fingers(tool_at(0.5, 0.1, mid)), 30.0)
        # Across the axis (base_link y for yaw 0): inside width/2 + 5 mm, not beyond.
        self.assertIsNotNone(w.object_between_fingers(tool_at(0.5, 0.1 + 0.019, mid)))
        self.assertIsNone(w.object_between_fingers(tool_at(0.5, 0.1 + 0.021, mid)))
        # Along the axis: within half the length.
        self.assertIsNotNone(w.object_between_fingers(tool_at(0.5 + 0.12, 0.1, mid)))
        self.assertIsNone(w.object_between_fingers(tool_at(0.5 + 0.13, 0.1, mid)))
        # Height: above the table and below the object's top.
        self.assertIsNone(w.object_between_fingers(tool_at(0.5, 0.1, TABLE + 0.035)))
        self.assertIsNone(w.object_between_fingers(tool_at(0.5, 0.1, TABLE - 0.001)))
        # A turned object: its axis along base_link y.
        w = self.make(yaw=math.pi / 2)
        self.assertIsNotNone(w.object_between_fingers(tool_at(0.5, 0.1 + 0.12, mid)))
        self.assertIsNone(w.object_between_fingers(tool_at(0.5 + 0.021, 0.1, mid)))

    def test_tcp_length(self):
        w = self.make()
        t = tool_at(0.5, 0.1, TABLE + 0.015)
        np.testing.assert_allclose(w.grasp_point(t), [0.5, 0.1, TABLE + 0.015], atol=1e-12)

    def test_no_attach_without_hold_or_object(self):
        w = self.make()
        self.run_for(w, 0.0, 0.1, tool_at(0.5, 0.1, TABLE + 0.015), width=60.0, force=0.0, status='Idle')
        self.assertFalse(w.attached)
        self.run_for(w, 0.1, 0.1, tool_at(0.5, 0.3, TABLE + 0.015))
        self.assertFalse(w.attached)

    def test_attach_records_offset(self):
        w = self.make()
        self.run_for(w, 0.0, 0.05, tool_at(0.5 - 0.03, 0.1, TABLE + 0.012))
        self.assertTrue(w.attached)
        truth = w.truth()
        self.assertAlmostEqual(truth.grasp_offset, -0.03, places=6)
        self.assertAlmostEqual(truth.grasp_height, 0.012, places=6)
        # Width stopped at the object's width with force counts as holding, whatever the status word.
        w = self.make()
        self.run_for(w, 0.0, 0.05, tool_at(0.5 + 0.02, 0.1, TABLE + 0.015), width=30.2, status='Grasping')
        self.assertTrue(w.attached)
        self.assertAlmostEqual(w.truth().grasp_offset, 0.02, places=6)

    def check_lift(self, cog, grasp_x):
        w = self.make(cog=cog)
        tool = tool_at(grasp_x, 0.1, TABLE + 0.015)
        t, tool = self.run_for(w, 0.0, 0.5, tool)
        self.assertTrue(w.attached)
        start, _ = w.object_pose()
        t, tool = self.run_for(w, t, 1.0, tool, rise=0.05)
        t, tool = self.run_for(w, t, 0.5, tool)
        truth = w.truth()
        self.assertAlmostEqual(truth.lift, 0.05, places=3)
        position, rotation = w.object_pose()
        self.assertGreater(position[2] - start[2], 0.045)
        self.assertEqual(truth.phase, 'hold')
        # The gel turns towards the centre of gravity: + when it lies on the +axis side of the grasp.
        sign = math.copysign(1.0, cog - (grasp_x - 0.5))
        self.assertGreater(sign * truth.gel_angle, math.radians(2))
        self.assertGreater(sign * truth.object_angle, math.radians(2))
        # The +axis end goes down for a positive angle: the object's x axis points below the horizontal.
        self.assertLess(sign * rotation[2, 0], -math.sin(math.radians(2)))
        self.assertAlmostEqual(rotation[2, 0], -math.sin(truth.object_angle), places=6)
        # The GelSight sees the twist with the sign of its mount: tool_at's tool y is -y of the world, the
        # default mount's z is tool y, the finger axis z x a is +y: image_sign -1.
        self.assertEqual(truth.image_sign, -1.0)
        self.assertAlmostEqual(w.gel_state().gel_angle, -truth.gel_angle)
        image, frame_truth = w.frame()
        self.assertEqual(frame_truth.gel_angle, truth.gel_angle)
        self.assertEqual(tuple(frame_truth.center_of_rotation), (160.0, 120.0))
        return w, t, tool

    def test_lift_turns_towards_cog(self):
        self.check_lift(0.04, 0.5)

    def test_lift_turns_other_way(self):
        self.check_lift(-0.02, 0.5 + 0.03)

    def test_lift_at_cog_does_not_turn(self):
        w = self.make(cog=0.0)
        tool = tool_at(0.5, 0.1, TABLE + 0.015)
        t, tool = self.run_for(w, 0.0, 0.5, tool)
        self.run_for(w, t, 1.0, tool, rise=0.05)
        self.assertLess(abs(w.truth().object_angle), 1e-6)

    def test_a_late_tool_pose_does_not_end_the_lift(self):
        # The world's loop and the joint states are not in step: a step may see the pose of the step before.
        w = self.make()
        tool = tool_at(0.5, 0.1, TABLE + 0.015)
        t, tool = self.run_for(w, 0.0, 0.5, tool)
        phases = []
        for i in range(200):
            t += DT
            if i % 3 != 2:
                tool = tool.copy()
                tool[2, 3] += 0.05 * DT * 1.5
            w.update(t, tool, 30.0, 40.0, 'Holding')
            phases.append(w.phase())
        self.assertEqual(set(phases[10:]), {'lift'})
        t, tool = self.run_for(w, t, 0.1, tool)
        self.assertEqual(w.phase(), 'lift')
        t, tool = self.run_for(w, t, 0.2, tool)
        self.assertEqual(w.phase(), 'hold')
        self.assertAlmostEqual(w.truth().lift, 0.05, places=3)

    def test_detach_puts_it_back_on_the_table(self):
        w, t, tool = self.check_lift(0.04, 0.5)
        moved = tool.copy()
        moved[:3, 3] += [0.05, -0.02, 0.0]
        t, moved = self.run_for(w, t, 0.2, moved)
        position, _ = w.object_pose()
        self.assertAlmostEqual(position[0], 0.55, places=3)
        w.update(t + DT, moved, 32.0, 0.0, 'Idle')
        self.assertFalse(w.attached)
        position, rotation = w.object_pose()
        self.assertAlmostEqual(position[2], TABLE + 0.015, places=9)
        self.assertAlmostEqual(position[0], 0.55, places=3)
        self.assertAlmostEqual(position[1], 0.08, places=3)
        np.testing.assert_allclose(rotation, np.eye(3), atol=1e-9)
        self.assertEqual(w.truth().phase, 'no_contact')
        self.assertFalse(w.truth().attached)

    def test_image_sign_follows_the_gelsight_mount(self):
        # Tool turned half a turn about its z: the GelSight faces the other way and sees the physics' sign.
        w = self.make(cog=0.04)
        tool = tool_at(0.5, 0.1, TABLE + 0.015)
        tool[:3, :3] = np.diag([-1.0, 1.0, -1.0])
        t, tool = self.run_for(w, 0.0, 0.5, tool)
        self.assertTrue(w.attached)
        t, tool = self.run_for(w, t, 1.0, tool, rise=0.05)
        truth = w.truth()
        self.assertEqual(truth.image_sign, 1.0)
        self.assertGreater(truth.gel_angle, math.radians(2))
        self.assertAlmostEqual(w.gel_state().gel_angle, truth.gel_angle)
        with self.assertRaises(ValueError):
            World(gel_mount=np.ones((3, 3)))

    def test_press_ramp_and_free_gel(self):
        w = self.make()
        self.assertEqual(w.gel_state(0.0).press, 0.0)
        tool = tool_at(0.5, 0.1, TABLE + 0.015)
        t, _ = self.run_for(w, 0.0, 0.1, tool)
        self.assertTrue(0.0 < w.press() < 1.0)
        self.assertEqual(w.phase(), 'press')
        self.run_for(w, t, 0.3, tool)
        self.assertEqual(w.press(), 1.0)

    def test_contact_size(self):
        w = self.make()
        self.run_for(w, 0.0, 0.05, tool_at(0.5, 0.1, TABLE + 0.015))
        c, cfg = w.grasp.contact, PRESETS['mini']
        # Along the axis the whole pad (the object is longer); vertically the object's 30 mm exceed the pad.
        self.assertAlmostEqual(2 * c.half_length, cfg.width, places=6)
        self.assertAlmostEqual(2 * c.half_width, cfg.height, places=6)
        # Near the end only part of the pad lies on the object; a thin object gives a thin band.
        w = World(ObjectSpec(length=0.25, width=0.03, height=0.006), x=0.5, y=0.1, table_height=TABLE)
        self.run_for(w, 0.0, 0.05, tool_at(0.5 + 0.12, 0.1, TABLE + 0.003))
        c = w.grasp.contact
        self.assertAlmostEqual(2 * c.half_length * cfg.mm_per_px, 5.0 + cfg.width * cfg.mm_per_px / 2, places=3)
        self.assertAlmostEqual(2 * c.half_width * cfg.mm_per_px, 6.0, places=3)
        self.assertEqual(c.shape, 'rect')

    def test_frames_have_sensor_size(self):
        for name in ('mini', 'r15'):
            w = self.make(sensor=name)
            image, truth = w.frame(0.0)
            cfg = PRESETS[name]
            self.assertEqual(image.shape, (cfg.height, cfg.width, 3))
            self.assertEqual(image.dtype, np.uint8)
            self.assertFalse(truth.attached)

    def test_drop_detaches(self):
        # Held far too lightly for a slippery heavy object: it slides out and lands on the table.
        w = World(ObjectSpec(mass=1.5, cog_offset=0.0, friction=0.2), x=0.5, y=0.1, table_height=TABLE)
        tool = tool_at(0.5, 0.1, TABLE + 0.015)
        t, tool = self.run_for(w, 0.0, 0.4, tool, force=2.0)
        t, tool = self.run_for(w, t, 1.5, tool, force=2.0, rise=0.05)
        self.assertFalse(w.attached)
        self.assertTrue(w.truth().dropped)
        self.assertEqual(w.truth().phase, 'dropped')
        self.assertAlmostEqual(w.object_pose()[0][2], TABLE + 0.015)
        # Still "holding": no re-attach until released.
        self.run_for(w, t, 0.1, tool_at(0.5, 0.1, TABLE + 0.015), force=2.0)
        self.assertFalse(w.attached)

    def test_bad_arguments(self):
        with self.assertRaises(ValueError):
            World(sensor='nope')
        with self.assertRaises(ValueError):
            World(ObjectSpec(mass=10.0))
        with self.assertRaises(ValueError):
            World(x=float('nan'))


if __name__ == '__main__':
    unittest.main()


class FrameFaultsTest(unittest.TestCase):

    def test_drop_and_duplicate_fractions(self):
        import numpy as np
        from tactile_sim.world import frame_copies
        rng = np.random.default_rng(0)
        copies = [frame_copies(rng, 0.1, 0.2) for _ in range(5000)]
        self.assertAlmostEqual(copies.count(0) / 5000.0, 0.1, delta=0.02)
        self.assertAlmostEqual(copies.count(2) / 5000.0, 0.2, delta=0.02)
        self.assertEqual(set(frame_copies(rng, 0.0, 0.0) for _ in range(100)), {1})
        with self.assertRaises(ValueError):
            frame_copies(rng, 1.5, 0.0)
