"""The UR5e model against what ur_description publishes, and its parameter parsing."""
import math
import unittest

import numpy as np

from tactile_regrasp_common import transforms, ur5e

# ur_description/config/ur5e/default_kinematics.yaml (ros-industrial/universal_robot): each joint's origin in the
# previous link, URDF xyz + rpy; the URDF turns joint i about its z axis after that origin.
URDF_ORIGINS = (
    (0, 0, 0.1625, -0.0, 0, -0.0),
    (0, 0, 0, 1.570796327, 0, -0.0),
    (-0.425, 0, 0, -0.0, 0, -0.0),
    (-0.3922, 0, 0.1333, -0.0, 0, -0.0),
    (0, -0.0997, -2.044881182297852e-11, 1.570796327, 0, -0.0),
    (0, 0.09959999999999999, -2.042830148012698e-11, 1.570796326589793, 3.141592653589793, 3.141592653589793),
)


def urdf_chain(q):
    """tool0 in `base` the way the URDF builds it (wrist_3_link; flange and tool0 compose to no turn)."""
    t = np.eye(4)
    for (x, y, z, roll, pitch, yaw), angle in zip(URDF_ORIGINS, q):
        origin = np.eye(4)
        origin[:3, :3] = transforms.rpy_to_matrix(roll, pitch, yaw)
        origin[:3, 3] = (x, y, z)
        joint = np.eye(4)
        joint[:3, :3] = transforms.rpy_to_matrix(0.0, 0.0, angle)
        t = t.dot(origin).dot(joint)
    return t


class Ur5eModelTest(unittest.TestCase):

    def test_dh_chain_is_ur_descriptions_urdf_chain(self):
        rng = np.random.default_rng(11)
        params = ur5e.dh_parameters()
        for q in rng.uniform(-math.pi, math.pi, (200, 6)):
            np.testing.assert_allclose(ur5e.forward_base(params, q), urdf_chain(q), atol=1e-9)

    def test_zero_pose(self):
        # All joints at 0: the arm stretched out along -x of `base`, tool0 pointing along -y... as the table says.
        t = ur5e.forward_base(ur5e.dh_parameters(), np.zeros(6))
        np.testing.assert_allclose(t[:3, 3], [-(0.425 + 0.3922), -(0.1333 + 0.0996), 0.1625 - 0.0997], atol=1e-12)
        in_base_link = ur5e.T_BASE_LINK_BASE.dot(t)
        np.testing.assert_allclose(in_base_link[:3, 3], [0.8172, 0.2329, 0.0628], atol=1e-12)

    def test_overrides_and_bad_ones(self):
        params = ur5e.dh_parameters({'d1': 0.1626, 'theta': [0.001] * 6, 'hash': 'calib_1'})
        self.assertEqual(params['d'][0], 0.1626)
        np.testing.assert_allclose(params['theta'], 0.001)
        self.assertEqual(ur5e.UR5E_DH['d'][0], 0.1625)   # the nominal table is untouched
        for bad in ({'d': [0.1] * 5}, {'a': [float('nan')] * 6}, {'elbow': 1.0}, {'d4': float('inf')}, [1, 2]):
            with self.assertRaises(ValueError):
                ur5e.dh_parameters(bad)
        with self.assertRaises(ValueError):
            ur5e.forward_base(ur5e.dh_parameters(), [0.0] * 5)

    def test_joint_vector_names_the_joint(self):
        self.assertEqual(ur5e.joint_vector([1, 2, 3, 1, 2, 3], 'limits', 0.0, 3.1416), [1.0, 2.0, 3.0, 1.0, 2.0, 3.0])
        for bad, words in (([1.0] * 5, 'list of 6 numbers'), ([1.0] * 5 + [4.0], 'wrist_3_joint is 4.0'),
                           ([True] + [1.0] * 5, 'shoulder_pan_joint is True'), ('pi', 'list of 6'),
                           ([0.0] * 6, 'shoulder_pan_joint is 0.0')):
            with self.assertRaisesRegex(ValueError, words):
                ur5e.joint_vector(bad, 'limits', 0.0, 3.1416)


if __name__ == '__main__':
    unittest.main()
