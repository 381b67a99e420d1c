<!-- The stack itself, the same on the robot and in the simulated lab: the rotation detector on the GelSight
     images (/gelsight/image_raw -> /gelsight/rotation_state), the size estimator on the RGB-D cloud (-> /object
     in base_link) and the regrasp action server (/regrasp). Included by robot.launch and sim.launch. -->
<launch>
  <arg name="points" default="/points2" doc="the RGB-D cloud (Azure Kinect points2)"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="expected_rate" default="25.0" doc="GelSight fps the detector's diagnostics expect"/>
  <arg name="method" default="rigid" doc="detector: rigid | paper"/>
  <arg name="size_method" default="extent" doc="object_size: extent | paper"/>
  <arg name="policy" default="secant" doc="secant | paper"/>
  <arg name="max_attempts" default="" doc="attempts per goal; empty = the server's max_attempts (6)"/>
  <arg name="tcp_offset" default="0.15" doc="m from tool0 to the point between the fingertips"/>
  <arg name="server_params" default="$(find tactile_regrasp)/config/regrasp_server.yaml"/>
  <arg name="server_overrides" default="" doc="a second YAML of server parameters loaded over server_params (tests)"/>
  <arg name="kinematics_config" default="" doc="server: UR calibration YAML (ur_calibration); empty = nominal UR5e"/>
  <arg name="detector" default="true"/>
  <arg name="object_size" default="true"/>
  <arg name="server" default="true"/>

  <include if="$(arg detector)" file="$(find rotation_detector)/launch/detector.launch">
    <arg name="driver" value="false"/>
    <arg name="ns" value="gelsight"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="expected_rate" value="$(arg expected_rate)"/>
  </include>
  <include if="$(arg object_size)" file="$(find object_size)/launch/object_size.launch">
    <arg name="points" value="$(arg points)"/>
    <arg name="target_frame" value="$(arg base_frame)"/>
    <arg name="up_frame" value="$(arg base_frame)"/>
    <arg name="method" value="$(arg size_method)"/>
  </include>
  <node if="$(arg server)" pkg="regrasp_actions" type="regrasp_server" name="regrasp_server" output="screen">
    <rosparam command="load" file="$(arg server_params)"/>
    <rosparam if="$(eval server_overrides != '')" command="load" file="$(arg server_overrides)"/>
    <param name="policy" value="$(arg policy)"/>
    <param if="$(eval max_attempts != '')" name="max_attempts" value="$(arg max_attempts)"/>
    <param name="tcp_offset" value="$(arg tcp_offset)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param if="$(eval kinematics_config != '')" name="kinematics_config" value="$(arg kinematics_config)"/>
    <param name="detector_reset_service" value="/gelsight/rotation_detector/reset"/>
    <remap from="rotation_state" to="/gelsight/rotation_state"/>
    <remap from="object" to="/object"/>
  </node>
</launch>
