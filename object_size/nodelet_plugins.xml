<library path="lib/libobject_size_nodelet">
  <class name="object_size/ObjectSizeNodelet" type="object_size::ObjectSizeNodelet" base_class_type="nodelet::Nodelet">
    <description>
      Measures the object on the table from an RGB-D cloud (points): publishes tactile_regrasp_msgs/ObjectDimensions on
      object (length, width, height, centre pose, table plane) in ~target_frame, ~markers, ~object_points and
      ~table_points while subscribed, and /diagnostics.
    </description>
  </class>
</library>
