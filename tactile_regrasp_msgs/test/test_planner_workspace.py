"""A task planner's workspace: tactile_regrasp_msgs alone, with actionlib, and no other package of this stack.

This package is copied into a fresh workspace next to a small planner package (a C++ SimpleActionClient on
Regrasp, and Python that sends goals). Both are built with catkin_make. The environment keeps only the ROS
prefixes outside this repository's build. The test then checks three things: the other packages of the stack
are not found there; the types carry their new names; and their md5sums are the ones this workspace's build
gives. That is what a planner's build uses.
"""
import os
import shutil
import subprocess
import tempfile
import textwrap
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE = os.path.dirname(HERE)
REPOSITORY = os.path.dirname(PACKAGE)

PLANNER_XML = """<?xml version="1.0"?>
<package format="3">
  <name>example_planner</name>
  <version>0.0.1</version>
  <description>Sends Regrasp goals.</description>
  <maintainer email="planner@example.org">planner</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>actionlib</depend>
  <depend>roscpp</depend>
  <depend>tactile_regrasp_msgs</depend>
</package>
"""

PLANNER_CMAKE = """cmake_minimum_required(VERSION 3.0.2)
project(example_planner)
set(CMAKE_CXX_STANDARD 17)
find_package(catkin REQUIRED COMPONENTS actionlib roscpp tactile_regrasp_msgs)
catkin_package()
include_directories(${catkin_INCLUDE_DIRS})
add_executable(send_regrasp src/send_regrasp.cpp)
target_link_libraries(send_regrasp ${catkin_LIBRARIES})
add_dependencies(send_regrasp ${catkin_EXPORTED_TARGETS})
"""

PLANNER_CPP = """#include <actionlib/client/simple_action_client.h>
#include <ros/ros.h>
#include <tactile_regrasp_msgs/ObjectDimensions.h>
#include <tactile_regrasp_msgs/RegraspAction.h>
#include <tactile_regrasp_msgs/RotationState.h>

int main(int argc, char** argv)
{
  ros::init(argc, argv, "send_regrasp");
  actionlib::SimpleActionClient<tactile_regrasp_msgs::RegraspAction> client("regrasp", true);
  tactile_regrasp_msgs::RegraspGoal goal;
  goal.max_attempts = 3;
  static_assert(tactile_regrasp_msgs::RotationState::ROTATING == 3, "RotationState constants");
  if (!client.waitForServer(ros::Duration(1.0)))
    return 2;
  client.sendGoal(goal);
  return 0;
}
"""

PYTHON_CHECK = """
import json
import rospkg
from tactile_regrasp_msgs.msg import (ObjectDimensions, RegraspAction, RegraspFeedback, RegraspGoal, RegraspResult,
                                      RotationState)
import actionlib  # noqa: F401 (a planner's client)
goal = RegraspGoal(object_length=0.25, max_attempts=3)
from io import BytesIO
buffer = BytesIO()
goal.serialize(buffer)
again = RegraspGoal().deserialize(buffer.getvalue())
assert (again.object_length, again.max_attempts) == (0.25, 3), again
found = []
for name in ('rotation_detector', 'object_size', 'regrasp_actions', 'tactile_regrasp'):
    try:
        rospkg.RosPack().get_path(name)
        found.append(name)
    except rospkg.ResourceNotFound:
        pass
print(json.dumps({'found': found, 'types': {m._type: m._md5sum for m in (
    ObjectDimensions, RotationState, RegraspAction, RegraspGoal, RegraspResult, RegraspFeedback)}}))
"""


def _outside_environment():
    """os.environ without this stack: no prefix that holds one of its packages (this build's devel or install
    space, a workspace it is cloned into), nothing under such a prefix or under this repository, and no
    ROS_PACKAGE_PATH (the new workspace's setup sets it from its own sources and the prefixes left)."""
    env = dict(os.environ)
    env.pop('ROS_PACKAGE_PATH', None)
    ours = [os.path.realpath(REPOSITORY)]
    for prefix in env.get('CMAKE_PREFIX_PATH', '').split(os.pathsep):
        if prefix and os.path.isfile(os.path.join(prefix, 'share', 'tactile_regrasp_msgs', 'package.xml')):
            ours.append(os.path.realpath(prefix))

    def foreign(path):
        real = os.path.realpath(path)
        return not any(real == root or real.startswith(root + os.sep) for root in ours)

    for key in ('CMAKE_PREFIX_PATH', 'PYTHONPATH', 'LD_LIBRARY_PATH', 'PKG_CONFIG_PATH', 'PATH'):
        env[key] = os.pathsep.join(p for p in env.get(key, '').split(os.pathsep) if p and foreign(p))
    if not env['CMAKE_PREFIX_PATH']:
        env['CMAKE_PREFIX_PATH'] = '/opt/ros/noetic' if os.path.isdir('/opt/ros/noetic') else '/usr'
    env['PATH'] = os.pathsep.join(['/usr/bin', '/bin', env['PATH']])
    return env


class PlannerWorkspaceTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.root = tempfile.mkdtemp(prefix='planner_ws_')
        src = os.path.join(cls.root, 'src')
        shutil.copytree(PACKAGE, os.path.join(src, 'tactile_regrasp_msgs'), ignore=shutil.ignore_patterns('test'))
        planner = os.path.join(src, 'example_planner')
        os.makedirs(os.path.join(planner, 'src'))
        for name, text in (('package.xml', PLANNER_XML), ('CMakeLists.txt', PLANNER_CMAKE),
                           ('src/send_regrasp.cpp', PLANNER_CPP)):
            with open(os.path.join(planner, name), 'w') as f:
                f.write(text)
        cls.env = _outside_environment()
        cls.build = subprocess.run(['catkin_make', '-C', cls.root, '-DCATKIN_ENABLE_TESTING=OFF',
                                    '-DPYTHON_EXECUTABLE=/usr/bin/python3', '-j2'],
                                   env=cls.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                   universal_newlines=True, timeout=900)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.root, ignore_errors=True)

    def _in_workspace(self, command):
        setup = os.path.join(self.root, 'devel', 'setup.bash')
        return subprocess.run(['bash', '-c', 'source %s && %s' % (setup, command)], env=self.env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True, timeout=120)

    def test_builds_alone_with_a_cpp_action_client(self):
        self.assertEqual(self.build.returncode, 0, self.build.stdout[-4000:])
        self.assertTrue(os.path.isfile(os.path.join(self.root, 'devel', 'lib', 'example_planner', 'send_regrasp')))
        self.assertIn('tactile_regrasp_msgs', self.build.stdout)
        for other in ('rotation_detector', 'object_size', 'regrasp_actions'):
            self.assertNotIn('~~  - %s' % other, self.build.stdout)

    def test_python_types_as_this_workspace_builds_them_and_nothing_else_of_the_stack(self):
        self.assertEqual(self.build.returncode, 0, self.build.stdout[-4000:])
        with open(os.path.join(self.root, 'check.py'), 'w') as f:
            f.write(textwrap.dedent(PYTHON_CHECK))
        run = self._in_workspace('/usr/bin/python3 %s' % os.path.join(self.root, 'check.py'))
        self.assertEqual(run.returncode, 0, run.stderr)
        import json
        report = json.loads(run.stdout.strip().splitlines()[-1])
        self.assertEqual(report['found'], [])
        from tactile_regrasp_msgs.msg import (ObjectDimensions, RegraspAction, RegraspFeedback, RegraspGoal,
                                              RegraspResult, RotationState)
        here = {m._type: m._md5sum for m in (ObjectDimensions, RotationState, RegraspAction, RegraspGoal,
                                             RegraspResult, RegraspFeedback)}
        self.assertEqual(report['types'], here)
        self.assertIn('tactile_regrasp_msgs/RegraspAction', here)


if __name__ == '__main__':
    unittest.main()
