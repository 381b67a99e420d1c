<library path="lib/libgelsight_driver_nodelet">
  <class name="gelsight_driver/GelSightNodelet" type="gelsight_driver::GelSightNodelet" base_class_type="nodelet::Nodelet">
    <description>
      GelSight camera driver: reads a V4L2 camera, an MJPEG stream, a video file or an image folder (~source),
      crops and resizes the frames and publishes image_raw (bgr8, image_transport) and camera_info.
    </description>
  </class>
</library>
