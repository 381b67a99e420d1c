<?xml version="1.0"?>
<package format="3">
  <name>regrasp_actions</name>
  <version>0.1.0</version>
  <description>The Regrasp action: grasp, lift while watching the tactile rotation, put back and regrasp closer to the centre of gravity until the grasp holds. Drives the UR (FollowJointTrajectory) and WSG50 (wsg_50_driver services) drivers.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>tactile_regrasp_msgs</exec_depend>
  <exec_depend>tactile_regrasp_common</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>wsg_50_common</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>

  <test_depend>python3-rospkg</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>python3-nose</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>tactile_sim</test_depend>
  <exec_depend>tactile_sim</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>roslib</exec_depend>
  <test_depend>wsg_50_driver</test_depend>
</package>
