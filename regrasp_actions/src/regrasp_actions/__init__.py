"""regrasp_actions: the pure-Python core of the Regrasp action (no ROS imports here).

- `regrasp_actions.policy`: where to grasp next along the object's principal axis (paper and secant policies).
- `regrasp_actions.ur5e_kinematics`: UR5e forward / analytic inverse kinematics and straight-line sampling.
- `regrasp_actions.geometry`: quaternions, the top-down grasp pose, the sensor-to-axis direction sign.
- `regrasp_actions.trajectory`: trapezoidal timing of joint paths.
- `regrasp_actions.episode`: one Regrasp goal (attempts, phases, failure paths) over injected interfaces.

The ROS layer (imports rospy): `arm` (UR5e), `gripper` (WSG50), `detector` (rotation_state), `server`.
"""
