"""Checks every interface the stack defines or must interoperate with (../shared/design/INTERFACES.md).

ROS 1 connects two nodes only when type name and md5sum agree, so the external driver types are pinned to
the md5sums of the real packages; our own interfaces are pinned field by field (name, type, order, constants).
"""
import os
import unittest

import control_msgs.msg
import rospkg
import tactile_regrasp_msgs.msg
import trajectory_msgs.msg
import wsg_50_common.msg
import wsg_50_common.srv

# md5sums of the real packages: control_msgs 1.5 (kinetic-devel) and nalt/wsg50-ros-pkg's wsg_50_common.
EXTERNAL_MD5 = {
    control_msgs.msg.JointTolerance: 'f544fe9c16cf04547e135dd6063ff5be',
    control_msgs.msg.FollowJointTrajectoryGoal: '69636787b6ecbde4d61d711979bc7ecb',
    control_msgs.msg.FollowJointTrajectoryResult: '493383b18409bfb604b4e26c676401d2',
    control_msgs.msg.FollowJointTrajectoryFeedback: '10817c60c2486ef6b33e97dcd87f4474',
    control_msgs.msg.FollowJointTrajectoryActionGoal: 'cff5c1d533bf2f82dd0138d57f4304bb',
    control_msgs.msg.FollowJointTrajectoryActionResult: 'c4fb3b000dc9da4fd99699380efcc5d9',
    control_msgs.msg.FollowJointTrajectoryActionFeedback: 'd8920dc4eae9fc107e00999cce4be641',
    control_msgs.msg.FollowJointTrajectoryAction: 'bc4f9b743838566551c0390c65f1a248',
    trajectory_msgs.msg.JointTrajectory: '65b4f94a94d1ed67169da35a02f33d3f',
    wsg_50_common.srv.Move: 'ac4bc9278b95c49c6bb95b3db7e0a0e4',
    wsg_50_common.srv.Conf: '0c7a1839200830facdc1205cf36615d5',
    wsg_50_common.srv.Incr: 'b996830260cb95e784a9d9fbb5e34c61',
    wsg_50_common.msg.Status: '51c764be2e2c02863274a528dd8b3470',
    wsg_50_common.msg.Cmd: 'a9d4654d92a2e086717420189f98c76a',
}


def fields(msg_class):
    """(name, type) pairs in wire order."""
    return list(zip(msg_class.__slots__, msg_class._slot_types))


class ExternalTypesTest(unittest.TestCase):

    def test_md5sums_match_the_real_drivers(self):
        for cls, md5 in EXTERNAL_MD5.items():
            self.assertEqual(cls._md5sum, md5, '%s has md5 %s, the real driver %s' % (cls._type, cls._md5sum, md5))

    def test_follow_joint_trajectory_error_codes(self):
        r = control_msgs.msg.FollowJointTrajectoryResult
        self.assertEqual((r.SUCCESSFUL, r.INVALID_GOAL, r.INVALID_JOINTS, r.OLD_HEADER_TIMESTAMP,
                          r.PATH_TOLERANCE_VIOLATED, r.GOAL_TOLERANCE_VIOLATED), (0, -1, -2, -3, -4, -5))

    def test_type_names(self):
        self.assertEqual(wsg_50_common.srv.Move._type, 'wsg_50_common/Move')
        self.assertEqual(control_msgs.msg.FollowJointTrajectoryAction._type, 'control_msgs/FollowJointTrajectoryAction')


class NoShadowingTest(unittest.TestCase):
    """The compat copies (../../compat, CATKIN_IGNORE) are used only where the real package exists nowhere."""

    def _resolved(self, name):
        path = os.path.realpath(rospkg.RosPack().get_path(name))
        with open(os.path.join(path, 'package.xml')) as f:
            compat = 'Compatible definitions' in f.read()
        return path, compat

    def test_python_imports_the_package_rospack_resolves(self):
        # compat/control_msgs has 2 of control_msgs' types; compat/wsg_50_common has all of wsg_50_common's.
        path, compat = self._resolved('control_msgs')
        full = hasattr(control_msgs.msg, 'GripperCommandAction')
        if compat:
            self.assertFalse(full, 'rospack resolves the compat control_msgs (%s), Python a full one' % path)
        else:
            self.assertTrue(full, 'the real control_msgs is %s, but Python imports a partial copy from %s' % (
                path, control_msgs.msg.__file__))

    def test_a_compat_copy_only_where_no_real_package_is_installed(self):
        prefixes = [p for p in os.environ.get('CMAKE_PREFIX_PATH', '').split(os.pathsep) if p] + ['/usr']
        for name in ('control_msgs', 'wsg_50_common'):
            path, compat = self._resolved(name)
            if not compat:
                continue
            for prefix in prefixes:
                xml = os.path.join(prefix, 'share', name, 'package.xml')
                if os.path.exists(xml):
                    with open(xml) as f:
                        self.assertIn('Compatible definitions', f.read(), 'the real %s is installed in %s, but the '
                                      'compat copy %s shadows it' % (name, prefix, path))

    def test_compat_folders_are_ignored_by_catkin(self):
        # Cloned into src/ of another workspace, catkin must not find them next to the real packages.
        compat = os.path.join(os.path.dirname(__file__), '..', '..', 'compat')
        for name in ('control_msgs', 'wsg_50_common'):
            self.assertTrue(os.path.exists(os.path.join(compat, name, 'CATKIN_IGNORE')), name)


class OwnInterfacesTest(unittest.TestCase):

    def test_rotation_state(self):
        m = tactile_regrasp_msgs.msg.RotationState
        self.assertEqual(m._type, 'tactile_regrasp_msgs/RotationState')
        self.assertEqual(fields(m), [
            ('header', 'std_msgs/Header'), ('state', 'uint8'), ('unstable', 'bool'), ('angle', 'float64'),
            ('direction_confidence', 'float64'), ('center_of_rotation', 'geometry_msgs/Point'),
            ('translation', 'geometry_msgs/Vector3'), ('method', 'uint8'), ('markers_tracked', 'uint32'),
            ('contact_markers', 'uint32'), ('contact_area', 'float64'), ('contact_stamp', 'time'),
            ('stable_stamp', 'time'), ('onset_stamp', 'time'), ('reference_in_contact', 'bool')])
        self.assertEqual((m.NO_CONTACT, m.CONTACT, m.STABLE, m.ROTATING, m.TRANSLATING, m.LOSING_CONTACT),
                         (0, 1, 2, 3, 4, 5))
        self.assertEqual((m.METHOD_NONE, m.METHOD_MARKERS, m.METHOD_CONTOUR), (0, 1, 2))

    def test_object_dimensions(self):
        m = tactile_regrasp_msgs.msg.ObjectDimensions
        self.assertEqual(m._type, 'tactile_regrasp_msgs/ObjectDimensions')
        self.assertEqual(fields(m), [
            ('header', 'std_msgs/Header'), ('length', 'float64'), ('width', 'float64'), ('height', 'float64'),
            ('pose', 'geometry_msgs/Pose'), ('table_plane', 'float64[4]'), ('num_points', 'uint32')])

    def test_regrasp_action(self):
        self.assertEqual(tactile_regrasp_msgs.msg.RegraspAction._type, 'tactile_regrasp_msgs/RegraspAction')
        self.assertEqual(fields(tactile_regrasp_msgs.msg.RegraspGoal), [
            ('object_pose', 'geometry_msgs/PoseStamped'), ('object_length', 'float64'),
            ('rotation_threshold', 'float64'), ('max_attempts', 'uint32')])
        self.assertEqual(fields(tactile_regrasp_msgs.msg.RegraspResult), [
            ('success', 'bool'), ('message', 'string'), ('attempts', 'uint32'), ('grasp_offset', 'float64'),
            ('grasp_pose', 'geometry_msgs/PoseStamped'), ('attempt_offsets', 'float64[]'),
            ('attempt_angles', 'float64[]')])
        self.assertEqual(fields(tactile_regrasp_msgs.msg.RegraspFeedback), [
            ('attempt', 'uint32'), ('phase', 'string'), ('grasp_offset', 'float64'), ('angle', 'float64'),
            ('rotation_state', 'uint8')])


if __name__ == '__main__':
    unittest.main()
