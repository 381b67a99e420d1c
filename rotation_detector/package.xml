<?xml version="1.0"?>
<package format="3">
  <name>rotation_detector</name>
  <version>0.1.0</version>
  <description>Detects and measures the rotation of a grasped object from the marker field of a GelSight tactile sensor. Publishes rotation_detector/RotationState per tactile frame.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
