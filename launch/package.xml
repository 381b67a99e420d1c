<?xml version="1.0"?>
<package format="3">
  <name>tactile_regrasp</name>
  <version>0.1.0</version>
  <description>Bringup of the tactile regrasp stack: launch files for the lab robot, the simulated lab and bag replay, their configuration, and system-level tests.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>gelsight_driver</exec_depend>
  <exec_depend>nodelet</exec_depend>
  <exec_depend>rotation_detector</exec_depend>
  <exec_depend>object_size</exec_depend>
  <exec_depend>regrasp_actions</exec_depend>
  <exec_depend>tactile_regrasp_msgs</exec_depend>
  <exec_depend>tactile_regrasp_common</exec_depend>
  <exec_depend>tactile_sim</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-catkin-pkg</test_depend>
  <test_depend>python3-rospkg</test_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>rosnode</test_depend>
  <test_depend>control_msgs</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>std_msgs</test_depend>
  <test_depend>std_srvs</test_depend>
  <test_depend>trajectory_msgs</test_depend>
  <test_depend>wsg_50_common</test_depend>
  <test_depend>wsg_50_driver</test_depend>
</package>
