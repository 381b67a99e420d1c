<!-- The rotation detector in a nodelet manager, optionally with the GelSight driver in the same manager
     (zero-copy images). Publishes /gelsight/rotation_state; rqt_image_view /gelsight/rotation_detector/debug_image. -->
<launch>
  <arg name="driver" default="true" doc="start the GelSight driver in the same manager"/>
  <arg name="source" default="/dev/video0" doc="GelSight source for the driver (device, URL, video, folder)"/>
  <arg name="crop" default="0.15" doc="driver border crop (0 for recordings already cropped)"/>
  <arg name="fps" default="0" doc="driver rate; 0 = the file's own, or 25"/>
  <arg name="loop" default="false" doc="driver: replay files in a loop"/>
  <arg name="wait_for_subscriber" default="false" doc="driver: hold a replay until image_raw has a subscriber"/>
  <arg name="image" default="image_raw" doc="image topic, relative to the namespace"/>
  <arg name="method" default="rigid" doc="rigid | paper"/>
  <arg name="rotation_threshold" default="0.0873" doc="rad (5 deg)"/>
  <arg name="expected_rate" default="25.0" doc="image rate diagnostics expect (fps)"/>
  <arg name="manager" default="gelsight_manager"/>
  <arg name="ns" default="gelsight"/>

  <group ns="$(arg ns)">
    <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
    <node if="$(arg driver)" pkg="nodelet" type="nodelet" name="gelsight_driver"
          args="load gelsight_driver/GelSightNodelet $(arg manager)" output="screen">
      <param name="source" value="$(arg source)"/>
      <param name="crop" type="double" value="$(arg crop)"/>
      <param name="fps" type="double" value="$(arg fps)"/>
      <param name="loop" value="$(arg loop)"/>
      <param name="wait_for_subscriber" value="$(arg wait_for_subscriber)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="rotation_detector"
          args="load rotation_detector/RotationDetectorNodelet $(arg manager)" output="screen">
      <remap from="image" to="$(arg image)"/>
      <param name="method" value="$(arg method)"/>
      <param name="rotation_threshold" type="double" value="$(arg rotation_threshold)"/>
      <param name="expected_rate" type="double" value="$(arg expected_rate)"/>
    </node>
  </group>
</launch>
