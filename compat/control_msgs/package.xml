<?xml version="1.0"?>
<package format="3">
  <name>control_msgs</name>
  <version>0.1.0</version>
  <description>Compatible definitions of control_msgs/FollowJointTrajectory and control_msgs/JointTolerance (control_msgs 1.5, same names and md5sums). Built only where the real control_msgs is not installed; see the top-level CMakeLists.txt.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>actionlib_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
