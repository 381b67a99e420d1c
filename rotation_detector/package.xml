<?xml version="1.0"?>
<package format="3">
  <name>rotation_detector</name>
  <version>0.1.0</version>
  <description>Detects and measures the rotation of a grasped object from the marker field of a GelSight tactile sensor. Publishes tactile_regrasp_msgs/RotationState per tactile frame.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>tactile_regrasp_msgs</depend>
  <build_depend>cv_bridge</build_depend>
  <exec_depend>cv_bridge</exec_depend>
  <depend>dynamic_reconfigure</depend>
  <depend>geometry_msgs</depend>
  <depend>libopencv-dev</depend>
  <build_depend>diagnostic_msgs</build_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <build_depend>diagnostic_updater</build_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <build_depend>image_transport</build_depend>
  <exec_depend>image_transport</exec_depend>
  <build_depend>nodelet</build_depend>
  <exec_depend>nodelet</exec_depend>
  <build_depend>pluginlib</build_depend>
  <exec_depend>pluginlib</exec_depend>
  <build_depend>roscpp</build_depend>
  <exec_depend>roscpp</exec_depend>
  <build_depend>std_srvs</build_depend>
  <exec_depend>std_srvs</exec_depend>
  <build_depend>rosbag</build_depend>
  <exec_depend>rosbag</exec_depend>
  <build_depend>sensor_msgs</build_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <depend>std_msgs</depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rospy</exec_depend>
  <test_depend>gtest</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-nose</test_depend>
  <test_depend>tactile_sim</test_depend>
  <exec_depend>gelsight_driver</exec_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>python3-opencv</test_depend>
  <exec_depend>roslib</exec_depend>
  <exec_depend>tactile_sim</exec_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
