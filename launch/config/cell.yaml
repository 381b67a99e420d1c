# The lab cell's static transforms, published by scripts/static_transforms (robot.launch, arg cell_config).
# Lengths in m. Each entry has either quaternion: [x, y, z, w] (a unit quaternion) or rpy: [roll, pitch, yaw] (rad,
# fixed axes x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll), as tf and URDF). A bad entry stops the node with a fatal
# error naming it. Copy this file for another cell and pass it: roslaunch tactile_regrasp robot.launch cell_config:=...
#
# tf tree on the robot (who publishes what):
#   base_link -> ... -> tool0      ur_robot_driver's robot_state_publisher (UR description, calibrated kinematics)
#   base_link -> camera_base       this file (where the Azure Kinect is mounted on the cell)
#   camera_base -> depth_camera_link, rgb_camera_link, imu_link
#                                  azure_kinect_ros_driver (its URDF and the sensor's factory calibration);
#                                  /k4a/points2 is in depth_camera_link (rgb_point_cloud false)
#   tool0 -> gelsight_optical_frame  this file (the GelSight on the finger); the regrasp server reads its z axis
#                                  to know which way a measured rotation turns the object (direction_sign 0)
transforms:
  # Azure Kinect above the table, nominal: its depth camera 1 m above the table top at (0.6, 0) in base_link,
  # looking straight down, image right along -y, image down along -x (the robot at the bottom of the image):
  # the pose of tactile_sim's fake Kinect (base_link -> depth_camera_link (0.6, 0, 1), rpy (pi, 0, -pi/2)).
  # The driver puts depth_camera_link 1.8 mm above camera_base and tilted 6 deg down from camera_base's x axis
  # (x out of the front face, z up, REP-103), so the housing is pitched 84 deg (x down, z towards +x of
  # base_link). Measure the real mount (or hand-eye calibrate the camera against the arm) and replace these.
  - parent: base_link
    child: camera_base
    xyz: [0.5982, 0.0, 0.9998]
    quaternion: [0.0, 0.6691306, 0.0, 0.7431448]   # rpy [0, 1.4660766, 0]: pitch 84 deg

  # GelSight on the WSG50 finger on tool0's -y side, 0.15 m down tool0's z (the fingertips, tcp_offset), its gel
  # facing the object along +y: x_gel = -x_tool0, y_gel = z_tool0, z_gel = y_tool0. The same mount as the
  # simulated lab (tactile_sim sim_world's gel_mount_xyz / gel_mount_quaternion). On the other finger (+y side,
  # facing -y, same image "down" along the finger) it would be xyz [0, 0.015, 0.15], quaternion
  # [0.7071068, 0, 0, 0.7071068]. Check with rosrun tf2_ros tf2_echo tool0 gelsight_optical_frame.
  - parent: tool0
    child: gelsight_optical_frame
    xyz: [0.0, -0.015, 0.15]
    quaternion: [0.0, 0.7071068, 0.7071068, 0.0]
