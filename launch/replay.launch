<!-- A recorded bag through the rotation detector (stack.launch without the size estimator and the server), on the
     bag's clock (/use_sim_time, rosbag play clock). Publishes /gelsight/rotation_state and
     /gelsight/rotation_detector/debug_image. Headless by default; the launch ends with the bag.
       roslaunch tactile_regrasp replay.launch bag:=/data/grasp_0000.bag
       roslaunch tactile_regrasp replay.launch bag:=grasp.bag rate:=0.5 image_view:=true
       roslaunch tactile_regrasp replay.launch bag:=grasp.bag image_topic:=/camera/image_raw method:=paper rviz:=true -->
<launch>
  <arg name="bag" doc="bag file (absolute, or relative to the directory roslaunch is started in)"/>
  <arg name="rate" default="1.0" doc="playback rate factor"/>
  <arg name="start" default="0.0" doc="s into the bag"/>
  <arg name="loop" default="false"/>
  <arg name="image_topic" default="/gelsight/image_raw" doc="the GelSight image topic in the bag (played on /gelsight/image_raw)"/>
  <arg name="method" default="rigid" doc="detector: rigid | paper"/>
  <arg name="expected_rate" default="25.0" doc="recording fps the detector's diagnostics expect (Mini 25, R1.5 30)"/>
  <arg name="rviz" default="false" doc="rviz with config/regrasp.rviz (debug image, markers)"/>
  <arg name="image_view" default="false" doc="rqt_image_view on the debug image"/>
  <arg name="exit_at_end" default="$(eval not (loop or rviz or image_view))"
       doc="end the launch when the bag is played out (default: headless and not looping)"/>

  <arg name="bag_path" value="$(eval str(bag) if str(bag).startswith('/') else optenv('PWD', '.') + '/' + str(bag))"/>
  <arg name="loop_flag" value="$(eval '--loop' if loop else '')"/>

  <param name="/use_sim_time" value="true"/>

  <!-- Waits for the detector's subscription, so that it sees every frame from the first (its reference). -->
  <node pkg="rosbag" type="play" name="player" output="screen" required="$(arg exit_at_end)"
        args="--clock --rate=$(arg rate) --start=$(arg start) $(arg loop_flag) --wait-for-subscribers $(arg bag_path) --topics $(arg image_topic)">
    <remap from="$(arg image_topic)" to="/gelsight/image_raw"/>
  </node>

  <include file="$(find tactile_regrasp)/stack.launch">
    <arg name="method" value="$(arg method)"/>
    <arg name="expected_rate" value="$(arg expected_rate)"/>
    <arg name="object_size" value="false"/>
    <arg name="server" value="false"/>
  </include>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find tactile_regrasp)/config/regrasp.rviz"/>
  <node if="$(arg image_view)" pkg="rqt_image_view" type="rqt_image_view" name="image_view"
        args="/gelsight/rotation_detector/debug_image"/>
</launch>
