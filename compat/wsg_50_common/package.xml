<?xml version="1.0"?>
<package format="3">
  <name>wsg_50_common</name>
  <version>0.1.0</version>
  <description>Compatible definitions of the wsg_50_common messages and services of the Weiss WSG50 driver (nalt/wsg50-ros-pkg; same names and md5sums). Built only where the real wsg_50_common is not installed; see the top-level CMakeLists.txt.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
</package>
