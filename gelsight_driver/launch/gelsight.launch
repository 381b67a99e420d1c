<!-- The GelSight driver as a nodelet in namespace gelsight: /gelsight/image_raw, /gelsight/camera_info.
     Defaults fit a GelSight Mini on /dev/video0; a video file or image folder replays instead. -->
<launch>
  <arg name="source" default="/dev/video0" doc="V4L2 device (path or index), stream URL, video file or image folder"/>
  <arg name="fps" default="0" doc="frames per second; 0 = the file's own rate, or 25 for cameras"/>
  <arg name="loop" default="false" doc="replay files in a loop"/>
  <arg name="width" default="320" doc="output width (0 with height 0 = keep the cropped size)"/>
  <arg name="height" default="240"/>
  <arg name="crop" default="0.15" doc="border fraction cut from each side (0.15 for a raw GelSight Mini)"/>
  <arg name="frame_id" default="gelsight_optical_frame"/>
  <arg name="camera_info_url" default="" doc="calibration file URL, e.g. file:///path/gelsight.yaml"/>
  <arg name="manager" default="gelsight_manager" doc="nodelet manager to load into (started here unless external)"/>
  <arg name="external_manager" default="false" doc="true: load into a manager started elsewhere"/>
  <arg name="wait_for_subscriber" default="false" doc="replays: hold the first frame until image_raw has a subscriber"/>
  <arg name="ns" default="gelsight"/>

  <group ns="$(arg ns)">
    <node unless="$(arg external_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager"
          output="screen"/>
    <node pkg="nodelet" type="nodelet" name="gelsight_driver"
          args="load gelsight_driver/GelSightNodelet $(arg manager)" output="screen">
      <param name="source" value="$(arg source)"/>
      <param name="fps" type="double" value="$(arg fps)"/>
      <param name="loop" value="$(arg loop)"/>
      <param name="width" type="int" value="$(arg width)"/>
      <param name="height" type="int" value="$(arg height)"/>
      <param name="crop" type="double" value="$(arg crop)"/>
      <param name="frame_id" value="$(arg frame_id)"/>
      <param name="camera_info_url" value="$(arg camera_info_url)"/>
      <param name="wait_for_subscriber" value="$(arg wait_for_subscriber)"/>
    </node>
  </group>
</launch>
