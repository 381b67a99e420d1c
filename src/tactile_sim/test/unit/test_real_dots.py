"""The simulated Mini's dots against the real Mini's: radius and spacing measured the same way on both.

The real frames are the first of every 12th recording in ../shared/data/gelsight_mini_wiggle (TACTILE_SHARED_DATA,
set by the Makefile); the test skips where they are absent. Measured so at issue 16's eighth stop: real 7.8-11.3 px
radius (median 9.9), 43.0-44.9 px to the nearest dot (43.9), 26-37 whole dots (35); simulated (8 gels) 8.2-10.8 px,
40.0-42.9 px, 30-42; the preset before, 5.3 px, 31.2 px, 63.
"""
import glob
import math
import os
import unittest

import cv2
import numpy as np

from tactile_sim.episode import sample_scenario
from tactile_sim.renderer import GelSightRenderer, GelState, with_sensor

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.environ.get('TACTILE_SHARED_DATA') or os.path.join(HERE, '..', '..', '..', '..', '..', 'shared', 'data')


def measure_dots(image):
    """(median radius, median nearest-neighbour spacing, count) of the whole dots: pixels 15 grey levels or more
    darker than an 81 px box blur (about two dot spacings), as components of a disc's size, away from the image's
    edges."""
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY).astype(np.float32)
    background = cv2.blur(gray, (81, 81))
    mask = (background - gray >= 15.0).astype(np.uint8)
    n, _, stats, centroids = cv2.connectedComponentsWithStats(mask)
    h, w = gray.shape
    radii, centres = [], []
    for i in range(1, n):
        x, y, bw, bh, area = stats[i]
        if area < 40 or x == 0 or y == 0 or x + bw >= w or y + bh >= h or not 0.6 <= bw / float(bh) <= 1.6:
            continue
        radii.append(math.sqrt(area / math.pi))
        centres.append(centroids[i])
    centres = np.array(centres)
    d = np.linalg.norm(centres[:, None] - centres[None], axis=2)
    np.fill_diagonal(d, np.inf)
    return float(np.median(radii)), float(np.median(d.min(axis=1))), len(radii)


class RealDotsTest(unittest.TestCase):

    def test_the_simulated_minis_dots_are_the_real_ones(self):
        videos = sorted(glob.glob(os.path.join(DATA, 'gelsight_mini_wiggle', '*', '*', '*.avi')))[::12]
        if not videos:
            self.skipTest('real GelSight Mini recordings not found under %s: skipped' % DATA)
        real = []
        for video in videos:
            capture = cv2.VideoCapture(video)
            ok, frame = capture.read()
            capture.release()
            if ok and frame.shape[:2] == (240, 320):
                real.append(measure_dots(frame))
        self.assertGreaterEqual(len(real), 5)
        rng = np.random.default_rng(4)
        simulated = []
        for _ in range(8):
            config = sample_scenario(rng, 'mini', None).sensor_config()
            image, _ = GelSightRenderer(config, seed=int(rng.integers(1000))).render(None, GelState())
            simulated.append(measure_dots(image))
        real_radius, real_spacing, real_count = np.median(np.array(real), axis=0)
        sim_radius, sim_spacing, sim_count = np.median(np.array(simulated), axis=0)
        message = 'real: %.1f px radius, %.1f px apart, %d whole dots; simulated: %.1f, %.1f, %d' % (
            real_radius, real_spacing, real_count, sim_radius, sim_spacing, sim_count)
        self.assertLess(abs(sim_radius / real_radius - 1.0), 0.15, message)
        self.assertLess(abs(sim_spacing / real_spacing - 1.0), 0.08, message)
        self.assertLess(abs(sim_count - real_count), 0.25 * real_count, message)
        # The 5 px dots on 32 px the preset had before issue 16's eighth stop are told apart by this measurement.
        old_mini = with_sensor('mini', spacing=0.0, dot_radius=5.0, dot_edge=1.0, dot_relief=0.0)
        old = GelSightRenderer(old_mini, seed=1).render(None, GelState())[0]
        old_radius, old_spacing, _ = measure_dots(old)
        self.assertGreater(abs(old_radius / real_radius - 1.0), 0.25)
        self.assertGreater(abs(old_spacing / real_spacing - 1.0), 0.15)


if __name__ == '__main__':
    unittest.main()
