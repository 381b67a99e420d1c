<?xml version="1.0"?>
<package format="3">
  <name>tactile_regrasp_msgs</name>
  <version>0.1.0</version>
  <description>Messages and the action of the tactile regrasp stack: the rotation detector's RotationState, object_size's ObjectDimensions and the Regrasp action. A task planner that sends Regrasp goals needs only this package and actionlib.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>actionlib_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>

  <test_depend>python3-nose</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>actionlib</test_depend>
</package>
