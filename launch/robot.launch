<!-- The lab robot: UR5e (ur_robot_driver), WSG50 (wsg_50_driver), Azure Kinect above the table
     (azure_kinect_ros_driver), the GelSight on a finger (gelsight_driver), the cell's static transforms
     (config/cell.yaml) and the stack of stack.launch (the same as in sim.launch). README.md: bringup step by step.
       roslaunch tactile_regrasp robot.launch                            # everything
       roslaunch tactile_regrasp robot.launch kinematics_config:=$HOME/ur5e_calibration.yaml
       roslaunch tactile_regrasp robot.launch ur:=false wsg:=false kinect:=false   # GelSight + detector only
     Each driver is only looked up when it is enabled: a disabled driver needs no package. An enabled driver whose
     package is missing stops the launch at once with "Resource not found: The following package was not found
     in <arg name="..._launch" ... doc="... install ...">", the doc naming what to install. -->
<launch>
  <!-- UR5e: Universal_Robots_ROS_Driver (apt ros-noetic-ur-robot-driver, or source) -->
  <arg name="ur" default="true" doc="start ur_robot_driver's ur5e_bringup.launch"/>
  <arg name="robot_ip" default="192.168.1.102" doc="UR5e controller IP"/>
  <arg name="kinematics_config" default=""
       doc="calibration YAML from ur_calibration, for the driver and the regrasp server; empty = the driver's default (ur_description's nominal UR5e) and the server's nominal UR5e"/>
  <!-- WSG50: nalt/wsg50-ros-pkg (source only), node wsg_50_driver -->
  <arg name="wsg" default="true" doc="start wsg_50_driver (it homes the gripper on start)"/>
  <arg name="wsg_ip" default="192.168.1.20"/>
  <arg name="wsg_port" default="1000"/>
  <arg name="wsg_protocol" default="tcp" doc="tcp | udp"/>
  <arg name="wsg_com_mode" default="polling" doc="polling (services move/grasp/release, what the server calls) | script | auto_update"/>
  <arg name="wsg_rate" default="50" doc="Hz, status polling"/>
  <arg name="wsg_grasping_force" default="0" doc="N, force limit set at start; 0 = leave it (the server sets its force before every grasp)"/>
  <arg name="wsg_status" default="false"
       doc="true: the driver publishes status (the server judges grasps by width and force, liveness from the topic); false (default): nalt's driver as released, which publishes none in polling mode whatever the GCC since 5 (Ubuntu 20.04's 9 too; tactile_sim/README.md): the server goes by the calls' answers and probes the driver between them. Set true only for a driver patched to publish status"/>
  <!-- Azure Kinect: microsoft/Azure_Kinect_ROS_Driver (source, with the Azure Kinect Sensor SDK) -->
  <arg name="kinect" default="true" doc="start azure_kinect_ros_driver's driver.launch in namespace k4a (/k4a/points2)"/>
  <arg name="kinect_fps" default="5" doc="5 | 15 | 30"/>
  <!-- GelSight: gelsight_driver (this repository) -->
  <arg name="gelsight" default="true" doc="start the GelSight driver nodelet (/gelsight/image_raw)"/>
  <arg name="gelsight_source" default="/dev/video0" doc="V4L2 device (/dev/v4l/by-id/... is stable), stream URL, video file or image folder"/>
  <arg name="gelsight_fps" default="0" doc="0 = the file's own rate, 25 for cameras"/>
  <arg name="gelsight_crop" default="0.15" doc="border fraction cut off (0.15 for a raw GelSight Mini, 0 for cropped recordings)"/>
  <arg name="gelsight_width" default="320"/>
  <arg name="gelsight_height" default="240"/>
  <arg name="gelsight_loop" default="false" doc="replay files in a loop"/>
  <arg name="gelsight_camera_info_url" default=""/>
  <arg name="expected_rate" default="25.0" doc="GelSight fps the detector's diagnostics expect (Mini 25, R1.5 30)"/>
  <!-- the cell and the stack -->
  <arg name="cell_config" default="$(find tactile_regrasp)/config/cell.yaml" doc="static transforms of the cell"/>
  <arg name="detector" default="true"/>
  <arg name="object_size" default="true"/>
  <arg name="server" default="true"/>
  <arg name="method" default="rigid" doc="detector: rigid | paper"/>
  <arg name="size_method" default="extent" doc="object_size: extent | paper"/>
  <arg name="policy" default="secant" doc="secant | paper"/>
  <arg name="max_attempts" default="" doc="attempts per goal; empty = the server's max_attempts (6)"/>
  <arg name="tcp_offset" default="0.15" doc="m from tool0 to the point between the fingertips (measure it)"/>
  <arg name="server_params" default="$(find tactile_regrasp)/config/regrasp_server.yaml"/>
  <arg name="rviz" default="false"/>

  <!-- UR5e. The package is looked up (and its absence reported with the doc below) only with ur:=true. -->
  <group if="$(arg ur)">
    <arg name="ur_bringup_launch" value="$(find ur_robot_driver)/launch/ur5e_bringup.launch"
         doc="ur:=true needs ur_robot_driver (Universal_Robots_ROS_Driver): sudo apt install ros-noetic-ur-robot-driver ros-noetic-ur-calibration, or build github.com/UniversalRobots/Universal_Robots_ROS_Driver from source; or pass ur:=false"/>
    <include if="$(eval kinematics_config != '')" file="$(arg ur_bringup_launch)">
      <arg name="robot_ip" value="$(arg robot_ip)"/>
      <arg name="kinematics_config" value="$(arg kinematics_config)"/>
    </include>
    <!-- No calibration given: the driver's own default (ur_description's nominal UR5e kinematics). -->
    <include unless="$(eval kinematics_config != '')" file="$(arg ur_bringup_launch)">
      <arg name="robot_ip" value="$(arg robot_ip)"/>
    </include>
  </group>

  <!-- WSG50, on the node name the server expects (/wsg_50_driver/...). Its absolute /joint_states would mix with
       the UR's: remapped. -->
  <group if="$(arg wsg)">
    <arg name="wsg_50_driver_path" value="$(find wsg_50_driver)"
         doc="wsg:=true needs wsg_50_driver (github.com/nalt/wsg50-ros-pkg, built from source in this catkin workspace; not on apt); or pass wsg:=false"/>
    <node pkg="wsg_50_driver" type="wsg_50_ip" name="wsg_50_driver" output="screen">
      <param name="ip" type="string" value="$(arg wsg_ip)"/>
      <param name="port" type="int" value="$(arg wsg_port)"/>
      <param name="protocol" type="string" value="$(arg wsg_protocol)"/>
      <param name="com_mode" type="string" value="$(arg wsg_com_mode)"/>
      <param name="rate" type="double" value="$(arg wsg_rate)"/>
      <param name="grasping_force" type="double" value="$(arg wsg_grasping_force)"/>
      <remap from="/joint_states" to="/wsg_50_driver/joint_states"/>
    </node>
  </group>

  <!-- Azure Kinect in namespace k4a: /k4a/points2 in depth_camera_link; its URDF (robot_description, relative:
       /k4a/robot_description) and robot_state_publisher stay in k4a, away from the UR's. -->
  <group if="$(arg kinect)" ns="k4a">
    <arg name="k4a_driver_launch" value="$(find azure_kinect_ros_driver)/launch/driver.launch"
         doc="kinect:=true needs azure_kinect_ros_driver (github.com/microsoft/Azure_Kinect_ROS_Driver, melodic branch, built from source with the Azure Kinect Sensor SDK 1.4: libk4a1.4-dev); or pass kinect:=false"/>
    <include file="$(arg k4a_driver_launch)">
      <arg name="depth_mode" value="NFOV_UNBINNED"/>
      <arg name="point_cloud" value="true"/>
      <arg name="rgb_point_cloud" value="false"/>
      <arg name="fps" value="$(arg kinect_fps)"/>
    </include>
  </group>

  <!-- The GelSight driver in the rotation detector's nodelet manager (/gelsight/gelsight_manager, started by
       stack.launch -> detector.launch): images reach the detector without a copy. Without the detector it runs
       in a manager of its own. -->
  <include if="$(arg gelsight)" file="$(find gelsight_driver)/launch/gelsight.launch">
    <arg name="ns" value="gelsight"/>
    <arg name="manager" value="gelsight_manager"/>
    <arg name="external_manager" value="$(arg detector)"/>
    <arg name="source" value="$(arg gelsight_source)"/>
    <arg name="fps" value="$(arg gelsight_fps)"/>
    <arg name="crop" value="$(arg gelsight_crop)"/>
    <arg name="width" value="$(arg gelsight_width)"/>
    <arg name="height" value="$(arg gelsight_height)"/>
    <arg name="loop" value="$(arg gelsight_loop)"/>
    <arg name="camera_info_url" value="$(arg gelsight_camera_info_url)"/>
  </include>

  <!-- base_link -> camera_base and tool0 -> gelsight_optical_frame, from the cell YAML. -->
  <node pkg="tactile_regrasp" type="static_transforms" name="cell_transforms" output="screen" required="true">
    <rosparam command="load" file="$(arg cell_config)"/>
    <param name="transforms_name" value="$(arg cell_config)"/>
  </node>

  <include file="$(find tactile_regrasp)/stack.launch">
    <arg name="points" value="/k4a/points2"/>
    <arg name="expected_rate" value="$(arg expected_rate)"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="size_method" value="$(arg size_method)"/>
    <arg name="policy" value="$(arg policy)"/>
    <arg name="max_attempts" value="$(arg max_attempts)"/>
    <arg name="tcp_offset" value="$(arg tcp_offset)"/>
    <arg name="server_params" value="$(arg server_params)"/>
    <arg name="kinematics_config" value="$(arg kinematics_config)"/>
    <arg name="detector" value="$(arg detector)"/>
    <arg name="object_size" value="$(arg object_size)"/>
    <arg name="server" value="$(arg server)"/>
  </include>

  <param name="/regrasp_server/gripper_status" value="$(arg wsg_status)"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find tactile_regrasp)/config/regrasp.rviz"/>
</launch>
