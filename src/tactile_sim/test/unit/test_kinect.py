"""The simulated Azure Kinect renderer (tactile_sim.kinect), without ROS."""
import math
import unittest

import numpy as np

from tactile_sim import kinect


def _object_frame(points_base, scene):
    centre, rot = scene.obj.pose(scene.table.height)
    return (points_base - centre) @ rot


class KinectTestBase(unittest.TestCase):

    def setUp(self):
        self.camera = kinect.KinectCamera()
        self.scene = kinect.Scene()

    def base_points(self, res, camera=None):
        camera = camera or self.camera
        return camera.to_base(res.points.reshape(-1, 3).astype(np.float64))


class CloudFormatTest(KinectTestBase):

    def test_shape_and_dtype(self):
        points, rgb, label = kinect.render_cloud(self.scene, self.camera, 0, rgb=True, labels=True)
        self.assertEqual(points.shape, (576, 640, 3))
        self.assertEqual(points.dtype, np.float32)
        self.assertEqual(rgb.shape, (576, 640, 3))
        self.assertEqual(rgb.dtype, np.uint8)
        self.assertEqual(label.shape, (576, 640))
        self.assertEqual(label.dtype, np.uint8)
        self.assertEqual(set(np.unique(label)), {kinect.LABEL_INVALID, kinect.LABEL_TABLE, kinect.LABEL_OBJECT})
        invalid = np.isnan(points).any(axis=2)
        # NaN in all three coordinates together, exactly where the label says invalid, and no colour there.
        np.testing.assert_array_equal(np.isnan(points).all(axis=2), invalid)
        np.testing.assert_array_equal(invalid, label == kinect.LABEL_INVALID)
        self.assertEqual(int(rgb[invalid].max()), 0)
        self.assertTrue((rgb[label == kinect.LABEL_OBJECT].mean(axis=0) != rgb[label == kinect.LABEL_TABLE].mean(
            axis=0)).any())
        self.assertIsInstance(kinect.render_cloud(self.scene, self.camera, 0), np.ndarray)

    def test_default_mount_looks_down_at_the_table_centre(self):
        np.testing.assert_allclose(self.camera.translation, [0.6, 0.0, 1.0])
        np.testing.assert_allclose(self.camera.rotation[:, 2], [0, 0, -1], atol=1e-12)
        # Image right is -y of base_link, image down is -x (the robot at the bottom of the image).
        np.testing.assert_allclose(self.camera.rotation[:, 0], [0, -1, 0], atol=1e-12)
        np.testing.assert_allclose(self.camera.rotation[:, 1], [-1, 0, 0], atol=1e-12)
        self.assertAlmostEqual(self.camera.footprint(1.0), 1.0 / 504.0)

    def test_quaternion_round_trip(self):
        cam = kinect.KinectCamera.from_rpy((0.4, 0.1, 0.9), math.pi - 0.3, 0.2, -1.2)
        again = kinect.KinectCamera.from_quaternion(cam.translation, cam.quaternion)
        np.testing.assert_allclose(again.rotation, cam.rotation, atol=1e-12)
        self.assertAlmostEqual(float(np.linalg.norm(cam.quaternion)), 1.0)


class GeometryTest(KinectTestBase):

    def check_table_and_object(self, scene, camera):
        res = kinect.render(scene, camera, 0, noise=False)
        base = self.base_points(res, camera)
        surface = res.surface.reshape(-1)
        valid = res.label.reshape(-1) != kinect.LABEL_INVALID
        top = base[valid & (surface == kinect.SURFACE_TABLE_TOP)]
        self.assertGreater(len(top), 50000)
        self.assertLess(np.abs(top[:, 2] - scene.table.height).max(), 1e-5)
        self.assertTrue(((top[:, 0] >= scene.table.x_min - 1e-5) & (top[:, 0] <= scene.table.x_max + 1e-5)).all())
        obj = base[valid & (res.label.reshape(-1) == kinect.LABEL_OBJECT)]
        self.assertGreater(len(obj), 1000)
        # Every object point lies on the box surface: the largest normalised coordinate is 1.
        local = _object_frame(obj, scene)
        half = np.array([scene.obj.length, scene.obj.width, scene.obj.height]) / 2
        self.assertLess(np.abs(np.abs(local / half).max(axis=1) - 1.0).max() * half.min(), 1e-5)
        top_z = scene.table.height + scene.obj.height
        # The top face, without the side points along its rim.
        on_top = obj[(local[:, 2] > half[2] - 1e-3) & (np.abs(local[:, :2]) < half[:2] - 1e-3).all(axis=1)]
        self.assertGreater(len(on_top), 1000)
        self.assertLess(np.abs(on_top[:, 2] - top_z).max(), 1e-5)
        return res, obj

    def test_straight_down(self):
        self.check_table_and_object(self.scene, self.camera)

    def test_tilted_view_and_raised_table(self):
        table = kinect.Table(height=0.1)
        scene = kinect.Scene(table, kinect.SceneObject(x=0.55, y=0.1, yaw=-0.7, height=0.06))
        # 1 m behind the object in x, 0.8 m above the table, looking down 45 degrees forward.
        camera = kinect.KinectCamera.from_rpy((-0.25, 0.1, 0.9), -math.pi / 2 - math.pi / 4, 0.0, -math.pi / 2)
        res, obj = self.check_table_and_object(scene, camera)
        # The side that faces the camera is seen too.
        self.assertGreater(int((obj[:, 2] < table.height + 0.05).sum()), 50)
        self.assertGreater(int((res.surface == kinect.SURFACE_FLOOR).sum()), 1000)

    def test_extent_along_the_axis(self):
        res = kinect.render(self.scene, self.camera, 0, noise=False)
        obj = self.base_points(res)[res.label.reshape(-1) == kinect.LABEL_OBJECT]
        truth = kinect.object_truth(self.scene)
        along = (obj - truth.centre) @ truth.axis
        across = (obj - truth.centre) @ np.cross([0, 0, 1], truth.axis)
        footprint = self.camera.footprint(1.0 - self.scene.obj.height)
        length = along.max() - along.min()
        width = across.max() - across.min()
        self.assertLessEqual(length, self.scene.obj.length + 1e-5)
        self.assertGreaterEqual(length, self.scene.obj.length - footprint)
        self.assertLessEqual(width, self.scene.obj.width + 1e-5)
        self.assertGreaterEqual(width, self.scene.obj.width - footprint)
        self.assertLess(abs(np.median(along)), footprint)

    def test_cylinder_top_at_its_diameter(self):
        diameter = 0.05
        scene = kinect.Scene(obj=kinect.SceneObject('cylinder', 0.2, diameter, diameter, 0.6, 0.05, 1.0))
        res = kinect.render(scene, self.camera, 0, noise=False)
        obj = self.base_points(res)[res.label.reshape(-1) == kinect.LABEL_OBJECT]
        self.assertGreater(len(obj), 1000)
        # A pixel footprint (2 mm) off the top line the surface drops by r - sqrt(r^2 - 0.002^2) < 1e-4.
        self.assertLessEqual(obj[:, 2].max(), diameter + 1e-5)
        self.assertGreater(obj[:, 2].max(), diameter - 1e-4)
        local = _object_frame(obj, scene)
        radial = np.hypot(local[:, 1], local[:, 2])
        on_cap = np.abs(np.abs(local[:, 0]) - 0.1) < 1e-5
        self.assertLess(np.abs(radial[~on_cap] - diameter / 2).max(), 1e-5)
        self.assertLessEqual(radial.max(), diameter / 2 + 1e-5)
        truth = kinect.object_truth(scene)
        self.assertAlmostEqual(truth.height, diameter)
        self.assertAlmostEqual(truth.centre[2], diameter / 2)

    def test_lifted_object_pose(self):
        tilt = 0.2
        q = (0.0, math.sin(tilt / 2), 0.0, math.cos(tilt / 2))   # pitched about y
        obj = kinect.SceneObject(length=0.3).with_pose((0.6, 0.0, 0.15), q)
        scene = kinect.Scene(obj=obj)
        res = kinect.render(scene, self.camera, 0, noise=False)
        points = self.base_points(res)[res.label.reshape(-1) == kinect.LABEL_OBJECT]
        truth = kinect.object_truth(scene)
        expected_top = 0.15 + math.sin(tilt) * 0.15 + math.cos(tilt) * 0.02
        self.assertAlmostEqual(truth.height, expected_top, places=9)
        self.assertLessEqual(points[:, 2].max(), expected_top + 1e-5)
        self.assertGreater(points[:, 2].max(), expected_top - 0.005)
        self.assertGreater(points[:, 2].min(), 0.1)

    def test_truth_takes_the_longer_side(self):
        scene = kinect.Scene(obj=kinect.SceneObject(length=0.05, width=0.2, yaw=0.0))
        truth = kinect.object_truth(scene)
        self.assertEqual((truth.length, truth.width), (0.2, 0.05))
        np.testing.assert_allclose(np.abs(truth.axis), [0, 1, 0], atol=1e-12)
        self.assertLessEqual(abs(truth.yaw), math.pi / 2)
        np.testing.assert_allclose(truth.table_plane, [0, 0, 1, 0])


class ValidityTest(KinectTestBase):

    def test_corners_are_invalid(self):
        points = kinect.render_cloud(kinect.Scene(), self.camera, 0, noise=False)
        valid = ~np.isnan(points[..., 2])
        for v, u in [(0, 0), (0, 639), (575, 0), (575, 639), (20, 60), (560, 600)]:
            self.assertFalse(valid[v, u], 'pixel (%d, %d) should be outside the NFOV hexagon' % (u, v))
        for v, u in [(288, 0), (288, 639), (0, 320), (575, 320), (288, 320)]:
            self.assertTrue(valid[v, u], 'pixel (%d, %d) should be valid' % (u, v))
        self.assertAlmostEqual(1.0 - valid.mean(), 0.225, delta=0.01)

    def test_too_close_is_invalid(self):
        # 0.4 m above the table near its front edge (x = 0.2): the floor shows at the image bottom.
        camera = kinect.KinectCamera(translation=(0.3, 0.0, 0.4))
        res = kinect.render(kinect.Scene(obj=None), camera, 0, noise=False)
        top = res.surface == kinect.SURFACE_TABLE_TOP
        self.assertGreater(int(top.sum()), 10000)
        self.assertTrue(np.isnan(res.points[top]).all())
        z = res.points[..., 2]
        self.assertGreaterEqual(float(np.nanmin(z)), 0.5)
        self.assertGreater(int((~np.isnan(z)).sum()), 1000)   # the floor around it, 1.15 m away

    def test_too_far_is_invalid(self):
        camera = kinect.KinectCamera(translation=(0.6, 0.0, 3.5))
        res = kinect.render(kinect.Scene(obj=None), camera, 0, noise=False)
        floor = res.surface == kinect.SURFACE_FLOOR
        top = res.surface == kinect.SURFACE_TABLE_TOP
        self.assertGreater(int(floor.sum()), 10000)
        self.assertTrue(np.isnan(res.points[floor]).all())
        self.assertFalse(np.isnan(res.points[top & self.camera.fov_mask]).any())
        self.assertLessEqual(float(np.nanmax(res.points[..., 2])), 3.86)

    def test_depth_discontinuities_and_dropouts(self):
        res = kinect.render(self.scene, self.camera, 3)
        truth = kinect.render(self.scene, self.camera, 3, noise=False)
        lost = (truth.label != kinect.LABEL_INVALID) & (res.label == kinect.LABEL_INVALID)
        # The object's outline (2 cm jump to the table) is invalidated all round, on both sides.
        obj = truth.label == kinect.LABEL_OBJECT
        outline = obj & ~(np.roll(obj, 1, 0) & np.roll(obj, -1, 0) & np.roll(obj, 1, 1) & np.roll(obj, -1, 1))
        self.assertTrue(lost[outline].all())
        # Away from edges only the random dropouts are lost.
        top = truth.surface == kinect.SURFACE_TABLE_TOP
        inner = top.copy()
        inner[1:-1, 1:-1] &= top[:-2, 1:-1] & top[2:, 1:-1] & top[1:-1, :-2] & top[1:-1, 2:]
        inner &= self.camera.fov_mask
        rate = lost[inner].mean()
        self.assertAlmostEqual(rate, kinect.NoiseModel().dropout, delta=0.002)

    def test_flying_pixels_can_be_kept(self):
        model = kinect.NoiseModel(flying_fraction=1.0, dropout=0.0)
        res = kinect.render(self.scene, self.camera, 4, noise_model=model)
        plain = kinect.render(self.scene, self.camera, 4)
        self.assertGreater(int((res.label != 0).sum()), int((plain.label != 0).sum()) + 200)
        z = kinect.KinectCamera().to_base(res.points.reshape(-1, 3))[:, 2]
        # Mixed pixels float between the object top (4 cm) and the table.
        between = (z > 0.008) & (z < 0.032)
        self.assertGreater(int(between.sum()), 20)


class NoiseTest(KinectTestBase):

    def test_range_noise_matches_the_model(self):
        model = kinect.NoiseModel()
        scene = kinect.Scene(obj=None)
        res = kinect.render(scene, self.camera, 7)
        rng = np.linalg.norm(res.points.astype(np.float64), axis=2)
        ok = ~np.isnan(rng)
        centre = np.zeros(ok.shape, dtype=bool)
        centre[238:338, 270:370] = True
        sel = ok & centre & (res.surface == kinect.SURFACE_TABLE_TOP)
        residual = rng[sel] - res.true_range[sel]
        expected = float(model.measured_sigma(1.0))
        print('range noise at 1 m: std %.2f mm, model %.2f mm' % (residual.std() * 1e3, expected * 1e3))
        self.assertGreater(residual.size, 9000)
        self.assertAlmostEqual(residual.std() / expected, 1.0, delta=0.3)
        self.assertLess(abs(residual.mean()), 0.3 * expected)
        # Farther away (the floor at ~1.75 m) the noise grows as the model says.
        floor = ok & (res.surface == kinect.SURFACE_FLOOR)
        normalised = (rng[floor] - res.true_range[floor]) / model.measured_sigma(res.true_range[floor])
        self.assertGreater(normalised.size, 10000)
        self.assertAlmostEqual(normalised.std(), 1.0, delta=0.3)
        self.assertGreater(float(model.sigma(1.75)), 1.5 * float(model.sigma(1.0)))

    def test_noise_free_is_exact_and_noisy_is_not(self):
        exact = kinect.render(self.scene, self.camera, 1, noise=False)
        noisy = kinect.render(self.scene, self.camera, 1)
        both = ~np.isnan(exact.points[..., 2]) & ~np.isnan(noisy.points[..., 2])
        diff = np.abs(exact.points[both] - noisy.points[both])
        self.assertGreater(float(diff.max()), 0.002)

    def test_deterministic_with_a_seed(self):
        a = kinect.render(self.scene, self.camera, 42)
        b = kinect.render(self.scene, self.camera, np.random.default_rng(42))
        c = kinect.render(self.scene, self.camera, 43)
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.rgb, b.rgb)
        np.testing.assert_array_equal(a.label, b.label)
        self.assertFalse(np.array_equal(a.points, c.points, equal_nan=True))


class ObjectDescriptionTest(unittest.TestCase):

    def test_from_dict(self):
        obj = kinect.SceneObject.from_dict({'shape': 'bar', 'length': 0.3, 'x': 0.5, 'mass': 0.2, 'yaw': 0})
        self.assertEqual((obj.shape, obj.length, obj.width, obj.x, obj.yaw), ('bar', 0.3, 0.04, 0.5, 0.0))
        self.assertEqual(kinect.SceneObject.from_dict({}), kinect.SceneObject())

    def test_bad_descriptions_name_the_key(self):
        for values, key in [({'shape': 'sphere'}, 'shape'), ({'length': -0.1}, 'length'),
                            ({'width': 'wide'}, 'width'), ({'yaw': float('nan')}, 'yaw'),
                            ({'height': True}, 'height')]:
            with self.assertRaises(ValueError) as ctx:
                kinect.SceneObject.from_dict(values)
            self.assertIn(key, str(ctx.exception))
        with self.assertRaises(ValueError):
            kinect.SceneObject.from_dict([0.25, 0.04])

    def test_bad_scene(self):
        with self.assertRaises(ValueError):
            kinect.Table(x_min=1.0, x_max=0.5).validate()
        with self.assertRaises(ValueError):
            kinect.check_scene(kinect.Scene(), kinect.KinectCamera(translation=(0.6, 0.0, -0.1)))
        with self.assertRaises(ValueError):
            kinect.KinectCamera(rotation=np.diag([1.0, 1.0, -1.0]))


if __name__ == '__main__':
    unittest.main()
