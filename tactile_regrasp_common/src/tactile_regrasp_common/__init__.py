"""ROS-free Python shared by the stack's packages (numpy only), one copy of each.

- `transforms`: quaternions (x, y, z, w, as geometry_msgs), roll-pitch-yaw (URDF / tf), 4x4 poses, slerp.
- `ur5e`: the UR5e's joint names, nominal DH table, the base_link -> base turn and the DH link transform.
- `testing`: the tests' and tools' polling (`wait_for`) and free TCP port.
"""
