"""ur_description's default_kinematics.yaml (per-joint origins) back to the DH chain of the analytic IK."""
import math
import unittest

import numpy as np

from regrasp_actions import ur5e_kinematics as k

# ur_description/config/ur5e/default_kinematics.yaml (ros-industrial/universal_robot), as yaml.safe_load gives it.
UR5E_DEFAULT = {
    'shoulder': dict(x=0, y=0, z=0.1625, roll=-0.0, pitch=0, yaw=-0.0),
    'upper_arm': dict(x=0, y=0, z=0, roll=1.570796327, pitch=0, yaw=-0.0),
    'forearm': dict(x=-0.425, y=0, z=0, roll=-0.0, pitch=0, yaw=-0.0),
    'wrist_1': dict(x=-0.3922, y=0, z=0.1333, roll=-0.0, pitch=0, yaw=-0.0),
    'wrist_2': dict(x=0, y=-0.0997, z=-2.044881182297852e-11, roll=1.570796327, pitch=0, yaw=-0.0),
    'wrist_3': dict(x=0, y=0.09959999999999999, z=-2.042830148012698e-11, roll=1.570796326589793,
                    pitch=3.141592653589793, yaw=3.141592653589793),
    'hash': 'calib_12788084448423163542',
}


class KinematicsConfigTest(unittest.TestCase):

    def test_default_file_gives_the_nominal_dh(self):
        dh = k.dh_from_joint_origins(UR5E_DEFAULT)
        for key in ('d', 'a', 'alpha', 'theta'):
            np.testing.assert_allclose(dh[key], k.UR5E_DH[key], atol=1e-8, err_msg=key)

    def test_calibrated_offsets_reproduce_the_chain(self):
        # A chain with small theta / d / a deltas, written in the per-joint form, comes back unchanged.
        dh = {'d': [0.1626, 0.0, 0.0, 0.1334, 0.0996, 0.0997], 'a': [0.0, -0.4251, -0.3921, 0.0, 0.0, 0.0],
              'alpha': [math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0],
              'theta': [0.001, -0.002, 0.003, 0.0, -0.001, 0.002]}
        origins = {}
        for i, name in enumerate(k.URDF_JOINTS):
            a_prev = dh['a'][i - 1] if i else 0.0
            al_prev = dh['alpha'][i - 1] if i else 0.0
            t = (k.dh_matrix(0.0, 0.0, a_prev, al_prev).dot(k.dh_matrix(dh['theta'][i], dh['d'][i], 0.0, 0.0)))
            r = t[:3, :3]
            pitch = math.asin(-r[2, 0])
            origins[name] = dict(x=t[0, 3], y=t[1, 3], z=t[2, 3], roll=math.atan2(r[2, 1], r[2, 2]), pitch=pitch,
                                 yaw=math.atan2(r[1, 0], r[0, 0]))
        back = k.dh_from_joint_origins(origins)
        for key in ('d', 'a', 'alpha', 'theta'):
            np.testing.assert_allclose(back[key], dh[key], atol=1e-9, err_msg=key)
        q = [0.3, -1.2, 1.4, -1.7, -1.5, 0.4]
        np.testing.assert_allclose(k.Ur5eKinematics(back).forward(q), k.Ur5eKinematics(dh).forward(q), atol=1e-12)

    def test_bad_files_are_refused(self):
        with self.assertRaises(ValueError):
            k.dh_from_joint_origins({'shoulder': UR5E_DEFAULT['shoulder']})
        bent = dict(UR5E_DEFAULT)
        bent['forearm'] = dict(x=-0.425, y=0.01, z=0, roll=0, pitch=0.1, yaw=0)
        with self.assertRaises(ValueError):
            k.dh_from_joint_origins(bent)


if __name__ == '__main__':
    unittest.main()
