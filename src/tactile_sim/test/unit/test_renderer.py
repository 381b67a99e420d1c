"""GelSight renderer: the image agrees with its ground truth, and each effect does what it says."""
import math
import unittest
from dataclasses import replace

import cv2
import numpy as np

from tactile_sim.renderer import PRESETS, Contact, Effects, GelSightRenderer, GelState, with_sensor


def detect_dots(image, expected_radius):
    """Dark blobs against a wide blur, with darkness-weighted centroids (independent of the renderer)."""
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY).astype(np.float32)
    background = cv2.GaussianBlur(gray, (0, 0), expected_radius * 3)
    dark = np.clip(background - gray, 0, None)
    mask = (dark > 0.35 * dark.max()).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask)
    centres = []
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] < 0.3 * math.pi * expected_radius ** 2:
            continue
        ys, xs = np.nonzero(labels == i)
        w = dark[ys, xs]
        centres.append((np.sum(xs * w) / np.sum(w), np.sum(ys * w) / np.sum(w)))
    return np.array(centres)


def match_error(truth_points, detected):
    """For every true point, the distance to the nearest detected one."""
    d = np.linalg.norm(truth_points[:, None, :] - detected[None, :, :], axis=2)
    return d.min(axis=1)


class TruthTest(unittest.TestCase):

    def check_dots_where_truth_says(self, sensor, state, contact):
        cfg = PRESETS[sensor]
        renderer = GelSightRenderer(cfg, seed=4)
        image, truth = renderer.render(contact, state)
        self.assertEqual(image.shape, (cfg.height, cfg.width, 3))
        self.assertEqual(image.dtype, np.uint8)
        detected = detect_dots(image, cfg.dot_radius)
        # Dots whole in the image (not cut by the border), markers only.
        margin = cfg.dot_radius * 2
        inner = ((truth.markers[:, 0] > margin) & (truth.markers[:, 0] < cfg.width - margin)
                 & (truth.markers[:, 1] > margin) & (truth.markers[:, 1] < cfg.height - margin))
        errors = match_error(truth.markers[inner], detected)
        self.assertGreater(inner.sum(), cfg.rows * cfg.cols // 3)
        self.assertLess(errors.max(), 1.0, 'a dot is %.2f px from where the truth says' % errors.max())
        return truth, errors

    def test_no_contact_dots_on_the_printed_grid(self):
        truth, errors = self.check_dots_where_truth_says('mini', GelState(), None)
        np.testing.assert_array_equal(truth.markers, truth.reference_markers)
        self.assertFalse(truth.contact_mask.any())

    def test_rotated_and_sheared_contact_mini(self):
        contact = Contact(center=(160, 125), half_length=110, half_width=55, axis_angle=0.1)
        state = GelState(time=2.0, press=1.0, gel_angle=math.radians(12), object_angle=math.radians(18),
                         gel_shift=(1.5, 4.0), object_shift=(1.5, 6.0), load=1.0, phase='lift')
        truth, errors = self.check_dots_where_truth_says('mini', state, contact)
        self.assertTrue(truth.in_contact.any())

    def test_rotated_contact_r15(self):
        contact = Contact(center=(330, 230), half_length=220, half_width=100, shape='ellipse')
        state = GelState(time=1.0, press=1.0, gel_angle=math.radians(-9), object_angle=math.radians(-9), load=1.0)
        self.check_dots_where_truth_says('r15', state, contact)


class EffectsTest(unittest.TestCase):

    contact = Contact(center=(160, 120), half_length=100, half_width=50)

    def positions(self, effects, state):
        renderer = GelSightRenderer(PRESETS['mini'], effects, seed=1)
        return renderer.marker_positions(self.contact, state)

    def test_stick_region_turns_by_the_gel_angle_about_the_centre(self):
        angle = math.radians(10)
        markers, inside = self.positions(Effects(radial_press=False), GelState(press=1.0, gel_angle=angle))
        renderer = GelSightRenderer(PRESETS['mini'], seed=1)
        ref = renderer.reference
        rho = renderer._norm_radius(ref, self.contact.center, 0.0, 100, 50, 'rect')
        stick = rho < 0.6
        self.assertTrue(stick.any())
        c = np.array(self.contact.center)
        for p, q in zip(ref[stick], markers[stick]):
            turned = math.atan2(q[1] - c[1], q[0] - c[0]) - math.atan2(p[1] - c[1], p[0] - c[0])
            self.assertAlmostEqual((turned + math.pi) % (2 * math.pi) - math.pi, angle, places=9)

    def test_rim_lags_and_the_outside_decays(self):
        angle = math.radians(10)
        contact = Contact(center=(160, 120), half_length=75, half_width=45, shape='ellipse')
        renderer = GelSightRenderer(PRESETS['mini'], Effects(radial_press=False), seed=1)
        markers, inside = renderer.marker_positions(contact, GelState(press=1.0, gel_angle=angle))
        moved = np.linalg.norm(markers - renderer.reference, axis=1)
        rho = renderer._norm_radius(renderer.reference, contact.center, 0.0, 75, 45, 'ellipse')
        c = np.array(self.contact.center)
        full = np.linalg.norm(renderer.reference - c, axis=1) * 2 * math.sin(angle / 2)
        ratio = moved / np.maximum(full, 1e-9)
        self.assertTrue(np.all(ratio[rho < 0.6] > 0.999))
        rim = (rho > 0.8) & (rho <= 1.0)
        far = rho > 2.2
        self.assertTrue(rim.any() and far.any())
        self.assertTrue(np.all(ratio[rim] < 0.95))
        self.assertTrue(np.all(ratio[far] < 0.1))
        lagless, _ = GelSightRenderer(PRESETS['mini'], Effects(radial_press=False, rim_lag=False, outside_decay=False),
                                      seed=1).marker_positions(contact, GelState(press=1.0, gel_angle=angle))
        self.assertTrue(np.allclose(lagless[rho > 1.0], renderer.reference[rho > 1.0]))

    def test_a_moving_outline_moves_the_imprint_not_the_object(self):
        contact = Contact(center=(160, 120), half_length=90, half_width=30, sweep_shift=(20.0, -8.0))
        renderer = GelSightRenderer(PRESETS['mini'], Effects(noise=False, flicker=False, compression=False), seed=1)

        def mask_pose(sweep):
            _, truth = renderer.render(contact, GelState(press=1.0, sweep=sweep))
            ys, xs = np.nonzero(truth.contact_mask)
            cov = np.cov(np.stack([xs, ys]))
            w, v = np.linalg.eigh(cov)
            axis = v[:, np.argmax(w)]
            return np.array([xs.mean(), ys.mean()]), math.atan2(axis[1], axis[0]) % math.pi, truth

        c0, a0, t0 = mask_pose(0.0)
        c1, a1, t1 = mask_pose(1.0)
        np.testing.assert_allclose(c1 - c0, (20.0, -8.0), atol=0.6)
        self.assertAlmostEqual(a1, a0, delta=math.radians(0.5))  # it moves, it does not turn
        # Nothing turns: the truth's angles stay 0, and markers inside the new outline are pressed outwards from it.
        self.assertEqual(t1.object_angle, 0.0)
        self.assertNotEqual(t0.in_contact.tolist(), t1.in_contact.tolist())
        half = mask_pose(0.5)[0]
        np.testing.assert_allclose(half - c0, (10.0, -4.0), atol=0.6)

    def test_an_outline_swept_to_the_image_border_renders(self):
        # Its box a sliver of one pixel at the border, or nothing at all: an image, with the markers, never a crash.
        renderer = GelSightRenderer(PRESETS['mini'], seed=1)
        for shift in (-215.5, -214.5, -400.0):   # the box 1 px, 2 px, none
            contact = Contact(center=(160, 120), half_length=50, half_width=20, sweep_shift=(shift, 0.0))
            image, truth = renderer.render(contact, GelState(press=1.0, sweep=1.0))
            self.assertEqual(image.shape, (240, 320, 3))
            self.assertLessEqual(np.count_nonzero(truth.contact_mask), 2 * 240)

    def test_rim_adhesion_drags_the_rim_with_a_slipping_object(self):
        contact = Contact(center=(160, 120), half_length=75, half_width=45, shape='ellipse')
        slipping = GelState(press=1.0, gel_angle=math.radians(8), object_angle=math.radians(20))
        renderer = GelSightRenderer(PRESETS['mini'], Effects(radial_press=False), seed=1)
        plain, _ = renderer.marker_positions(contact, slipping)
        sticky, _ = renderer.marker_positions(replace(contact, adhesion=0.5), slipping)
        rho = renderer._norm_radius(renderer.reference, contact.center, 0.0, 75, 45, 'ellipse')
        c = np.array(contact.center)

        def turn(points):
            d0, d1 = renderer.reference - c, points - c
            return (np.arctan2(d1[:, 1], d1[:, 0]) - np.arctan2(d0[:, 1], d0[:, 0]) + math.pi) % (2 * math.pi) - math.pi

        rim, stick = (rho > 0.8) & (rho <= 1.0), rho < 0.6
        self.assertTrue(rim.any() and stick.any())
        # The stick region is untouched; the rim turns further, towards the object, by up to the adhesion's share.
        np.testing.assert_allclose(sticky[stick], plain[stick])
        self.assertTrue(np.all(turn(sticky)[rim] > turn(plain)[rim] + math.radians(2)))
        self.assertTrue(np.all(turn(sticky)[rim] < math.radians(20)))
        # Without slip (the object turning with the gel) adhesion changes nothing.
        held = GelState(press=1.0, gel_angle=math.radians(8), object_angle=math.radians(8))
        np.testing.assert_allclose(renderer.marker_positions(replace(contact, adhesion=0.5), held)[0],
                                   renderer.marker_positions(contact, held)[0])

    def test_pressing_spreads_markers_outwards_only(self):
        markers, inside = self.positions(Effects(), GelState(press=1.0))
        renderer = GelSightRenderer(PRESETS['mini'], seed=1)
        c = np.array(self.contact.center)
        r0 = np.linalg.norm(renderer.reference - c, axis=1)
        r1 = np.linalg.norm(markers - c, axis=1)
        self.assertTrue(np.all(r1 >= r0 - 1e-9))
        self.assertGreater((r1 - r0).max(), 1.0)
        # Radial motion only: no marker turns about the centre.
        a0 = np.arctan2(*(renderer.reference - c).T[::-1])
        a1 = np.arctan2(*(markers - c).T[::-1])
        self.assertLess(np.max(np.abs((a1 - a0 + math.pi) % (2 * math.pi) - math.pi)[r0 > 5]), 1e-9)

    def test_imprint_follows_the_object_not_the_gel(self):
        renderer = GelSightRenderer(PRESETS['mini'], seed=1)
        state = GelState(press=1.0, gel_angle=0.0, object_angle=math.radians(30))
        _, truth = renderer.render(self.contact, state)
        ys, xs = np.nonzero(truth.contact_mask)
        cov = np.cov(np.stack([xs, ys]))
        w, v = np.linalg.eigh(cov)
        axis = v[:, np.argmax(w)]
        angle = math.degrees(math.atan2(axis[1], axis[0])) % 180
        self.assertAlmostEqual(angle, 30.0, delta=2.0)

    def test_contact_partly_outside_the_image(self):
        contact = replace(self.contact, center=(160, 230))
        renderer = GelSightRenderer(PRESETS['mini'], seed=1)
        image, truth = renderer.render(contact, GelState(press=1.0, gel_angle=0.1, object_angle=0.1))
        self.assertTrue(truth.contact_mask[-1].any())
        self.assertLess(truth.contact_mask.sum(), math.pi * 100 * 50 * 1.3)

    def test_deterministic_for_a_seed_and_switchable_noise(self):
        state = GelState(time=1.0, press=1.0, gel_angle=0.05)
        a, _ = GelSightRenderer(PRESETS['mini'], seed=7).render(self.contact, state)
        b, _ = GelSightRenderer(PRESETS['mini'], seed=7).render(self.contact, state)
        np.testing.assert_array_equal(a, b)
        quiet = Effects(noise=False, flicker=False, drift=False, compression=False)
        c, _ = GelSightRenderer(PRESETS['mini'], quiet, seed=7).render(self.contact, state)
        d, _ = GelSightRenderer(PRESETS['mini'], quiet, seed=7).render(self.contact, replace(state, time=5.0))
        np.testing.assert_array_equal(c, d)

    def test_drift_counts_from_the_first_frame_on_any_clock(self):
        # Regression: a frame stamped with ROS time (1.8e9 s) must not drift to saturation.
        renderer = GelSightRenderer(PRESETS['mini'], Effects(noise=False, flicker=False, compression=False), seed=3)
        first, _ = renderer.render(None, GelState(time=1.8e9))
        later, _ = renderer.render(None, GelState(time=1.8e9 + 1.0))
        self.assertLess(np.abs(first.astype(int) - later.astype(int)).max(), 3)
        self.assertGreater(first.std(), 10.0)

    def test_any_grid_and_size(self):
        for rows, cols, w, h in ((7, 9, 320, 240), (8, 10, 400, 300), (11, 9, 480, 640), (10, 14, 640, 480)):
            cfg = with_sensor('mini', rows=rows, cols=cols, width=w, height=h, spacing=0.0)
            image, truth = GelSightRenderer(cfg, seed=2).render(None, GelState())
            self.assertEqual(image.shape, (h, w, 3))
            self.assertEqual(len(truth.markers), rows * cols)
            self.assertTrue(truth.visible.all())

    def test_the_mini_grid_is_the_real_minis(self):
        # The real recordings: dots of 7.1-9.9 px radius, 41-44 px apart, 38-48 in view counting those the edges
        # cut, the grid running past the edges: 5-6 rows and 7-8 columns of whole dots.
        for offset in ((0.0, 0.0), (-21.0, 21.0), (21.0, -10.0)):
            cfg = with_sensor('mini', grid_offset=offset)
            image, truth = GelSightRenderer(cfg, seed=2).render(None, GelState())
            self.assertGreaterEqual(truth.visible.sum(), 35)
            self.assertLessEqual(truth.visible.sum(), 48)
            self.assertLess(truth.visible.sum(), len(truth.markers))
            detected = detect_dots(image, cfg.dot_radius)
            self.assertGreaterEqual(len(detected), 35)
        self.assertTrue(7.0 <= PRESETS['mini'].dot_radius <= 10.0)
        self.assertTrue(41.0 <= PRESETS['mini'].grid_spacing() <= 44.0)

    def test_bad_config(self):
        with self.assertRaises(ValueError):
            GelSightRenderer(with_sensor('mini', width=10))
        with self.assertRaises(ValueError):
            GelSightRenderer(with_sensor('mini', grid_offset=(30.0, 0.0)))
        with self.assertRaises(ValueError):
            with_sensor('gelsight_9000')


if __name__ == '__main__':
    unittest.main()
