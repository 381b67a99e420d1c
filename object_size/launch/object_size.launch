<!-- The object size estimator as a nodelet, in its own manager or in an existing one (e.g. the Kinect driver's,
     for zero-copy clouds). Publishes <ns>/object; rviz: add a MarkerArray on <ns>/object_size/markers. -->
<launch>
  <arg name="points" default="/points2" doc="PointCloud2 topic (the Azure Kinect driver's points2)"/>
  <arg name="target_frame" default="" doc="frame of the output; empty = the cloud's"/>
  <arg name="up_frame" default="" doc="frame whose +z is up (e.g. base_link); empty = the up parameter"/>
  <arg name="method" default="extent" doc="extent | paper"/>
  <arg name="manager" default="object_size_manager" doc="nodelet manager to load into"/>
  <arg name="start_manager" default="true" doc="start that manager here"/>
  <arg name="params" default="$(find object_size)/launch/defaults.yaml" doc="YAML with the estimator's parameters"/>
  <arg name="ns" default="/" doc="namespace of object and of the nodelet"/>

  <group ns="$(arg ns)">
    <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager"
          output="screen"/>
    <node pkg="nodelet" type="nodelet" name="object_size" args="load object_size/ObjectSizeNodelet $(arg manager)"
          output="screen">
      <remap from="points" to="$(arg points)"/>
      <rosparam command="load" file="$(arg params)"/>
      <param name="target_frame" value="$(arg target_frame)"/>
      <param name="up_frame" value="$(arg up_frame)"/>
      <param name="method" value="$(arg method)"/>
    </node>
  </group>
</launch>
