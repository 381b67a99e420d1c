<?xml version="1.0"?>
<package format="3">
  <name>object_size</name>
  <version>0.1.0</version>
  <description>Measures the length, width, height and centre pose of the object on the table from an RGB-D point cloud. Publishes object_size/ObjectDimensions.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
