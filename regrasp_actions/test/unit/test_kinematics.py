"""UR5e kinematics: FK at known poses, IK inverts FK, lines are straight."""
import math
import unittest

import numpy as np

from tactile_regrasp_common.transforms import matrix_to_quaternion, quaternion_slerp, quaternion_to_matrix
from regrasp_actions.ur5e_kinematics import KinematicsError, Ur5eKinematics, wrap


def random_joints(rng, n):
    q = rng.uniform(-math.pi, math.pi, (n, 6))
    q[:, 2] = rng.uniform(-math.pi, math.pi, n)
    return q


class ForwardTest(unittest.TestCase):

    def test_default_pose_points_down(self):
        t = Ur5eKinematics().forward([0.0, -1.571, 1.571, -1.571, -1.571, 0.0])
        np.testing.assert_allclose(t[:3, 3], [0.4918, 0.1333, 0.4879], atol=2e-4)
        np.testing.assert_allclose(t[:3, 2], [0.0, 0.0, -1.0], atol=1e-3)

    def test_zero_pose_is_the_stretched_arm_along_base_link_plus_x(self):
        # All zero: the arm stretched along base's -x, i.e. base_link's +x (ur_description).
        t = Ur5eKinematics().forward(np.zeros(6))
        np.testing.assert_allclose(t[:3, 3], [0.425 + 0.3922, 0.1333 + 0.0996, 0.1625 - 0.0997], atol=1e-12)

    def test_calibrated_offsets_move_the_tool(self):
        # The table itself is checked against ur_description's URDF chain in tactile_regrasp_common; here, a
        # calibration's offsets reach the forward kinematics (and the base_link turn is applied once).
        dh = {'d': [0.1626, 0.0001, -0.0002, 0.1334, 0.0996, 0.0997], 'theta': [0.001, -0.002, 0.0, 0.003, 0, 0]}
        q = np.array([0.3, -1.2, 1.4, -1.7, -1.5, 0.4])
        nominal, calibrated = Ur5eKinematics(), Ur5eKinematics(dh)
        moved = np.linalg.norm(calibrated.forward(q)[:3, 3] - nominal.forward(q)[:3, 3])
        self.assertTrue(1e-4 < moved < 1e-2, moved)
        np.testing.assert_allclose(nominal.forward(q)[:2, 3], -nominal.forward_base(q)[:2, 3], atol=1e-12)

    def test_jacobian_matches_finite_differences(self):
        k = Ur5eKinematics()
        q = np.array([0.3, -1.2, 1.4, -1.7, -1.5, 0.4])
        jac = k.jacobian(q)
        h = 1e-7
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            diff = (k.forward(q + dq)[:3, 3] - k.forward(q - dq)[:3, 3]) / (2 * h)
            np.testing.assert_allclose(jac[:3, i], diff, atol=1e-6)

    def test_bad_dh_keys_and_values(self):
        with self.assertRaises(ValueError):
            Ur5eKinematics({'q': [0] * 6})
        with self.assertRaises(ValueError):
            Ur5eKinematics({'d': [0.1] * 5})
        with self.assertRaises(ValueError):
            Ur5eKinematics().forward([0.0] * 5)
        self.assertAlmostEqual(Ur5eKinematics({'d1': 0.2, 'hash': 'calib_123'}).d[0], 0.2)


class InverseTest(unittest.TestCase):

    def _check_all(self, k, rng, n, tolerance=1e-6, elbow_clear=0.0):
        counts = []
        for q in random_joints(rng, n):
            if not elbow_clear <= abs(q[2]) <= math.pi - elbow_clear:
                continue
            t = k.forward(q)
            solutions = k.inverse(t)
            counts.append(len(solutions))
            self.assertTrue(1 <= len(solutions) <= 8)
            for s in solutions:
                self.assertTrue(np.all(np.isfinite(s)))
                self.assertTrue(np.all(np.abs(s) <= math.pi + 1e-12))
                np.testing.assert_allclose(k.forward(s), t, atol=tolerance)
            # The generating joints are among the solutions (up to 2 pi).
            self.assertTrue(min(np.max(np.abs(wrap(s - q))) for s in solutions) < 1e-6, (q, solutions))
        return counts

    def test_forward_of_every_solution_is_the_pose(self):
        counts = self._check_all(Ur5eKinematics(), np.random.default_rng(1), 400)
        self.assertGreater(np.mean(np.array(counts) == 8), 0.5)

    def test_calibrated_chain_is_refined_to_the_exact_pose(self):
        dh = {'d': [0.16251, 0.0002, -0.0001, 0.13335, 0.09968, 0.09961],
              'a': [0.00003, -0.42498, -0.39223, 0.00002, 0.00004, 0.0],
              'alpha': [math.pi / 2 + 3e-4, 1e-4, -2e-4, math.pi / 2 - 1e-4, -math.pi / 2 + 2e-4, 0.0],
              'theta': [1e-3, -2e-3, 5e-4, 1e-3, -1e-3, 2e-3]}
        k = Ur5eKinematics(dh)
        self.assertFalse(k.exact_closed_form)
        # Away from a stretched or folded elbow, where the closed-form seeds of both elbow branches merge.
        self._check_all(k, np.random.default_rng(2), 100, tolerance=1e-8, elbow_clear=0.1)

    def test_wrist_singularity_gives_finite_solutions_keeping_wrist_3(self):
        k = Ur5eKinematics()
        q = np.array([0.2, -1.3, 1.5, -1.8, 0.0, 0.7])   # wrist 2 at 0: wrist 1 and wrist 3 axes line up
        t = k.forward(q)
        ref = q + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
        solutions = k.inverse(t, q_ref=ref)
        self.assertTrue(solutions)
        for s in solutions:
            self.assertTrue(np.all(np.isfinite(s)))
            np.testing.assert_allclose(k.forward(s), t, atol=1e-9)
        near = k.nearest(t, ref)
        self.assertAlmostEqual(near[5], ref[5])           # wrist 3 stays; wrist 1 takes the difference

    def test_shoulder_boundary_and_unreachable(self):
        k = Ur5eKinematics()
        # Wrist centre on the cylinder of radius d4 around the base axis: the two shoulder solutions merge.
        q = np.array([0.0, -1.0, 1.2, 0.3, 1.0, 0.2])
        t = k.forward(q)
        p05 = t[:3, 3] - 0.0996 * t[:3, 2]
        # Move the pose so that the wrist centre sits exactly at distance d4 from the base axis.
        scale = 0.1333 / math.hypot(p05[0], p05[1])
        shifted = t.copy()
        shifted[:2, 3] = p05[:2] * scale + 0.0996 * t[:2, 2]
        solutions = k.inverse(shifted)
        for s in solutions:
            self.assertTrue(np.all(np.isfinite(s)))
            np.testing.assert_allclose(k.forward(s), shifted, atol=1e-6)
        far = np.eye(4)
        far[:3, 3] = [2.0, 0.0, 0.3]
        self.assertEqual(k.inverse(far), [])
        self.assertIsNone(k.nearest(far, np.zeros(6)))
        inside = np.eye(4)
        inside[:3, 3] = [0.0, 0.0, 0.3]
        inside[:3, :3] = np.diag([1.0, -1.0, -1.0])
        self.assertEqual(k.inverse(inside), [])

    def test_nearest_returns_the_generating_joints_and_unwraps(self):
        k = Ur5eKinematics()
        rng = np.random.default_rng(3)
        for q in random_joints(rng, 200):
            q[5] -= rng.choice([0.0, 2 * math.pi]) * math.copysign(1.0, q[5])   # wrist 3 beyond +-pi too
            ref = q + rng.normal(0.0, 0.02, 6)
            t = k.forward(q)
            near = k.nearest(t, ref)
            np.testing.assert_allclose(k.forward(near), t, atol=1e-9)
            others = [s for s in k.inverse(t, q_ref=q) if np.max(np.abs(s - q)) > 1e-6]
            if all(np.linalg.norm(s - q) > 0.2 for s in others):
                # No other branch nearby (near a shoulder or elbow singularity two can be close): q itself.
                np.testing.assert_allclose(near, q, atol=1e-6)


class LineTest(unittest.TestCase):

    def test_samples_lie_on_the_line_and_are_continuous(self):
        k = Ur5eKinematics()
        q0 = np.array([0.0, -1.571, 1.571, -1.571, -1.571, 0.0])
        start = k.forward(q0)
        goal = start.copy()
        goal[:3, 3] += [0.05, -0.12, -0.2]
        turn = np.array([[math.cos(0.5), -math.sin(0.5), 0], [math.sin(0.5), math.cos(0.5), 0], [0, 0, 1]])
        goal[:3, :3] = turn.dot(start[:3, :3])
        path = k.cartesian_line(q0, goal, step=0.005, max_joint_step=0.05)
        self.assertGreaterEqual(len(path), 1 + int(math.ceil(0.2375 / 0.005)))
        np.testing.assert_allclose(path[0], q0)
        np.testing.assert_allclose(k.forward(path[-1]), goal, atol=1e-9)
        a, b = start[:3, 3], goal[:3, 3]
        qa, qb = matrix_to_quaternion(start), matrix_to_quaternion(goal)
        n = len(path) - 1
        for i, q in enumerate(path):
            t = k.forward(q)
            f = float(i) / n
            np.testing.assert_allclose(t[:3, 3], a + f * (b - a), atol=1e-6)
            np.testing.assert_allclose(t[:3, :3], quaternion_to_matrix(quaternion_slerp(qa, qb, f)), atol=1e-6)
        steps = np.abs(np.diff(np.array(path), axis=0))
        self.assertLess(steps.max(), 0.05)
        positions = [k.forward(q)[:3, 3] for q in path]
        self.assertLess(np.linalg.norm(np.diff(positions, axis=0), axis=1).max(), 0.005 + 1e-9)

    def test_a_line_out_of_reach_raises(self):
        k = Ur5eKinematics()
        q0 = np.array([0.0, -1.571, 1.571, -1.571, -1.571, 0.0])
        goal = k.forward(q0)
        goal[:3, 3] += [0.8, 0.0, 0.0]
        with self.assertRaises(KinematicsError):
            k.cartesian_line(q0, goal)

    def test_a_joint_jump_above_the_limit_raises(self):
        k = Ur5eKinematics()
        q0 = np.array([0.0, -1.571, 1.571, -1.571, -1.571, 0.0])
        goal = k.forward(q0)
        goal[:3, 3] += [0.0, 0.0, -0.1]
        with self.assertRaises(KinematicsError):
            k.cartesian_line(q0, goal, step=0.05, max_joint_step=0.01)

    def test_a_line_through_the_wrist_singularity_stays_finite(self):
        k = Ur5eKinematics()
        q_mid = np.array([0.3, -1.2, 1.3, -1.7, 0.0, 0.4])   # wrist 2 at 0
        mid = k.forward(q_mid)
        a, b = mid.copy(), mid.copy()
        a[2, 3] -= 0.03
        b[2, 3] += 0.03
        path = k.cartesian_line(k.nearest(a, q_mid), b, step=0.001, max_joint_step=0.1)
        self.assertTrue(np.all(np.isfinite(np.array(path))))
        for q, f in zip(path, np.linspace(0.0, 1.0, len(path))):
            self.assertAlmostEqual(k.forward(q)[2, 3], a[2, 3] + f * 0.06, places=9)


if __name__ == '__main__':
    unittest.main()
