<library path="lib/librotation_detector_nodelet">
  <class name="rotation_detector/RotationDetectorNodelet" type="rotation_detector::RotationDetectorNodelet"
         base_class_type="nodelet::Nodelet">
    <description>
      Detects and measures the rotation of a grasped object from GelSight images (image): publishes
      tactile_regrasp_msgs/RotationState on rotation_state for every frame, ~debug_image while subscribed,
      /diagnostics, and offers ~reset (std_srvs/Trigger).
    </description>
  </class>
</library>
