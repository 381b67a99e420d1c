<?xml version="1.0"?>
<package format="3">
  <name>gelsight_driver</name>
  <version>0.1.0</version>
  <description>GelSight tactile sensor camera driver (nodelet and node): V4L2/UVC cameras such as the GelSight Mini, MJPEG streams, video files and image folders, cropped and resized and published as image_raw (bgr8) and camera_info.</description>
  <maintainer email="tactile-regrasp@example.org">Tactile regrasp developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>camera_info_manager</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>image_transport</depend>
  <depend>libjpeg</depend>
  <depend>libopencv-dev</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rospy</exec_depend>

  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>

  <test_depend>roslib</test_depend>
  <test_depend>tactile_regrasp_common</test_depend>
  <test_depend>python3-rospkg</test_depend>
  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
