<!-- Replays a GelSight video through the driver nodelet and shows the frame rate (make demo, until the
     simulated lab exists). Default: a real GelSight Mini recording, already cropped to 320x240. -->
<launch>
  <arg name="video" doc="GelSight video file or image folder to replay"/>
  <arg name="fps" default="0" doc="0 = the video's own rate"/>
  <arg name="crop" default="0" doc="0 for recordings that are already cropped; 0.15 for raw GelSight Mini frames"/>
  <arg name="loop" default="false"/>
  <arg name="monitor" default="true" doc="print frames, rate and size once a second"/>

  <include file="$(find gelsight_driver)/launch/gelsight.launch">
    <arg name="source" value="$(arg video)"/>
    <arg name="fps" value="$(arg fps)"/>
    <arg name="crop" value="$(arg crop)"/>
    <arg name="loop" value="$(arg loop)"/>
    <!-- Every frame of the recording is shown: the replay starts when the monitor has subscribed. -->
    <arg name="wait_for_subscriber" value="true"/>
  </include>
  <node if="$(arg monitor)" pkg="gelsight_driver" type="frame_monitor" name="frame_monitor"
        args="/gelsight/image_raw --idle 3" output="screen" required="true"/>
</launch>
