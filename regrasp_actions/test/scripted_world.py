#!/usr/bin/env python3
"""Test helper: a scripted rotation detector and object for the regrasp rostests (no rendering, no physics).

- `rotation_state` (RotationState) at `~rate` (25 Hz): NO_CONTACT until the WSG reports holding (force > 0 on
  /wsg_50_driver/status), then CONTACT for `~contact_frames`, then STABLE. Once the TCP has risen 1 mm above
  where it closed, after `~onset_frames` lifting frames the angle is slope * (cog - s) * sensor sign (s: the
  grasp offset along the object's axis, from /joint_states by forward kinematics; the sensor sign from the
  GelSight's z axis, `~sensor_z_in_tool`, against the turning axis up x axis): ROTATING when |angle| > 0.3 deg,
  `unstable` when |angle| >= `~threshold`. `~blackout_lift` (m, 0 = off): no messages at all once lifted that far,
  until the gripper lets go.
- `rotation_detector/reset` (std_srvs/Trigger): back to NO_CONTACT; re-reads `~cog_offset`, `~slope`,
  `~onset_frames`, `~blackout_lift` so that a test can change the scenario between goals.
- `/tactile_sim/object_between_fingers` (Float32, mm) at 50 Hz: the object's width while the gripper holds or
  while the TCP is inside the object's box, else NaN (what the fake WSG closes on).
- `object` (tactile_regrasp_msgs/ObjectDimensions) at 5 Hz in `~object_frame` (`base`, to exercise the transform).
"""
import math
import threading

import numpy as np
import rospy
from tactile_regrasp_msgs.msg import ObjectDimensions, RotationState
from sensor_msgs.msg import JointState
from std_msgs.msg import Float32
from std_srvs.srv import Trigger, TriggerResponse
from wsg_50_common.msg import Status

from regrasp_actions import geometry
from regrasp_actions.ur5e_kinematics import JOINT_NAMES, T_BASE_LINK_BASE, Ur5eKinematics
from tactile_regrasp_common import transforms


class ScriptedWorld(object):

    def __init__(self):
        self.rate = rospy.get_param('~rate', 25.0)
        self.tcp_offset = rospy.get_param('~tcp_offset', 0.15)
        self.contact_frames = rospy.get_param('~contact_frames', 3)
        self.threshold = rospy.get_param('~threshold', math.radians(5.0))
        obj = rospy.get_param('~object', {})
        self.length = obj.get('length', 0.25)
        self.width = obj.get('width', 0.03)
        self.height = obj.get('height', 0.03)
        yaw = obj.get('yaw', 0.0)
        self.centre = np.array([obj.get('x', 0.4919), obj.get('y', 0.1333), obj.get('z', 0.3379)])
        self.axis = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        self.rotation = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0],
                                  [0.0, 0.0, 1.0]])
        self.object_frame = rospy.get_param('~object_frame', 'base')
        self.sensor_z_in_tool = np.array(rospy.get_param('~sensor_z_in_tool', [0.0, 1.0, 0.0]), dtype=float)
        self.kin = Ur5eKinematics()
        self.lock = threading.Lock()
        self.joints = {}
        self.tool = None
        self.force = 0.0
        self._read_scenario()
        self._clear()
        self.state_pub = rospy.Publisher('rotation_state', RotationState, queue_size=10)
        self.between_pub = rospy.Publisher('/tactile_sim/object_between_fingers', Float32, queue_size=10)
        self.object_pub = rospy.Publisher('object', ObjectDimensions, queue_size=1)
        rospy.Subscriber('/joint_states', JointState, self._on_joints, queue_size=50)
        rospy.Subscriber('/wsg_50_driver/status', Status, self._on_status, queue_size=10)
        rospy.Service('rotation_detector/reset', Trigger, self._on_reset)
        self.timers = [rospy.Timer(rospy.Duration(1.0 / self.rate), self._frame),
                       rospy.Timer(rospy.Duration(0.02), self._between),
                       rospy.Timer(rospy.Duration(0.2), self._object)]

    def _read_scenario(self):
        self.cog = rospy.get_param('~cog_offset', 0.0)
        self.slope = rospy.get_param('~slope', 2.5)
        self.onset_frames = rospy.get_param('~onset_frames', 5)
        self.blackout_lift = rospy.get_param('~blackout_lift', 0.0)

    def _clear(self):
        self.holding_frames = 0
        self.lift_frames = 0
        self.contact_z = None
        self.stable_stamp = rospy.Time()
        self.contact_stamp = rospy.Time()
        self.onset_stamp = rospy.Time()
        self.unstable = False
        self.blackout = False

    def _on_joints(self, msg):
        with self.lock:
            for name, position in zip(msg.name, msg.position):
                if name in JOINT_NAMES:
                    self.joints[name] = position
            if len(self.joints) == 6:
                self.tool = self.kin.forward([self.joints[n] for n in JOINT_NAMES])

    def _on_status(self, msg):
        with self.lock:
            self.force = msg.force

    def _on_reset(self, _req):
        with self.lock:
            self._read_scenario()
            self._clear()
        return TriggerResponse(success=True, message='scripted detector reset')

    def _tcp(self):
        return geometry.tcp_position(self.tool, self.tcp_offset)

    def _frame(self, _event):
        with self.lock:
            if self.tool is None:
                return
            msg = RotationState()
            msg.header.stamp = rospy.Time.now()
            msg.header.frame_id = 'gelsight_optical_frame'
            tcp = self._tcp()
            if self.force <= 0:
                self.blackout = False   # the stream comes back once the object is let go
                self.holding_frames = 0
                self.lift_frames = 0
                self.contact_z = None
                msg.state = RotationState.NO_CONTACT
            else:
                if self.contact_z is None:
                    self.contact_z = tcp[2]
                    self.contact_stamp = msg.header.stamp
                self.holding_frames += 1
                lift = tcp[2] - self.contact_z
                if self.blackout_lift > 0 and lift >= self.blackout_lift:
                    self.blackout = True
                if self.blackout:
                    return
                if self.holding_frames <= self.contact_frames:
                    msg.state = RotationState.CONTACT
                else:
                    msg.state = RotationState.STABLE
                    if self.stable_stamp.is_zero():
                        self.stable_stamp = msg.header.stamp
                if lift > 0.001:
                    self.lift_frames += 1
                if self.lift_frames >= self.onset_frames and msg.state == RotationState.STABLE:
                    s = float(np.dot(tcp - self.centre, self.axis))
                    sensor_z = self.tool[:3, :3].dot(self.sensor_z_in_tool)
                    sign = 1.0 if np.dot(np.cross([0.0, 0.0, 1.0], self.axis), sensor_z) > 0 else -1.0
                    msg.angle = sign * self.slope * (self.cog - s)
                    if abs(msg.angle) > math.radians(0.3):
                        msg.state = RotationState.ROTATING
                        if self.onset_stamp.is_zero():
                            self.onset_stamp = msg.header.stamp
                        if abs(msg.angle) >= self.threshold:
                            self.unstable = True
            msg.unstable = self.unstable
            msg.markers_tracked = 63   # a valid reference (the server waits for one after a reset)
            msg.direction_confidence = 1.0
            msg.method = RotationState.METHOD_MARKERS
            msg.contact_stamp, msg.stable_stamp, msg.onset_stamp = (self.contact_stamp, self.stable_stamp,
                                                                    self.onset_stamp)
        self.state_pub.publish(msg)

    def _between(self, _event):
        with self.lock:
            if self.tool is None:
                return
            inside = self.force > 0
            if not inside:
                local = self.rotation.T.dot(self._tcp() - self.centre)
                inside = (abs(local[0]) < self.length / 2 and abs(local[1]) < self.width / 2 + 0.005
                          and abs(local[2]) < self.height / 2)
        self.between_pub.publish(Float32(self.width * 1000.0 if inside else float('nan')))

    def _object(self, _event):
        msg = ObjectDimensions()
        msg.header.stamp = rospy.Time.now()
        msg.header.frame_id = self.object_frame
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = self.rotation, self.centre
        if self.object_frame == 'base':
            pose = T_BASE_LINK_BASE.T.dot(pose)
        position, q = transforms.matrix_to_pose(pose)
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = [float(v) for v in position]
        msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = [
            float(v) for v in q]
        msg.length, msg.width, msg.height = self.length, self.width, self.height
        msg.num_points = 1000
        self.object_pub.publish(msg)


if __name__ == '__main__':
    rospy.init_node('scripted_world')
    ScriptedWorld()
    rospy.spin()
