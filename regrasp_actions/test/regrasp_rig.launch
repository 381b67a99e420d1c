<launch>
  <!-- The fixture of the regrasp rostests: the fake UR5e and WSG50 of tactile_sim, a scripted rotation
       detector / object (test/scripted_world.py), the GelSight frame on the finger in tf, and the server.
       The object lies where tactile_sim's sim_world.test puts it: centre (0.4919, 0.1333, 0.3379) in base_link,
       right below the fake UR's default grasp point with a 0.15 m TCP. -->
  <arg name="first_hold" default="3.0"/>
  <arg name="final_hold" default="5.0"/>
  <arg name="lift_speed" default="0.02"/>
  <arg name="approach_speed" default="0.1"/>
  <arg name="descend_speed" default="0.03"/>
  <arg name="direction_sign" default="0"/>

  <node pkg="tactile_sim" type="fake_ur_driver" name="fake_ur_driver">
    <param name="rate" value="125"/>
  </node>
  <node pkg="tactile_sim" type="fake_wsg_driver" name="wsg_50_driver">
    <param name="rate" value="50"/>
    <!-- As the real driver in polling mode: no status while a motion call blocks (the server must not take the
         silence for a lost driver). -->
    <param name="status_during_motion" value="false"/>
    <!-- Not remapped on purpose: its finger joints mix into /joint_states, which the server must ignore. -->
  </node>
  <!-- GelSight on the finger on tool0's -y side, looking along +y: x_gel = -x_tool, y_gel = z_tool (down),
       z_gel = y_tool. -->
  <node pkg="tf2_ros" type="static_transform_publisher" name="gelsight_tf"
        args="0 -0.015 0.15 0 0.70710678 0.70710678 0 tool0 gelsight_optical_frame"/>
  <node pkg="regrasp_actions" type="scripted_world.py" name="scripted_world">
    <rosparam param="object">{x: 0.4919, y: 0.1333, z: 0.3379, yaw: 0.0, length: 0.25, width: 0.03, height: 0.03}</rosparam>
    <param name="tcp_offset" value="0.15"/>
  </node>
  <node pkg="regrasp_actions" type="regrasp_server" name="regrasp_server" output="screen">
    <param name="first_hold" value="$(arg first_hold)"/>
    <param name="final_hold" value="$(arg final_hold)"/>
    <param name="lift_speed" value="$(arg lift_speed)"/>
    <param name="approach_speed" value="$(arg approach_speed)"/>
    <param name="descend_speed" value="$(arg descend_speed)"/>
    <param name="direction_sign" value="$(arg direction_sign)"/>
  </node>
</launch>
