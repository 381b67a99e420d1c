<?xml version="1.0"?>
<package format="3">
  <name>tactile_regrasp_common</name>
  <version>0.1.0</version>
  <description>ROS-free Python shared by the stack's packages, one copy of each: rotation and pose maths (quaternions, roll-pitch-yaw, 4x4 poses), the UR5e's nominal model (joint names, DH table, base_link to base) and the tests' polling and free port.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-nose</test_depend>
  <test_depend>rosunit</test_depend>
</package>
