<?xml version="1.0"?>
<package format="3">
  <name>object_size</name>
  <version>0.1.0</version>
  <description>Measures the length, width, height and centre pose of the object on the table from an RGB-D point cloud (table plane by RANSAC, Euclidean clusters, principal axis, percentile extent). Publishes tactile_regrasp_msgs/ObjectDimensions.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>tactile_regrasp_msgs</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <build_depend>sensor_msgs</build_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <build_depend>visualization_msgs</build_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <build_depend>diagnostic_msgs</build_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <build_depend>diagnostic_updater</build_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <depend>dynamic_reconfigure</depend>
  <build_depend>nodelet</build_depend>
  <exec_depend>nodelet</exec_depend>
  <build_depend>pluginlib</build_depend>
  <exec_depend>pluginlib</exec_depend>
  <build_depend>roscpp</build_depend>
  <exec_depend>roscpp</exec_depend>
  <build_depend>pcl_conversions</build_depend>
  <exec_depend>pcl_conversions</exec_depend>
  <build_depend>tf2</build_depend>
  <exec_depend>tf2</exec_depend>
  <build_depend>tf2_eigen</build_depend>
  <exec_depend>tf2_eigen</exec_depend>
  <build_depend>tf2_ros</build_depend>
  <exec_depend>tf2_ros</exec_depend>
  <depend>libpcl-all-dev</depend>
  <depend>eigen</depend>

  <exec_depend>rospy</exec_depend>
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>tactile_sim</test_depend>
  <test_depend>tactile_regrasp_common</test_depend>
  <test_depend>pcl_ros</test_depend>

  <test_depend>python3-numpy</test_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
