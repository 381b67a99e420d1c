<!-- The simulated lab (tactile_sim: fake UR5e, fake WSG50, simulated GelSight world, fake Azure Kinect) with the
     same detector, size estimator and regrasp server as robot.launch, unchanged. The object's centre of gravity
     is hidden from the stack: only the world knows cog_offset. Send a goal:
       rostopic pub -1 /regrasp/goal tactile_regrasp_msgs/RegraspActionGoal '{}'    (or scripts/demo, make demo) -->
<launch>
  <!-- the object on the table (base_link; yaw 0 = its axis along x) -->
  <arg name="shape" default="bar" doc="bar | box | cylinder"/>
  <arg name="length" default="0.25"/>
  <arg name="width" default="0.03"/>
  <arg name="height" default="0.03"/>
  <arg name="x" default="0.49"/>
  <arg name="y" default="0.13"/>
  <arg name="yaw" default="0.0"/>
  <arg name="mass" default="0.3" doc="kg"/>
  <arg name="cog_offset" default="0.04" doc="m from the geometric centre along +axis (hidden from the stack)"/>
  <arg name="friction" default="0.9"/>
  <arg name="table_height" default="0.0" doc="m, table top in base_link"/>
  <arg name="physics" default="gel"
       doc="grasp physics: gel (dynamic stick-slip, load ramp) | pivot (quasi-static, the bar pivoting on the table)"/>
  <arg name="stop_duration" default="0.5"
       doc="s the fake UR takes to decelerate on a cancel (ur_robot_driver's stop_trajectory_duration)"/>
  <arg name="sensor" default="mini" doc="simulated GelSight: mini (320x240 at 25 fps) | r15 (640x480 at 30 fps)"/>
  <arg name="seed" default="0"/>
  <arg name="kinect_rate" default="2.0" doc="Hz of the simulated Kinect's clouds (its ray casting is the lab's largest CPU load)"/>
  <arg name="wsg" default="fake"
       doc="fake (tactile_sim's fake_wsg_driver) | driver (the real wsg_50_driver on tactile_sim's WSG50 emulator)"/>
  <!-- the stack -->
  <arg name="policy" default="secant" doc="secant | paper"/>
  <arg name="max_attempts" default="" doc="attempts per goal; empty = the server's max_attempts (6)"/>
  <arg name="method" default="rigid" doc="detector: rigid | paper"/>
  <arg name="size_method" default="extent" doc="object_size: extent | paper"/>
  <arg name="rviz" default="false"/>
  <arg name="server_overrides" default="" doc="YAML of regrasp_server parameters over config/regrasp_server.yaml"/>

  <rosparam param="/tactile_sim/object" subst_value="true">
    {shape: $(arg shape), length: $(arg length), width: $(arg width), height: $(arg height), x: $(arg x),
     y: $(arg y), yaw: $(arg yaw), mass: $(arg mass), cog_offset: $(arg cog_offset), friction: $(arg friction)}
  </rosparam>

  <!-- The robot's stand-ins, on the real drivers' names. -->
  <node pkg="tactile_sim" type="fake_ur_driver" name="fake_ur_driver" output="screen">
    <param name="rate" value="125"/>
    <param name="stop_duration" value="$(arg stop_duration)"/>
  </node>
  <node if="$(eval wsg == 'fake')" pkg="tactile_sim" type="fake_wsg_driver" name="wsg_50_driver" output="screen">
    <param name="rate" value="50"/>
    <remap from="/joint_states" to="/wsg_50_driver/joint_states"/>
  </node>
  <!-- wsg:=driver: the real wsg_50_driver (polling, as robot.launch starts it) on tactile_sim's WSG50 emulator, on a
       free port that the launch-prefix hands the driver once the emulator has bound it. -->
  <group if="$(eval wsg == 'driver')">
    <arg name="wsg_50_driver_path" value="$(find wsg_50_driver)"
         doc="wsg:=driver needs wsg_50_driver (github.com/nalt/wsg50-ros-pkg, built from source; tactile_sim/README.md)"/>
    <node pkg="tactile_sim" type="wsg50_emulator" name="wsg50_emulator" output="screen">
      <param name="port" value="0"/>
      <param name="bound_port" value="0"/>
      <param name="rate" value="50"/>
    </node>
    <node pkg="wsg_50_driver" type="wsg_50_ip" name="wsg_50_driver" output="screen"
          launch-prefix="$(find tactile_sim)/scripts/wsg50_emulator_port /wsg50_emulator/bound_port">
      <param name="ip" type="string" value="127.0.0.1"/>
      <param name="port" type="int" value="0"/>
      <param name="protocol" type="string" value="tcp"/>
      <param name="com_mode" type="string" value="polling"/>
      <param name="rate" type="double" value="50"/>
      <param name="grasping_force" type="double" value="0"/>
      <remap from="/joint_states" to="/wsg_50_driver/joint_states"/>
    </node>
  </group>
  <!-- Publishes the GelSight's images (/gelsight/image_raw) and its mount tool0 -> gelsight_optical_frame. -->
  <node pkg="tactile_sim" type="sim_world" name="sim_world" output="screen">
    <param name="physics" value="$(arg physics)"/>
    <param name="sensor" value="$(arg sensor)"/>
    <param name="table_height" value="$(arg table_height)"/>
    <param name="tcp_length" value="0.15"/>
    <param name="seed" value="$(arg seed)"/>
    <param if="$(eval wsg == 'driver')" name="wsg_status_topic" value="/wsg50_emulator/fingers"/>
  </node>
  <group ns="k4a">
    <node pkg="tactile_sim" type="fake_kinect" name="fake_kinect" output="screen">
      <param name="table_height" value="$(arg table_height)"/>
      <param name="rate" value="$(arg kinect_rate)"/>
      <param name="seed" value="$(arg seed)"/>
    </node>
  </group>

  <include file="$(find tactile_regrasp)/stack.launch">
    <arg name="points" value="/k4a/points2"/>
    <arg name="expected_rate" value="$(eval 25.0 if arg('sensor') == 'mini' else 30.0)"/>
    <arg name="policy" value="$(arg policy)"/>
    <arg name="max_attempts" value="$(arg max_attempts)"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="size_method" value="$(arg size_method)"/>
    <arg name="tcp_offset" value="0.15"/>
    <arg name="server_overrides" value="$(arg server_overrides)"/>
  </include>

  <!-- nalt's driver built with GCC >= 5 publishes no status in polling mode (tactile_sim/README.md) -->
  <param if="$(eval wsg == 'driver')" name="/regrasp_server/gripper_status" value="false"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find tactile_regrasp)/config/regrasp.rviz"/>
</launch>
